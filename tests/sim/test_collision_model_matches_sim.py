"""The FCL collision model used to prune grasps has its arm where the simulated arm is."""

from __future__ import annotations

import numpy as np
import pybullet as p

from autotrans.config import Config
from autotrans.interfaces import Pose2D
from autotrans.sim.simulated_robot import SimRobot
from autotrans.sim.world import World
from autotrans.skills.manipulation.collision import CollisionScene


def test_upper_arm_and_forearm_tubes_match_the_urdf():
    config = Config()
    scene = CollisionScene.from_config(config)
    lateral = {"upper_arm": config.arm.shoulder_offset, "forearm": config.arm.shoulder_offset - config.arm.elbow_offset}
    length = {"upper_arm": config.arm.a2, "forearm": config.arm.a3}
    with World(config, seed=0) as world:
        robot = SimRobot(world, Pose2D(0.0, 0.0, 0.0))
        rng = np.random.default_rng(4)
        for _ in range(5):
            q = rng.uniform(-2.5, 2.5, 6)
            for joint, value in zip(robot.arm_joints, q, strict=True):
                p.resetJointState(robot.body_id, joint, value, physicsClientId=world.client)
            parts = scene.part_poses(q, 0.05)
            for link in ("upper_arm", "forearm"):
                # The URDF puts each tube's centre at (a/2, 0, lateral) in its link frame.
                centre = robot.link_matrix(link) @ np.array([length[link] / 2, 0.0, lateral[link], 1.0])
                np.testing.assert_allclose(parts[link][:3, 3], centre[:3], atol=1e-6)
