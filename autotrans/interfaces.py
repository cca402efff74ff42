"""The robot's ports: one small Protocol per device, and the plain data they exchange.

Skills depend on these only, never on the simulator, so they can be tested with small fakes and a
real robot (a ROS bridge, say) could implement the same ports. ``autotrans.sim`` implements every
port on PyBullet.

Frames: ``base`` is the robot's base frame (x forward, y left, z up, origin on the floor under the
base centre); ``odom`` and ``map`` are the usual ROS world frames; each camera has its own optical
frame (OpenCV convention: x right, y down, z forward). Units are SI: metres, radians, seconds,
newtons.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np

# --------------------------------------------------------------------------------------------------
# Data
# --------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Pose2D:
    """A pose in the plane: position (x, y) in metres and heading ``yaw`` in radians.

    In tree files a Pose2D is written as BehaviorTree.CPP writes composites: ``"x;y;yaw"``.
    """

    x: float
    y: float
    yaw: float = 0.0

    def compose(self, other: Pose2D) -> Pose2D:
        """Compose: ``other``, expressed in this pose's frame, seen from this pose's parent frame."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return Pose2D(
            self.x + c * other.x - s * other.y, self.y + s * other.x + c * other.y, wrap_angle(self.yaw + other.yaw)
        )

    def inverse(self) -> Pose2D:
        """The pose that undoes this one."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return Pose2D(-c * self.x - s * self.y, s * self.x - c * self.y, wrap_angle(-self.yaw))

    def distance_to(self, other: Pose2D) -> float:
        """Euclidean distance between the two positions."""
        return math.hypot(other.x - self.x, other.y - self.y)

    def matrix(self) -> np.ndarray:
        """The homogeneous 3x3 transform of this pose."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return np.array([[c, -s, self.x], [s, c, self.y], [0.0, 0.0, 1.0]])

    def __str__(self) -> str:
        return f"{self.x:g};{self.y:g};{self.yaw:g}"


def wrap_angle(angle: float) -> float:
    """The angle wrapped into [-pi, pi)."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


@dataclass(frozen=True)
class LaserScan:
    """One planar scan, as sensor_msgs/LaserScan: beam i points at ``angle_min + i * angle_increment``.

    Beams without a return hold ``inf``.
    """

    ranges: np.ndarray
    angle_min: float
    angle_increment: float
    range_min: float
    range_max: float
    frame: str = "base"
    stamp: float = 0.0

    @property
    def angles(self) -> np.ndarray:
        """The angle of every beam."""
        return self.angle_min + self.angle_increment * np.arange(len(self.ranges))


@dataclass(frozen=True)
class PointCloud:
    """Points seen by one or more cameras, in one frame.

    Attributes:
        points: (N, 3) positions in ``frame``.
        frame: the frame the points are expressed in.
        viewpoints: (K, 3) positions, in ``frame``, of the cameras that saw the points.
        view_index: (N,) index into ``viewpoints`` of the camera that saw each point; left empty, every
            point belongs to the first viewpoint.
        normals: (N, 3) unit surface normals pointing toward the camera, when estimated.
        stamp: simulated time of capture.
    """

    points: np.ndarray
    frame: str = "base"
    viewpoints: np.ndarray = field(default_factory=lambda: np.zeros((1, 3)))
    view_index: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int32))
    normals: np.ndarray | None = None
    stamp: float = 0.0

    def __post_init__(self) -> None:
        points = np.asarray(self.points, dtype=float).reshape(-1, 3)
        viewpoints = np.asarray(self.viewpoints, dtype=float).reshape(-1, 3)
        object.__setattr__(self, "points", points)
        object.__setattr__(self, "viewpoints", viewpoints)
        view_index = np.asarray(self.view_index, dtype=np.int32).reshape(-1)
        if view_index.size == 0:
            view_index = np.zeros(len(points), dtype=np.int32)
        if len(view_index) != len(points):
            raise ValueError(f"view_index has {len(view_index)} entries for {len(points)} points")
        if len(points) and (view_index.min() < 0 or view_index.max() >= len(viewpoints)):
            raise ValueError("view_index refers to a viewpoint that does not exist")
        object.__setattr__(self, "view_index", view_index)
        if self.normals is not None:
            normals = np.asarray(self.normals, dtype=float).reshape(-1, 3)
            if len(normals) != len(points):
                raise ValueError(f"{len(normals)} normals for {len(points)} points")
            object.__setattr__(self, "normals", normals)

    def __len__(self) -> int:
        return len(self.points)


@dataclass(frozen=True)
class JointState:
    """Positions (rad) and velocities (rad/s) of the arm's six joints."""

    positions: np.ndarray
    velocities: np.ndarray


@dataclass(frozen=True)
class JointTrajectory:
    """Waypoints the arm passes through: ``positions[i]`` (6 joints) at ``times[i]`` seconds from the start."""

    times: np.ndarray
    positions: np.ndarray

    def __post_init__(self) -> None:
        times = np.asarray(self.times, dtype=float).reshape(-1)
        positions = np.asarray(self.positions, dtype=float).reshape(len(times), -1)
        if len(times) == 0:
            raise ValueError("a trajectory needs at least one waypoint")
        if np.any(np.diff(times) <= 0):
            raise ValueError("trajectory times must increase")
        object.__setattr__(self, "times", times)
        object.__setattr__(self, "positions", positions)


@dataclass(frozen=True)
class Grasp:
    """A parallel-jaw grasp.

    Attributes:
        position: (3,) centre of the hand base (GPD's convention), in the cloud's frame.
        rotation: (3, 3) columns: approach (into the object), closing direction, hand axis.
        width: estimated opening needed, metres.
        score: the detector's quality score (higher is better).
        parts: the score's parts by name (antipodal quality, support, bite depth, ...).
        frame: the frame of ``position`` and ``rotation``.
    """

    position: np.ndarray
    rotation: np.ndarray
    width: float
    score: float = 0.0
    parts: Mapping[str, float] = field(default_factory=dict)
    frame: str = "base"

    @property
    def approach(self) -> np.ndarray:
        """Unit vector the hand moves along to close in on the object."""
        return self.rotation[:, 0]

    @property
    def closing(self) -> np.ndarray:
        """Unit vector along which the fingers close."""
        return self.rotation[:, 1]

    def matrix(self) -> np.ndarray:
        """The homogeneous 4x4 pose of the hand base."""
        pose = np.eye(4)
        pose[:3, :3] = self.rotation
        pose[:3, 3] = self.position
        return pose


# --------------------------------------------------------------------------------------------------
# Ports
# --------------------------------------------------------------------------------------------------


@runtime_checkable
class Clock(Protocol):
    """The run's clock: simulated seconds since the start of the run."""

    def now(self) -> float:
        """Current time in seconds."""
        ...


@runtime_checkable
class Base(Protocol):
    """The mobile base: velocity commands, with the robot's limits applied by the base itself."""

    def command_velocity(self, linear: float, angular: float) -> None:
        """Ask for a forward speed (m/s) and a turn rate (rad/s) until the next command."""
        ...

    def in_collision(self) -> bool:
        """Whether the base is touching something it must not touch (it stops instead of entering)."""
        ...


@runtime_checkable
class Odometry(Protocol):
    """Wheel odometry: the base pose in the ``odom`` frame, drifting as real odometry does."""

    def pose(self) -> Pose2D:
        """The current odometry estimate."""
        ...

    def velocity(self) -> tuple[float, float]:
        """Measured forward speed (m/s) and turn rate (rad/s)."""
        ...


@runtime_checkable
class Lidar(Protocol):
    """A planar laser scanner."""

    def scan(self) -> LaserScan:
        """Take one scan, in the lidar's frame."""
        ...


@runtime_checkable
class DepthCamera(Protocol):
    """A depth camera whose images come back as point clouds."""

    name: str

    def capture(self, frame: str = "base") -> PointCloud:
        """Take one depth image and return its points in ``frame`` ("base" or "camera")."""
        ...


@runtime_checkable
class Arm(Protocol):
    """A six-joint arm that follows joint trajectories within its velocity limits."""

    def joint_state(self) -> JointState:
        """Current joint positions and velocities."""
        ...

    def follow(self, trajectory: JointTrajectory) -> None:
        """Start following a trajectory; replaces any trajectory in progress."""
        ...

    def is_done(self) -> bool:
        """Whether the last trajectory has been followed to its end."""
        ...

    def cancel(self) -> None:
        """Stop where the arm is."""
        ...


@runtime_checkable
class Gripper(Protocol):
    """A force-limited parallel gripper with a width reading."""

    def open(self, width: float | None = None) -> None:
        """Open fully, or move the pads to ``width`` metres apart (closing in from a wider opening, without force)."""
        ...

    def close(self, force: float) -> None:
        """Close with at most ``force`` newtons of grip."""
        ...

    def width(self) -> float:
        """Current opening between the pads, metres."""
        ...

    def is_done(self) -> bool:
        """Whether the last open or close has finished (fingers stopped)."""
        ...


@runtime_checkable
class Robot(Protocol):
    """Every device of the mobile manipulator."""

    clock: Clock
    base: Base
    odometry: Odometry
    lidar: Lidar
    cameras: Mapping[str, DepthCamera]
    arm: Arm
    gripper: Gripper


@runtime_checkable
class GroundTruth(Protocol):
    """The world as it really is, for classifying attempts and for metrics; the robot's decisions never use it.

    Poses are 4x4 world matrices of each object's frame (its centre of mass, principal axes). Every
    list of names is sorted.
    """

    def object_names(self) -> tuple[str, ...]:
        """The names of every object of the scene."""
        ...

    def object_poses(self) -> dict[str, np.ndarray]:
        """Each object's world pose now, by name."""
        ...

    def touching_finger(self, finger: str) -> tuple[str, ...]:
        """The objects in contact with one finger ("left" or "right") of the gripper now."""
        ...

    def in_basket(self) -> tuple[str, ...]:
        """The objects lying inside the robot's basket (heaped on its rim included)."""
        ...

    def in_bin(self) -> tuple[str, ...]:
        """The objects lying inside the collection bin."""
        ...

    def on_floor(self) -> tuple[str, ...]:
        """The objects resting on the ground outside the bin."""
        ...
