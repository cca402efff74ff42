"""In the default world: RegisterCloud source="hand_eye" sees an apple in the basket; an empty basket has no objects.

The node runs as a tree's leaf does (ticked once per control period, the world stepped between ticks).
"""

from __future__ import annotations

import numpy as np
import pytest

from autotrans import config_loading
from autotrans.behaviours.grasping import DetectGraspsError
from autotrans.randomness import RandomStreams
from autotrans.sim.objects import OBJECT_SETS, load_object
from autotrans.sim.session import open_session
from autotrans.testing import F, R, S, make_node, read_blackboard, tick


def register_hand_eye(session, resources, budget: float = 60.0):
    node = make_node(
        "RegisterCloud",
        ports={"source": "hand_eye", "over": "basket", "cloud": "{cloud}", "registration": "{reg}"},
        resources=resources,
    )
    end = session.world.clock.now() + budget
    status = tick(node)
    while status == R and session.world.clock.now() < end:
        session.world.step()
        status = tick(node)
    return status, node


@pytest.mark.slow
def test_the_hand_eye_cloud_over_the_basket_holds_the_apple_and_an_empty_basket_has_no_objects():
    config = config_loading.load(overrides=["disturbances.profile=ideal"])
    [spec] = [s for s in OBJECT_SETS["fruits"] if s.name == "apple_1"]
    with open_session(config, 0, world="dock", object_set="fruits", robot_at="start") as session:
        world, robot = session.world, session.robot
        resources = {"clock": world.clock, "config": config, "robot": robot, "random": RandomStreams(0)}
        # The empty basket first: its bottom is seen, and no object lies on it.
        status, node = register_hand_eye(session, resources)
        assert status == S, node.feedback_message
        detect = make_node(
            "DetectGrasps",
            ports={"cloud": "{cloud}", "support": "basket", "grasps": "{grasps}", "error_code": "{code}"},
            resources=resources,
        )
        assert tick(detect) == F and read_blackboard("code") == DetectGraspsError.NO_OBJECTS
        # An apple in the basket: its points are in the stitched cloud.
        placed = np.eye(4)
        bottom = config.robot.base_size[2]
        placed[:3, 3] = [config.robot.basket_xy[0] + 0.05, config.robot.basket_xy[1] - 0.05, bottom + 0.04]
        apple = load_object(world.client, spec, robot.base_matrix() @ placed)
        world.step_for(1.0)
        apple_base = (np.linalg.inv(robot.base_matrix()) @ world.body_pose(apple))[:3, 3]
        status, node = register_hand_eye(session, resources)
        assert status == S, node.feedback_message
        cloud = read_blackboard("cloud")
        near = np.linalg.norm(cloud.points - apple_base, axis=1) < 0.06
        assert np.count_nonzero(near) >= 30, f"{np.count_nonzero(near)} of {len(cloud)} points on the apple"
        registration = read_blackboard("reg")
        assert registration["views"] == 3 and registration["sim_s"] > 1.0
