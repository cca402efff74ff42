"""Perception before grasping in the default world, the robot at the pick point: the cameras see the robot and
the holes of dark and clear surfaces, the self filter and the support plane leave the objects only."""

from __future__ import annotations

import numpy as np
import pybullet as p
import pytest

from autotrans.behaviours.grasping import DetectGraspsError
from autotrans.config import Config
from autotrans.randomness import RandomStreams
from autotrans.sim.session import open_session
from autotrans.testing import F, S, make_node, read_blackboard, seed_blackboard, tick

CONFIG = Config()


def register_and_detect(session, seed: int):
    resources = {"robot": session.robot, "config": CONFIG, "random": RandomStreams(seed)}
    register = make_node("RegisterCloud", ports={"cloud": "{cloud}"}, resources=resources)
    assert tick(register) == S
    detect = make_node(
        "DetectGrasps", ports={"cloud": "{cloud}", "grasps": "{grasps}", "error_code": "{code}"}, resources=resources
    )
    return tick(detect), detect


def grasp_centres_in_world(session, grasps) -> np.ndarray:
    """Where each grasp's fingers close (halfway down them from the hand base), world frame."""
    base = session.robot.base_matrix()
    centres = np.array([g.position + g.approach * CONFIG.gripper.hand_depth / 2 for g in grasps])
    return centres @ base[:3, :3].T + base[:3, 3]


@pytest.mark.slow
def test_an_empty_floor_gives_no_objects_and_a_pile_gives_grasps_on_objects_only():
    seed = 1
    with open_session(CONFIG, seed, object_set="garbage", robot_at="pick") as session:
        status, detect = register_and_detect(session, seed)
        assert status == S, detect.feedback_message
        grasps = read_blackboard("grasps")
        client = session.world.client
        boxes = [p.getAABB(body, physicsClientId=client) for body in session.scene.objects.values()]
        lows = np.array([low for low, _ in boxes]) - 0.02
        highs = np.array([high for _, high in boxes]) + 0.02
        centres = grasp_centres_in_world(session, grasps)
        on_object = np.all((centres[:, None, :] >= lows) & (centres[:, None, :] <= highs), axis=2).any(axis=1)
        assert on_object.all(), f"{np.count_nonzero(~on_object)} of {len(grasps)} grasps lie off every object"
        # The same street without its pile: nothing to grasp, and the detector says so.
        for body in session.scene.objects.values():
            p.removeBody(body, physicsClientId=client)
        seed_blackboard({"grasps": []})
        status, detect = register_and_detect(session, seed)
        assert status == F and read_blackboard("code") == DetectGraspsError.NO_OBJECTS
        assert detect.feedback_message.startswith("no object on the floor")
