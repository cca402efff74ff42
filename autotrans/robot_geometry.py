"""The robot's geometry, described once: every link's primitive shapes with sizes and poses, and the joints.

``robot_geometry`` turns the robot, arm and gripper sections of the configuration into links (each with
its boxes, cylinders and capsules, posed in the link's frame) and the joints that connect them (origin
in the parent link's frame, axis in the joint's frame), root first. Two consumers read it:

- ``autotrans.sim.urdf`` writes it as the robot's URDF, adding masses, inertia, colours and joint limits;
- ``autotrans.skills.manipulation.collision`` builds its FCL objects from the same collision shapes.

So the simulated robot and the collision model used to prune grasps cannot disagree. The module uses
numpy only and imports nothing of the simulator, the skills or the tree engine (an import-linter
contract in pyproject.toml checks this), so both sides of the layering may import it.

The tree, root first::

    base - basket, lidar, left_camera, right_camera, arm_base (UR10 DH frame 0)
    arm_base -(6 revolute, standard DH)- shoulder, upper_arm, forearm, wrist_1, wrist_2, wrist_3
    wrist_3 - tool0 (DH frame 6, the flange) - palm, hand_camera
    palm -(prismatic)- left_finger, right_finger (closing along tool0's y axis)

Arm link ``i`` has the frame of DH frame ``i-1`` turned by joint ``i``; joint ``i+1`` sits at
(a_i, 0, d_i) with its axis tilted by alpha_i, so the chain is the official standard-DH chain. The
fingers' joint position is the distance of the pad's inner face from the centre line, half the
opening. Sensor frames are links without shapes: ``left_camera`` and ``right_camera`` are optical
frames (x right, y down, z forward) looking at ``camera_target``, ``hand_camera`` has the flange's axes,
``lidar`` the base's. The chassis' collision box is the whole envelope ``base_size`` from the floor up;
the body above the wheels and the wheels are drawn only.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from autotrans.config import ArmConfig, GripperConfig, RobotConfig

# Names other modules rely on.
BASE_LINK = "base"
TOOL_LINK = "tool0"
ARM_JOINTS = (
    "shoulder_pan_joint",
    "shoulder_lift_joint",
    "elbow_joint",
    "wrist_1_joint",
    "wrist_2_joint",
    "wrist_3_joint",
)
ARM_LINKS = ("shoulder", "upper_arm", "forearm", "wrist_1", "wrist_2", "wrist_3")
FINGER_JOINTS = ("left_finger_joint", "right_finger_joint")
FINGER_LINKS = ("left_finger", "right_finger")
HAND_LINKS = ("palm", *FINGER_LINKS)
BODY_LINKS = ("base", "basket", "arm_base")

# DH alpha of the UR family (fixed by the arm's design, not a tunable number).
UR_ALPHA = (math.pi / 2, 0.0, 0.0, math.pi / 2, -math.pi / 2, 0.0)

SHAPE_KINDS = ("box", "cylinder", "capsule")


@dataclass(frozen=True)
class Shape:
    """One primitive of a link, posed in the link's frame.

    Attributes:
        kind: "box", "cylinder" (along its z axis, centred) or "capsule" (along z, centred; ``length`` is
            the cylindrical part between the two hemispheres, as in URDF and FCL).
        size: box (x, y, z) edges; cylinder and capsule (radius, length), m.
        xyz: position of the shape's centre in the link frame (m).
        rpy: orientation in the link frame, URDF's fixed-axis roll, pitch, yaw (rad).
        collides: whether the shape takes part in collisions (URDF ``<collision>``).
        visible: whether the shape is drawn (URDF ``<visual>``).
    """

    kind: str
    size: tuple[float, ...]
    xyz: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)
    collides: bool = True
    visible: bool = True

    def __post_init__(self) -> None:
        if self.kind not in SHAPE_KINDS:
            raise ValueError(f"shape kind {self.kind!r} is not one of {', '.join(SHAPE_KINDS)}")
        if len(self.size) != (3 if self.kind == "box" else 2):
            raise ValueError(f"a {self.kind} has {3 if self.kind == 'box' else 2} sizes, not {len(self.size)}")

    def matrix(self) -> np.ndarray:
        """The shape's 4x4 pose in its link's frame."""
        return pose_matrix(self.xyz, self.rpy)


@dataclass(frozen=True)
class Link:
    """A rigid part of the robot and its shapes (a sensor frame has none)."""

    name: str
    shapes: tuple[Shape, ...] = ()

    @property
    def collision_shapes(self) -> tuple[Shape, ...]:
        """The shapes that take part in collisions, in declaration order."""
        return tuple(shape for shape in self.shapes if shape.collides)


@dataclass(frozen=True)
class Joint:
    """A joint between two links.

    Attributes:
        name: the joint's name.
        kind: "fixed", "revolute" or "prismatic".
        parent: the parent link.
        child: the child link.
        xyz: the joint frame's origin in the parent link's frame (m).
        rpy: the joint frame's orientation in the parent link's frame (rad).
        axis: the joint's axis in the joint frame (unit vector).
    """

    name: str
    kind: str
    parent: str
    child: str
    xyz: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)
    axis: tuple[float, float, float] = (0.0, 0.0, 1.0)

    def origin(self) -> np.ndarray:
        """The 4x4 pose of the joint frame (the child link's frame at position 0) in the parent's frame."""
        return pose_matrix(self.xyz, self.rpy)

    def motion(self, position: float) -> np.ndarray:
        """The 4x4 motion of the child link in the joint frame at ``position`` (rad or m)."""
        transform = np.eye(4)
        axis = np.asarray(self.axis, dtype=float)
        if self.kind == "revolute":
            transform[:3, :3] = _axis_angle(axis, position)
        elif self.kind == "prismatic":
            transform[:3, 3] = axis * position
        return transform


@dataclass(frozen=True)
class RobotGeometry:
    """The robot's links and joints, root (``base``) first; joints in the order their children appear."""

    links: tuple[Link, ...]
    joints: tuple[Joint, ...]

    def link(self, name: str) -> Link:
        """The link of that name.

        Raises:
            KeyError: when there is none.
        """
        for link in self.links:
            if link.name == name:
                return link
        raise KeyError(f"no link {name!r}; links: {', '.join(link.name for link in self.links)}")

    def joint(self, name: str) -> Joint:
        """The joint of that name.

        Raises:
            KeyError: when there is none.
        """
        for joint in self.joints:
            if joint.name == name:
                return joint
        raise KeyError(f"no joint {name!r}; joints: {', '.join(joint.name for joint in self.joints)}")

    def parent_joint(self, link: str) -> Joint | None:
        """The joint whose child is ``link``, or None for the root."""
        for joint in self.joints:
            if joint.child == link:
                return joint
        return None

    def fixed_pose(self, link: str) -> np.ndarray:
        """The 4x4 pose in the base frame of a link joined to the base by fixed joints only.

        Raises:
            ValueError: when a moving joint lies between the base and ``link``.
        """
        pose = np.eye(4)
        joint = self.parent_joint(link)
        while joint is not None:
            if joint.kind != "fixed":
                raise ValueError(f"link {link!r} moves with joint {joint.name!r}; it has no fixed pose")
            pose = joint.origin() @ pose
            joint = self.parent_joint(joint.parent)
        return pose


def rpy_matrix(rpy: Sequence[float]) -> np.ndarray:
    """The 3x3 rotation of URDF's fixed-axis roll, pitch, yaw: Rz(yaw) @ Ry(pitch) @ Rx(roll)."""
    roll, pitch, yaw = (float(v) for v in rpy)
    cr, sr, cp, sp, cy, sy = (
        math.cos(roll),
        math.sin(roll),
        math.cos(pitch),
        math.sin(pitch),
        math.cos(yaw),
        math.sin(yaw),
    )
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def matrix_rpy(rotation: np.ndarray) -> tuple[float, float, float]:
    """URDF roll, pitch, yaw of a 3x3 rotation (pitch in [-pi/2, pi/2])."""
    r = np.asarray(rotation, dtype=float)
    pitch = math.asin(max(-1.0, min(1.0, -float(r[2, 0]))))
    roll = math.atan2(float(r[2, 1]), float(r[2, 2]))
    yaw = math.atan2(float(r[1, 0]), float(r[0, 0]))
    return roll, pitch, yaw


def pose_matrix(xyz: Sequence[float], rpy: Sequence[float]) -> np.ndarray:
    """The 4x4 pose of a position and URDF roll, pitch, yaw."""
    pose = np.eye(4)
    pose[:3, :3] = rpy_matrix(rpy)
    pose[:3, 3] = np.asarray(xyz, dtype=float)
    return pose


def look_at_rpy(position: Sequence[float], target: Sequence[float]) -> tuple[float, float, float]:
    """URDF rpy of an optical frame (x right, y down, z forward) at ``position`` looking at ``target``."""
    z = np.asarray(target, dtype=float) - np.asarray(position, dtype=float)
    z /= np.linalg.norm(z)
    x = np.cross(z, (0.0, 0.0, 1.0))
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    return matrix_rpy(np.column_stack([x, y, z]))


def _axis_angle(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rodrigues' rotation about a unit ``axis``."""
    x, y, z = axis / np.linalg.norm(axis)
    skew = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    return np.eye(3) + math.sin(angle) * skew + (1.0 - math.cos(angle)) * skew @ skew


def _xyz(values: Sequence[float]) -> tuple[float, float, float]:
    return float(values[0]), float(values[1]), float(values[2])


def robot_geometry(robot: RobotConfig, arm: ArmConfig, gripper: GripperConfig) -> RobotGeometry:
    """The robot's links and joints from its configuration.

    Args:
        robot: base, basket and sensor mounts.
        arm: the UR10's DH parameters, link radii, housings and mount.
        gripper: palm and finger geometry.

    Returns:
        The geometry, deterministic in its inputs.

    Raises:
        ValueError: when the pads are as thick as the fingers (``config_loading.load`` refuses such a
            configuration beforehand).
    """
    links: list[Link] = []
    joints: list[Joint] = []

    # Chassis: the collision box is the whole envelope (so short obstacles count); the body above the wheels
    # and the wheels are drawn only. The envelope comes first: it also gives the link's inertia.
    length, width, height = robot.base_size
    wheel_x = length / 2 - robot.wheel_radius
    wheel_y = width / 2 - robot.wheel_width / 2
    chassis = [
        Shape("box", (length, width, height), (0.0, 0.0, height / 2), visible=False),
        Shape(
            "box",
            (length, width, height - robot.chassis_bottom),
            (0.0, 0.0, (height + robot.chassis_bottom) / 2),
            collides=False,
        ),
    ]
    chassis += [
        Shape(
            "cylinder",
            (robot.wheel_radius, robot.wheel_width),
            (sx * wheel_x, sy * wheel_y, robot.wheel_radius),
            (math.pi / 2, 0.0, 0.0),
            collides=False,
        )
        for sx in (1, -1)
        for sy in (1, -1)
    ]
    links.append(Link(BASE_LINK, tuple(chassis)))

    # Basket: four walls standing on the deck, open at the top; its floor is the deck.
    inner_l, inner_w, inner_h = robot.basket_size
    wall = robot.basket_wall
    z = inner_h / 2
    basket = (
        Shape("box", (wall, inner_w + 2 * wall, inner_h), (inner_l / 2 + wall / 2, 0.0, z)),
        Shape("box", (wall, inner_w + 2 * wall, inner_h), (-inner_l / 2 - wall / 2, 0.0, z)),
        Shape("box", (inner_l, wall, inner_h), (0.0, inner_w / 2 + wall / 2, z)),
        Shape("box", (inner_l, wall, inner_h), (0.0, -inner_w / 2 - wall / 2, z)),
    )
    links.append(Link("basket", basket))
    joints.append(
        Joint("basket_joint", "fixed", BASE_LINK, "basket", xyz=(robot.basket_xy[0], robot.basket_xy[1], height))
    )

    # Sensor frames: the lidar with the base's axes, the fixed cameras as optical frames.
    links.append(Link("lidar"))
    joints.append(Joint("lidar_joint", "fixed", BASE_LINK, "lidar", xyz=_xyz(robot.lidar_position)))
    for name, position in (("left_camera", robot.left_camera_position), ("right_camera", robot.right_camera_position)):
        links.append(Link(name))
        joints.append(
            Joint(
                f"{name}_joint",
                "fixed",
                BASE_LINK,
                name,
                xyz=_xyz(position),
                rpy=look_at_rpy(position, robot.camera_target),
            )
        )

    # UR10 on the standard DH chain. The upper-arm and forearm tubes sit beside the DH plane, along the
    # parallel joint-2/3/4 axes: by shoulder_offset, and by shoulder_offset - elbow_offset.
    radii = arm.link_radii
    d = (arm.d1, 0.0, 0.0, arm.d4, arm.d5, arm.d6)
    a = (0.0, arm.a2, arm.a3, 0.0, 0.0, 0.0)
    base_height = arm.base_height
    upper_lateral = arm.shoulder_offset
    fore_lateral = arm.shoulder_offset - arm.elbow_offset
    links.append(Link("arm_base", (Shape("cylinder", (radii[0], base_height), (0.0, 0.0, base_height / 2)),)))
    joints.append(
        Joint("arm_mount", "fixed", BASE_LINK, "arm_base", xyz=_xyz(arm.mount_xyz), rpy=(0.0, 0.0, arm.mount_yaw))
    )
    along_x = (0.0, math.pi / 2, 0.0)
    arm_shapes: tuple[tuple[Shape, ...], ...] = (
        # shoulder: the pillar up to joint 2, and the joint-2 housing along its axis (-y here) out to the upper arm
        (
            Shape("cylinder", (radii[1], arm.d1 - base_height), (0.0, 0.0, (arm.d1 + base_height) / 2)),
            Shape(
                "cylinder",
                (radii[1], upper_lateral + radii[1]),
                (0.0, -(upper_lateral - radii[1]) / 2, arm.d1),
                (math.pi / 2, 0.0, 0.0),
            ),
        ),
        # upper arm: a capsule from joint 2 to joint 3 (along x)
        (Shape("capsule", (radii[2], abs(arm.a2)), (arm.a2 / 2, 0.0, upper_lateral), along_x),),
        # forearm: a capsule from joint 3 to joint 4, and the elbow housing on the joint-3 axis between the tubes
        (
            Shape("capsule", (radii[3], abs(arm.a3)), (arm.a3 / 2, 0.0, fore_lateral), along_x),
            Shape("cylinder", (radii[3], upper_lateral - fore_lateral), (0.0, 0.0, (upper_lateral + fore_lateral) / 2)),
        ),
        # wrist 1: housing around the joint-4 axis, centred where joint 5 crosses it
        (Shape("cylinder", (radii[4], arm.wrist_length), (0.0, 0.0, arm.d4)),),
        # wrist 2: housing around the joint-5 axis, centred where joint 6 crosses it
        (Shape("cylinder", (radii[5], arm.wrist_length), (0.0, 0.0, arm.d5)),),
        # wrist 3: the disc ending at the flange
        (Shape("cylinder", (radii[6], arm.flange_length), (0.0, 0.0, arm.d6 - arm.flange_length / 2)),),
    )
    parent = "arm_base"
    origin_xyz: tuple[float, float, float] = (0.0, 0.0, 0.0)
    origin_rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)
    for i, (joint_name, link_name) in enumerate(zip(ARM_JOINTS, ARM_LINKS, strict=True)):
        links.append(Link(link_name, arm_shapes[i]))
        joints.append(Joint(joint_name, "revolute", parent, link_name, xyz=origin_xyz, rpy=origin_rpy))
        parent = link_name
        origin_xyz = (a[i], 0.0, d[i])
        origin_rpy = (UR_ALPHA[i], 0.0, 0.0)
    links.append(Link(TOOL_LINK))
    joints.append(Joint("tool0_joint", "fixed", parent, TOOL_LINK, xyz=origin_xyz, rpy=origin_rpy))
    links.append(Link("hand_camera"))
    joints.append(Joint("hand_camera_joint", "fixed", TOOL_LINK, "hand_camera", xyz=_xyz(robot.hand_camera_offset)))

    # Gripper: a palm block from the flange to the hand base, two prismatic fingers closing along tool y,
    # each a pad at the tip and a back the full finger length behind it.
    palm_offset = gripper.palm_offset
    palm = Shape("box", (gripper.palm_thickness, gripper.outer_diameter, palm_offset), (0.0, 0.0, palm_offset / 2))
    links.append(Link("palm", (palm,)))
    joints.append(Joint("palm_joint", "fixed", TOOL_LINK, "palm"))
    pad_w, pad_t, pad_l = gripper.pad_size
    back_t = gripper.finger_width - pad_t
    if back_t <= 0.0:
        raise ValueError(
            f"gripper.pad_size's thickness {pad_t:g} leaves no finger behind the pad; keep it below "
            f"gripper.finger_width = {gripper.finger_width:g}"
        )
    finger = (
        Shape("box", (pad_w, pad_t, pad_l), (0.0, pad_t / 2, gripper.hand_depth - pad_l / 2)),
        Shape("box", (pad_w, back_t, gripper.hand_depth), (0.0, pad_t + back_t / 2, gripper.hand_depth / 2)),
    )
    for joint_name, link_name, yaw in zip(FINGER_JOINTS, FINGER_LINKS, (0.0, math.pi), strict=True):
        links.append(Link(link_name, finger))
        joints.append(
            Joint(
                joint_name,
                "prismatic",
                "palm",
                link_name,
                xyz=(0.0, 0.0, palm_offset),
                rpy=(0.0, 0.0, yaw),
                axis=(0.0, 1.0, 0.0),
            )
        )
    return RobotGeometry(tuple(links), tuple(joints))
