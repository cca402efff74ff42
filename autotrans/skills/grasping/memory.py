"""The grasps chosen lately, so that a grasp which just failed gives way to one on another object.

A grasp that fails by physics (the fingers close on nothing, the object slips) leaves the object where it
was, and the next detection on the same cloud finds the same best grasp again: in the default world a
crushed paper cup was gripped eight times running while six other objects lay beside it, and the failures
in a row ended the clearing. Selection therefore tries a grasp near one of the last few chosen ones only
when no other good grasp is left (``selection.retry_elsewhere_radius``, ``retry_elsewhere_count``); an
object whose grasps all lie there is still tried again. Positions are kept in the odometry frame, so they
stay put while the base readjusts between rounds. A plain list: nothing in a library keeps a handful of
points with a recency window.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from autotrans.interfaces import Pose2D


def base_to_odom(position: np.ndarray | Sequence[float], base: Pose2D) -> np.ndarray:
    """A base-frame point (3,) in the odometry frame, the base at ``base`` there."""
    x, y, z = (float(v) for v in position)
    c, s = np.cos(base.yaw), np.sin(base.yaw)
    return np.array([base.x + c * x - s * y, base.y + s * x + c * y, z])


class ChosenGrasps:
    """The positions (odometry frame) of the grasps chosen in a run, latest last."""

    def __init__(self, keep: int = 16) -> None:
        self._positions: list[np.ndarray] = []
        self._keep = keep

    def remember(self, position: np.ndarray) -> None:
        """Add a chosen grasp's position (3,), odometry frame."""
        self._positions = [*self._positions, np.asarray(position, dtype=float)][-self._keep :]

    def near(self, position: np.ndarray, radius: float, last: int) -> bool:
        """Whether ``position`` lies within ``radius`` (m) of one of the ``last`` chosen grasps."""
        if last <= 0:
            return False
        recent = self._positions[-last:]
        return any(float(np.linalg.norm(np.asarray(position) - p)) <= radius for p in recent)

    def __len__(self) -> int:
        return len(self._positions)
