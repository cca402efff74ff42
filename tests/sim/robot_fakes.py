"""Fake robot ports for behaviour tests: an arm that follows trajectories on a fake clock, a gripper, cameras,
and a world's ground truth set by the test.

Kept beside bare_client.py, on the tests' import path (pyproject.toml); a uniquely named module, so it
cannot clash with other test folders' helpers.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from autotrans.config import Config
from autotrans.interfaces import JointState, JointTrajectory, PointCloud


@dataclass
class FakeArm:
    """An arm at ``positions`` that reaches a trajectory's last waypoint after ``steps`` polls of is_done."""

    positions: np.ndarray = field(default_factory=lambda: np.array(Config().arm.home))
    steps: int = 3
    followed: list[JointTrajectory] = field(default_factory=list)
    cancelled: int = 0
    _left: int = 0

    def joint_state(self) -> JointState:
        return JointState(self.positions.copy(), np.zeros(6))

    def follow(self, trajectory: JointTrajectory) -> None:
        self.followed.append(trajectory)
        self._left = self.steps

    def is_done(self) -> bool:
        if self._left > 0:
            self._left -= 1
            if self._left == 0:
                self.positions = np.asarray(self.followed[-1].positions[-1], dtype=float).copy()
        return self._left == 0

    def cancel(self) -> None:
        self.cancelled += 1
        self._left = 0


@dataclass
class FakeGripper:
    opening: float = 0.085

    def open(self, width: float | None = None) -> None:
        self.opening = 0.085 if width is None else width

    def close(self, force: float) -> None:
        self.opening = 0.0

    def width(self) -> float:
        return self.opening

    def is_done(self) -> bool:
        return True


@dataclass
class FakeCamera:
    """A camera returning fixed points, or points made from the arm's state by ``make``."""

    name: str
    points: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    viewpoint: tuple[float, float, float] = (0.0, 0.0, 0.0)
    make: Callable[[], np.ndarray] | None = None
    captures: int = 0

    def capture(self, frame: str = "base") -> PointCloud:
        assert frame == "base"
        self.captures += 1
        points = self.make() if self.make is not None else self.points
        return PointCloud(points, "base", np.array([self.viewpoint]))


@dataclass
class FakeRobot:
    cameras: dict[str, FakeCamera] = field(default_factory=dict)
    arm: FakeArm = field(default_factory=FakeArm)
    gripper: FakeGripper = field(default_factory=FakeGripper)


@dataclass
class FakeGroundTruth:
    """A world whose state the test sets: poses, what the fingers hold, what lies in the containers."""

    poses: dict[str, np.ndarray]
    held: set[str] = field(default_factory=set)
    basket: set[str] = field(default_factory=set)
    bin: set[str] = field(default_factory=set)

    def object_names(self) -> tuple[str, ...]:
        return tuple(sorted(self.poses))

    def object_poses(self) -> dict[str, np.ndarray]:
        return {name: pose.copy() for name, pose in self.poses.items()}

    def touching_finger(self, finger: str) -> tuple[str, ...]:
        return tuple(sorted(self.held))

    def in_basket(self) -> tuple[str, ...]:
        return tuple(sorted(self.basket))

    def in_bin(self) -> tuple[str, ...]:
        return tuple(sorted(self.bin))

    def on_floor(self) -> tuple[str, ...]:
        return tuple(sorted(set(self.poses) - self.basket - self.bin - self.held))
