"""Arm configurations the benchmarks drive the UR10 to, solved with the project's analytic IK."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from autotrans.config import Config
from autotrans.skills.manipulation import kinematics
from autotrans.skills.manipulation.collision import CollisionScene


def tool_down(config: Config, flange_xyz: Sequence[float]) -> np.ndarray:
    """Joints putting the flange at ``flange_xyz`` (robot base frame) with the tool axis straight down.

    Of the collision-free IK solutions (gripper fully open), the one closest to the home pose.
    """
    mount = kinematics.base_to_arm(config.arm)
    flange = np.eye(4)
    flange[:3, :3] = np.diag([1.0, -1.0, -1.0])
    flange[:3, 3] = flange_xyz
    home = np.array(config.arm.home)
    solutions = kinematics.inverse(np.linalg.inv(mount) @ flange, config.arm, q_ref=home)
    scene = CollisionScene.from_config(config)
    free = [q for q in solutions if not scene.in_collision(q, config.gripper.max_width)]
    return min(free, key=lambda q: float(np.abs(q - home).sum()))
