"""DetectGrasps on a mocked blackboard: grasps on the objects of a rendered scene, FAILURE on nothing."""

from __future__ import annotations

import numpy as np

from autotrans.config import Config
from autotrans.interfaces import PointCloud
from autotrans.randomness import RandomStreams
from autotrans.skills.perception.synthetic import BOX, CYLINDER, floor_scene, grasp_on_shapes
from autotrans.testing import F, S, make_node, read_blackboard, seed_blackboard, tick

CONFIG = Config()


def detector():
    return make_node(
        "DetectGrasps",
        ports={"cloud": "{cloud}", "grasps": "{grasps}"},
        resources={"config": CONFIG, "random": RandomStreams(3)},
    )


def test_writes_grasps_that_lie_on_the_objects():
    seed_blackboard({"cloud": floor_scene(rng=np.random.default_rng(5))})
    node = detector()
    assert tick(node) == S
    grasps = read_blackboard("grasps")
    assert 0 < len(grasps) <= CONFIG.grasping.top_k
    on = grasp_on_shapes(grasps[:10], [BOX, CYLINDER], CONFIG.gripper.hand_depth)
    assert on.mean() >= 0.8
    assert "grasps from" in node.feedback_message


def test_same_seed_same_grasps():
    cloud = floor_scene(rng=np.random.default_rng(5))
    results = []
    for _ in range(2):
        seed_blackboard({"cloud": cloud})
        tick(detector())
        results.append(np.array([g.position for g in read_blackboard("grasps")]))
    np.testing.assert_array_equal(results[0], results[1])


def test_fails_when_nothing_is_graspable():
    seed_blackboard({"cloud": PointCloud(np.array([[1.0, 0.0, 0.0], [3.0, 1.0, 0.0], [5.0, -2.0, 0.5]]))})
    node = detector()
    assert tick(node) == F
    assert node.feedback_message.startswith("no grasp in 3 points")
