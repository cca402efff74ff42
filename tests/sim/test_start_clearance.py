"""The robot put to work at the pick point keeps clear of every object of the settled pile."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from bare_client import bare_client

from autotrans.config import Config
from autotrans.errors import InputError
from autotrans.interfaces import Pose2D
from autotrans.sim.objects import SET_NAMES
from autotrans.sim.scene import build_scene
from autotrans.sim.session import approach_pose, footprint_overlaps_base, open_session
from autotrans.sim.worlds import load_world

WORLD = load_world("dock")


def test_the_separating_axis_test_on_hand_made_outlines():
    half = np.array([1.0, 0.5])
    square = np.array([[0.0, 0.0], [0.2, 0.0], [0.2, 0.2], [0.0, 0.2]])
    at = Pose2D(0.0, 0.0, 0.0)
    assert footprint_overlaps_base(at, half, square + [0.5, 0.1])
    assert not footprint_overlaps_base(at, half, square + [1.05, 0.0])
    assert not footprint_overlaps_base(at, half, square + [0.0, -0.75])
    # A diamond beyond the rectangle's corner: apart only along the diamond's own edge normal.
    diamond = np.array([[0.0, -0.3], [0.3, 0.0], [0.0, 0.3], [-0.3, 0.0]]) + [1.2, 0.7]
    assert not footprint_overlaps_base(at, half, diamond)
    assert footprint_overlaps_base(at, half, diamond - [0.1, 0.1])
    # Turned by 90 degrees the long side runs along y.
    assert footprint_overlaps_base(Pose2D(0.0, 0.0, math.pi / 2), half, square + [0.0, 0.85])
    assert not footprint_overlaps_base(at, half, square + [0.0, 0.85])


@pytest.mark.slow
def test_over_many_seeds_the_pose_at_the_pick_point_clears_every_object():
    config = Config()
    half = np.array(config.robot.base_size[:2]) / 2.0 + config.scene.start_clearance
    backed_off = 0
    for object_set in SET_NAMES:
        for seed in range(5):
            with bare_client() as client:
                scene = build_scene(client, WORLD, object_set, seed, friction=config.object_friction)
                pose = approach_pose(scene, config)
                for name in scene.objects:
                    assert not footprint_overlaps_base(pose, half, scene.footprint(name)), (object_set, seed, name)
                nominal = config.robot.camera_target[0]
                back = math.hypot(pose.x - scene.pick[0], pose.y - scene.pick[1]) - nominal
                assert -1e-9 <= back <= config.scene.start_max_backoff
                backed_off += back > 1e-9
    assert backed_off > 0  # some piles reach where the base would stand


@pytest.mark.slow
def test_no_object_moves_when_the_robot_is_put_at_the_pick_point():
    # Seeds where the nominal place overlaps the pile (bags 4, garbage 1, tools 0): every object moves as
    # it does with the robot far away at the world's start (the pile still settles a little either way).
    config = Config()
    config = dataclasses.replace(config, disturbances=dataclasses.replace(config.disturbances, profile="ideal"))
    for object_set, seed in (("bags", 4), ("garbage", 1), ("tools", 0)):
        moved = {}
        for at in ("start", "pick"):
            with open_session(config, seed, object_set=object_set, robot_at=at) as session:
                before = session.scene.object_poses()
                session.world.step_for(1.0)
                after = session.scene.object_poses()
                moved[at] = {name: float(np.linalg.norm(after[name][:3, 3] - before[name][:3, 3])) for name in before}
        for name, distance in moved["pick"].items():
            assert distance == pytest.approx(moved["start"][name], abs=0.002), (object_set, seed, name)


def test_a_pile_with_no_clear_place_is_refused():
    config = Config()
    # A metre of clearance and no back-off: the pile, 1.35 m ahead of the base's centre, is too near.
    tight = dataclasses.replace(
        config, scene=dataclasses.replace(config.scene, start_clearance=1.0, start_max_backoff=0.0)
    )
    with bare_client() as client:
        scene = build_scene(client, WORLD, "tools", 0, friction=config.object_friction)
        with pytest.raises(InputError, match=r"no clear place for the robot at the pick point .*start_max_backoff"):
            approach_pose(scene, tight)
