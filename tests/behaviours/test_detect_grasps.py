"""DetectGrasps on a mocked blackboard: grasps on the objects of a rendered scene, FAILURE on nothing.

Before detecting, the support (floor or basket bottom) is removed and only object clusters are kept:
an empty floor or an empty basket fails with NO_OBJECTS, not with grasps on the cloud's edge.
"""

from __future__ import annotations

import numpy as np

from autotrans.behaviours.grasping import DetectGraspsError
from autotrans.config import Config
from autotrans.interfaces import PointCloud
from autotrans.randomness import RandomStreams
from autotrans.skills.perception.synthetic import (
    BOX,
    CAMERA,
    CYLINDER,
    TARGET,
    Box,
    floor_scene,
    grasp_on_shapes,
    on_shapes,
    render,
)
from autotrans.testing import F, S, make_node, read_blackboard, seed_blackboard, tick

CONFIG = Config()


def detector(**ports: str):
    return make_node(
        "DetectGrasps",
        ports={"cloud": "{cloud}", "grasps": "{grasps}", "error_code": "{code}", **ports},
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


def test_fails_with_no_objects_on_a_few_stray_points():
    seed_blackboard({"cloud": PointCloud(np.array([[1.0, 0.0, 0.0], [3.0, 1.0, 0.0], [5.0, -2.0, 0.5]]))})
    node = detector()
    assert tick(node) == F
    assert node.feedback_message.startswith("no object on the floor in 3 points")


def test_an_empty_floor_fails_with_no_objects_and_its_objects_alone_get_grasps():
    # Without segmentation the detector found grasps on an empty floor's crop edge.
    empty = render(CAMERA, TARGET, [], 240, 180, fov_deg=25.0, noise=0.0005, rng=np.random.default_rng(2))
    seed_blackboard({"cloud": empty})
    node = detector()
    assert tick(node) == F and read_blackboard("code") == DetectGraspsError.NO_OBJECTS
    seed_blackboard({"cloud": floor_scene(rng=np.random.default_rng(5))})
    assert tick(node) == S
    grasps = read_blackboard("grasps")
    assert grasp_on_shapes(grasps, [BOX, CYLINDER], CONFIG.gripper.hand_depth).all()


def basket_view(shapes) -> PointCloud:
    """The basket's floor (on the deck) seen from 0.6 m above, with its contents."""
    deck = CONFIG.robot.base_size[2]
    cloud = render((-0.3, 0.0, 0.6), (-0.18, 0.0, 0.0), shapes, 200, 150, fov_deg=30.0)
    inside = (np.abs(cloud.points[:, 0] + 0.18) < 0.25) & (np.abs(cloud.points[:, 1]) < 0.30)
    return PointCloud(cloud.points[inside] + [0.0, 0.0, deck], "base", cloud.viewpoints + [0.0, 0.0, deck])


def test_an_empty_basket_fails_with_no_objects_and_a_can_in_it_is_found():
    seed_blackboard({"cloud": basket_view([]), "support": "basket"})
    node = detector(support="{support}")
    assert tick(node) == F and read_blackboard("code") == DetectGraspsError.NO_OBJECTS
    assert node.feedback_message.startswith("no object on the basket")
    can = Box((-0.21, -0.03, 0.0), (-0.15, 0.03, 0.12))
    seed_blackboard({"cloud": basket_view([can]), "support": "basket"})
    assert tick(node) == S
    assert "of 1 objects" in node.feedback_message
    # The floor's height for a cloud of the basket: the plane 0.83 m up is refused as the support and
    # everything counts as objects (the bottom is one big one).
    seed_blackboard({"cloud": basket_view([]), "support": "floor"})
    assert tick(node) == S


def test_a_bad_support_literal_is_refused_at_load():
    import pytest

    from autotrans.engine.loader import load
    from autotrans.errors import InputError

    text = (
        '<root BTCPP_format="4"><BehaviorTree ID="T">'
        '<DetectGrasps cloud="{c}" support="table" grasps="{g}"/></BehaviorTree></root>'
    )
    with pytest.raises(InputError, match="support='table' must be one of floor, basket"):
        load("t.xml", text=text)


def test_the_object_clusters_go_to_the_objects_port_for_select_grasp():
    seed_blackboard({"cloud": floor_scene(rng=np.random.default_rng(5))})
    node = detector(objects="{objects}")
    assert tick(node) == S
    clusters = read_blackboard("objects")
    assert len(clusters) == 2 and all(c.shape[1] == 3 for c in clusters)
    assert len(clusters[0]) >= len(clusters[1])
    assert on_shapes(np.vstack(clusters), [BOX, CYLINDER], margin=0.01).all()


def test_objects_seen_fails_only_once_a_look_found_nothing_on_the_support():
    # DetectGrasps' error code on the blackboard: the retries of a pick stop after an empty look.
    seen = make_node("ObjectsSeen", ports={"detect_error": "{code}"})
    assert tick(seen) == S  # no look yet
    seed_blackboard({"cloud": PointCloud(np.random.default_rng(0).uniform(-0.01, 0.01, (5, 3)), "base")})
    assert tick(detector()) == F and read_blackboard("code") == DetectGraspsError.NO_OBJECTS
    assert tick(seen) == F and "no object" in seen.feedback_message
    for other in (DetectGraspsError.NONE, DetectGraspsError.NO_GRASP, DetectGraspsError.EMPTY_CLOUD):
        seed_blackboard({"code": int(other)})
        assert tick(seen) == S, other
