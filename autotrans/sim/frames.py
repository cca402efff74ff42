"""Conversions between 4x4 homogeneous poses and PyBullet's (position, quaternion) pairs."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from scipy.spatial.transform import Rotation


def pose_to_matrix(position: Sequence[float], quaternion: Sequence[float]) -> np.ndarray:
    """A 4x4 pose from a position and an (x, y, z, w) quaternion, PyBullet's order."""
    matrix = np.eye(4)
    matrix[:3, :3] = Rotation.from_quat(np.asarray(quaternion, dtype=float)).as_matrix()
    matrix[:3, 3] = position
    return matrix


def matrix_to_pose(matrix: np.ndarray) -> tuple[list[float], list[float]]:
    """The position and (x, y, z, w) quaternion of a 4x4 pose, as lists PyBullet accepts."""
    matrix = np.asarray(matrix, dtype=float)
    return matrix[:3, 3].tolist(), Rotation.from_matrix(matrix[:3, :3]).as_quat().tolist()


def planar_matrix(x: float, y: float, yaw: float, z: float = 0.0) -> np.ndarray:
    """A 4x4 pose at (x, y, z) turned by ``yaw`` about z."""
    matrix = np.eye(4)
    c, s = np.cos(yaw), np.sin(yaw)
    matrix[:2, :2] = [[c, -s], [s, c]]
    matrix[:3, 3] = (x, y, z)
    return matrix
