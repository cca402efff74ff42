"""Helpers for the simulator tests: the UR10 DH chain and a numeric solver on it (independent of the sim)."""

from __future__ import annotations

import numpy as np
from scipy.optimize import least_squares
from scipy.spatial.transform import Rotation

from autotrans.config import Config
from autotrans.robot_geometry import UR_ALPHA


def dh_forward(config: Config, q: np.ndarray) -> np.ndarray:
    """Flange pose (4x4) in the robot base frame for joints q, from the standard DH chain and the mount."""
    arm = config.arm
    d = (arm.d1, 0.0, 0.0, arm.d4, arm.d5, arm.d6)
    a = (0.0, arm.a2, arm.a3, 0.0, 0.0, 0.0)
    c, s = np.cos(arm.mount_yaw), np.sin(arm.mount_yaw)
    pose = np.array(
        [[c, -s, 0, arm.mount_xyz[0]], [s, c, 0, arm.mount_xyz[1]], [0, 0, 1, arm.mount_xyz[2]], [0, 0, 0, 1.0]]
    )
    for i in range(6):
        ct, st = np.cos(q[i]), np.sin(q[i])
        ca, sa = np.cos(UR_ALPHA[i]), np.sin(UR_ALPHA[i])
        pose = pose @ np.array(
            [[ct, -st * ca, st * sa, a[i] * ct], [st, ct * ca, -ct * sa, a[i] * st], [0, sa, ca, d[i]], [0, 0, 0, 1.0]]
        )
    return pose


def solve_flange(config: Config, target: np.ndarray, seeds: list[np.ndarray]) -> list[np.ndarray]:
    """Joint solutions (within limits) whose DH flange pose matches ``target`` to 1e-6, one per seed that converges."""
    lower, upper = np.array(config.arm.joint_min), np.array(config.arm.joint_max)

    def residual(q: np.ndarray) -> np.ndarray:
        pose = dh_forward(config, q)
        rotation_error = Rotation.from_matrix(target[:3, :3].T @ pose[:3, :3]).as_rotvec()
        return np.concatenate([pose[:3, 3] - target[:3, 3], 0.3 * rotation_error])

    out = []
    for seed in seeds:
        result = least_squares(residual, seed, bounds=(lower, upper), xtol=1e-12, ftol=1e-12, gtol=1e-12)
        if np.max(np.abs(result.fun)) < 1e-6:
            out.append(result.x)
    return out


def grasp_flange(config: Config, hand_base: np.ndarray, approach: np.ndarray, closing: np.ndarray) -> np.ndarray:
    """The flange pose for a hand base position and approach/closing directions (the project's convention)."""
    z = approach / np.linalg.norm(approach)
    y = closing - (closing @ z) * z
    y /= np.linalg.norm(y)
    pose = np.eye(4)
    pose[:3, :3] = np.column_stack([np.cross(y, z), y, z])
    pose[:3, 3] = hand_base - config.gripper.palm_offset * z
    return pose


# An elbow-up configuration with the tool pointing down in front of the base: a seed for floor and bin targets.
FRONT_SEED = np.array([0.0, -1.0, 1.6, -2.17, -1.5708, 0.0])


def base_to_world(robot, pose: np.ndarray) -> np.ndarray:
    """A pose in the robot base frame expressed in the world frame."""
    return robot.base_matrix() @ pose


def solve_near(config: Config, target: np.ndarray, seed: np.ndarray) -> np.ndarray:
    """The DH solution for ``target`` (base frame) found from ``seed`` and a few perturbations of it."""
    seeds = [seed, seed + 0.3, seed - 0.3]
    solutions = solve_flange(config, target, seeds)
    assert solutions, f"no solution for flange at {target[:3, 3]}"
    return min(solutions, key=lambda q: float(np.sum((q - seed) ** 2)))


def run_until(world, done, timeout: float) -> None:
    """Step control periods until ``done()`` or ``timeout`` simulated seconds."""
    end = world.clock.now() + timeout
    while not done() and world.clock.now() < end:
        world.step()
