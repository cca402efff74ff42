"""Removing the robot's own points from a cloud with its geometry, as ROS's robot_self_filter does.

Every collision shape of :mod:`autotrans.robot_geometry` (chassis envelope, basket walls, the arm's
links, palm and fingers) is posed at the current joint positions and gripper opening, scaled by
``self_scale`` and grown by ``self_padding``; a point inside any of them is the robot's. The link
poses come from walking the geometry's joint tree (each child at its parent's pose, times the joint's
origin, times its motion at the joint's position), the same description the simulator's URDF is
written from. Each shape is first tested against its axis-aligned bounding box in the base frame, so
the exact test runs only on the few points near it.

Not a library: robot_self_filter is a ROS node (C++, reads the URDF through ROS), and nothing in the
project's dependencies tests points against posed primitives; the tests are a few numpy lines each.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from autotrans.config import ArmConfig, Config, GripperConfig, RobotConfig, SelfFilterConfig
from autotrans.interfaces import PointCloud
from autotrans.robot_geometry import ARM_JOINTS, BASE_LINK, FINGER_JOINTS, RobotGeometry, Shape, robot_geometry
from autotrans.skills.perception.pointcloud import _subset


def link_poses(geometry: RobotGeometry, positions: dict[str, float]) -> dict[str, np.ndarray]:
    """The 4x4 pose, in the base frame, of every link at the given joint positions (absent joints at 0).

    Args:
        geometry: the robot's links and joints, root first.
        positions: joint name -> position (rad or m).

    Returns:
        Link name -> pose.
    """
    poses = {BASE_LINK: np.eye(4)}
    for joint in geometry.joints:  # parents come before their children
        poses[joint.child] = poses[joint.parent] @ joint.origin() @ joint.motion(positions.get(joint.name, 0.0))
    return poses


def _inside(local: np.ndarray, shape: Shape, scale: float, padding: float) -> np.ndarray:
    """Whether points given in a shape's own frame lie inside the scaled, padded shape."""
    if shape.kind == "box":
        half = np.asarray(shape.size, dtype=float) * scale / 2.0 + padding
        return np.all(np.abs(local) <= half, axis=1)
    radius, length = (float(v) for v in shape.size)
    radius = radius * scale + padding
    half_length = length * scale / 2.0
    radial = local[:, 0] ** 2 + local[:, 1] ** 2
    if shape.kind == "cylinder":
        return (radial <= radius * radius) & (np.abs(local[:, 2]) <= half_length + padding)
    # capsule: within the radius of its axis segment
    beyond = np.maximum(np.abs(local[:, 2]) - half_length, 0.0)
    return radial + beyond * beyond <= radius * radius


def _half_extent(shape: Shape, scale: float, padding: float) -> np.ndarray:
    """Half extents of the scaled, padded shape along its own axes."""
    if shape.kind == "box":
        return np.asarray(shape.size, dtype=float) * scale / 2.0 + padding
    radius, length = (float(v) for v in shape.size)
    radius = radius * scale + padding
    along = length * scale / 2.0 + (radius if shape.kind == "capsule" else padding)
    return np.array([radius, radius, along])


class SelfFilter:
    """The robot's collision shapes, ready to test points against at any joint positions.

    Args:
        robot: the chassis, basket and sensor mounts.
        arm: the arm's DH chain and link shapes.
        gripper: palm and fingers.
        config: padding and scale.
    """

    def __init__(self, robot: RobotConfig, arm: ArmConfig, gripper: GripperConfig, config: SelfFilterConfig) -> None:
        self.geometry = robot_geometry(robot, arm, gripper)
        self.config = config
        self.max_width = gripper.max_width
        self._shapes = [
            (link.name, shape, shape.matrix(), _half_extent(shape, config.self_scale, config.self_padding))
            for link in self.geometry.links
            for shape in link.collision_shapes
        ]

    @classmethod
    def from_config(cls, config: Config) -> SelfFilter:
        """A filter from the whole configuration (sections robot, arm, gripper, self_filter)."""
        return cls(config.robot, config.arm, config.gripper, config.self_filter)

    def shape_poses(self, joints: Sequence[float] | np.ndarray, opening: float) -> list[tuple[str, Shape, np.ndarray]]:
        """Every collision shape at the joints and opening: (link, shape, 4x4 pose in the base frame)."""
        poses = link_poses(self.geometry, self._positions(joints, opening))
        return [(name, shape, poses[name] @ local) for name, shape, local, _ in self._shapes]

    def _positions(self, joints: Sequence[float] | np.ndarray, opening: float) -> dict[str, float]:
        q = np.asarray(joints, dtype=float).reshape(-1)
        if len(q) != len(ARM_JOINTS):
            raise ValueError(f"the arm has {len(ARM_JOINTS)} joints, got {len(q)} positions")
        half = min(max(float(opening), 0.0), self.max_width) / 2.0
        return dict(zip(ARM_JOINTS, (float(v) for v in q), strict=True)) | dict.fromkeys(FINGER_JOINTS, half)

    def robot_mask(self, points: np.ndarray, joints: Sequence[float] | np.ndarray, opening: float) -> np.ndarray:
        """Which points (base frame) lie inside the robot's padded shapes.

        Args:
            points: (N, 3) points in the robot base frame.
            joints: the arm's six joint positions (rad).
            opening: the gripper's opening between the pads (m).

        Returns:
            (N,) True for the robot's own points.
        """
        points = np.asarray(points, dtype=float).reshape(-1, 3)
        robot = np.zeros(len(points), dtype=bool)
        poses = link_poses(self.geometry, self._positions(joints, opening))
        scale, padding = self.config.self_scale, self.config.self_padding
        placed = []
        for name, shape, local, half in self._shapes:
            pose = poses[name] @ local
            reach = np.abs(pose[:3, :3]) @ half  # the shape's bounding box in the base frame
            placed.append((shape, pose[:3, :3], pose[:3, 3], reach))
        # Most of a cloud lies away from the robot: only points in the box around all shapes are tested further.
        low = np.min([centre - reach for _, _, centre, reach in placed], axis=0)
        high = np.max([centre + reach for _, _, centre, reach in placed], axis=0)
        candidates = np.flatnonzero(np.all((points >= low) & (points <= high), axis=1))
        near_robot = points[candidates]
        for shape, rotation, centre, reach in placed:
            near = np.flatnonzero(np.all(np.abs(near_robot - centre) <= reach, axis=1) & ~robot[candidates])
            if len(near):
                in_shape = (near_robot[near] - centre) @ rotation
                robot[candidates[near[_inside(in_shape, shape, scale, padding)]]] = True
        return robot

    def apply(self, cloud: PointCloud, joints: Sequence[float] | np.ndarray, opening: float) -> PointCloud:
        """The cloud without the robot's own points.

        Args:
            cloud: a cloud in the robot base frame.
            joints: the arm's six joint positions (rad).
            opening: the gripper's opening (m).

        Returns:
            The points outside every padded shape, with their view indices and normals.

        Raises:
            ValueError: for a cloud in another frame than ``base``.
        """
        if cloud.frame != BASE_LINK:
            raise ValueError(f"the self filter works on clouds in the {BASE_LINK!r} frame, not {cloud.frame!r}")
        return _subset(cloud, ~self.robot_mask(cloud.points, joints, opening))
