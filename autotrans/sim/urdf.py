"""Writes the robot's URDF from the configuration: base, basket, UR10 and gripper, primitive shapes only.

Run ``python -m autotrans.sim.urdf`` to regenerate ``assets/robots/autotrans_robot.urdf``
from the default configuration (a test checks the committed file matches byte for byte).

The model's tree, root first::

    world -(prismatic x)- base_x -(prismatic y)- base_y -(revolute z)- base
    base - basket, lidar, left_camera, right_camera, arm_base (UR10 DH frame 0)
    arm_base -(6 revolute, standard DH)- shoulder, upper_arm, forearm, wrist_1, wrist_2, wrist_3
    wrist_3 - tool0 (DH frame 6, the flange) - palm, hand_camera
    palm -(prismatic)- left_finger, right_finger (closing along tool0's y axis)

Sensor frames (links without shapes): ``left_camera`` and ``right_camera`` are optical frames
(x right, y down, z forward) at RobotConfig's positions looking at ``camera_target``;
``hand_camera`` has the flange's axes (z along the tool axis) at ``hand_camera_offset``; ``lidar``
has the base's axes. The chassis' collision box is the whole envelope ``base_size`` from the floor
up; the wheels are drawn only.

The base's root is carried on virtual planar joints of a fixed-base multibody (see
``autotrans.sim.base`` for why). Link ``i`` of the arm has the frame of DH frame ``i-1`` turned by
joint ``i``: joint ``i+1`` then sits at (a_i, 0, d_i) with its axis tilted by alpha_i, so the
chain is exactly the official standard-DH chain.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from autotrans.config import Config
from autotrans.files import write_atomic
from autotrans.resources import assets_dir

URDF_NAME = "autotrans_robot.urdf"

# Link names other modules rely on.
BASE_LINK = "base"
TOOL_LINK = "tool0"
PLANAR_JOINTS = ("base_x_joint", "base_y_joint", "base_yaw_joint")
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

# The virtual planar joints' range and speed limit: far beyond any world and any command, so they never bind
# (the base's real limits are BaseConfig's, applied by autotrans.sim.base).
PLANAR_RANGE = 1.0e4
PLANAR_SPEED_LIMIT = 100.0


def urdf_path() -> Path:
    """Where the generated URDF lives."""
    return assets_dir() / "robots" / URDF_NAME


def _f(value: float) -> str:
    """A number as URDF text: short, exact enough, and the same on every machine."""
    text = f"{float(value):.9g}"
    return "0" if text == "-0" else text


def _v(values: tuple[float, ...] | np.ndarray | list[float]) -> str:
    return " ".join(_f(v) for v in values)


@dataclass
class _Shape:
    kind: str  # "box", "cylinder" or "capsule"
    size: tuple[float, ...]  # box (x, y, z); cylinder/capsule (radius, length)
    xyz: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)
    collide: bool = True
    visual: bool = True

    def geometry(self) -> str:
        if self.kind == "box":
            return f'<box size="{_v(self.size)}"/>'
        return f'<{self.kind} radius="{_f(self.size[0])}" length="{_f(self.size[1])}"/>'

    def inertia(self, mass: float) -> tuple[float, float, float]:
        if self.kind == "box":
            x, y, z = self.size
            return (mass * (y * y + z * z) / 12, mass * (x * x + z * z) / 12, mass * (x * x + y * y) / 12)
        r, length = self.size
        if self.kind == "capsule":
            length += 2 * r  # close enough for a link's inertia: the capsule as a cylinder over its full length
        side = mass * (3 * r * r + length * length) / 12
        return (side, side, mass * r * r / 2)


@dataclass
class _Link:
    name: str
    mass: float
    shapes: list[_Shape] = field(default_factory=list)
    colour: str = "grey"
    contact: str = ""

    def xml(self) -> str:
        lines = [f'  <link name="{self.name}">']
        if self.mass > 0:
            main = self.shapes[0] if self.shapes else _Shape("box", (0.01, 0.01, 0.01))
            ixx, iyy, izz = main.inertia(self.mass)
            lines += [
                "    <inertial>",
                f'      <origin xyz="{_v(main.xyz)}" rpy="{_v(main.rpy)}"/>',
                f'      <mass value="{_f(self.mass)}"/>',
                f'      <inertia ixx="{_f(ixx)}" ixy="0" ixz="0" iyy="{_f(iyy)}" iyz="0" izz="{_f(izz)}"/>',
                "    </inertial>",
            ]
        for shape in self.shapes:
            origin = f'<origin xyz="{_v(shape.xyz)}" rpy="{_v(shape.rpy)}"/>'
            if shape.visual:
                lines += [
                    "    <visual>",
                    f"      {origin}",
                    f"      <geometry>{shape.geometry()}</geometry>",
                    f'      <material name="{self.colour}"/>',
                    "    </visual>",
                ]
            if shape.collide:
                lines += [
                    "    <collision>",
                    f"      {origin}",
                    f"      <geometry>{shape.geometry()}</geometry>",
                    "    </collision>",
                ]
        if self.contact:
            lines.append(self.contact)
        lines.append("  </link>")
        return "\n".join(lines)


@dataclass
class _Joint:
    name: str
    kind: str
    parent: str
    child: str
    xyz: tuple[float, float, float] | np.ndarray = (0.0, 0.0, 0.0)
    rpy: tuple[float, float, float] | np.ndarray = (0.0, 0.0, 0.0)
    axis: tuple[float, float, float] = (0.0, 0.0, 1.0)
    limits: tuple[float, float, float, float] | None = None  # lower, upper, effort, velocity

    def xml(self) -> str:
        lines = [
            f'  <joint name="{self.name}" type="{self.kind}">',
            f'    <parent link="{self.parent}"/>',
            f'    <child link="{self.child}"/>',
            f'    <origin xyz="{_v(tuple(self.xyz))}" rpy="{_v(tuple(self.rpy))}"/>',
        ]
        if self.kind != "fixed":
            lines.append(f'    <axis xyz="{_v(self.axis)}"/>')
        if self.limits is not None:
            lower, upper, effort, velocity = self.limits
            lines.append(
                f'    <limit lower="{_f(lower)}" upper="{_f(upper)}" effort="{_f(effort)}" velocity="{_f(velocity)}"/>'
            )
        lines.append("  </joint>")
        return "\n".join(lines)


def _look_at_rpy(position: tuple[float, float, float], target: tuple[float, float, float]) -> np.ndarray:
    """URDF rpy of an optical frame (x right, y down, z forward) at ``position`` looking at ``target``."""
    z = np.asarray(target, float) - np.asarray(position, float)
    z /= np.linalg.norm(z)
    x = np.cross(z, (0.0, 0.0, 1.0))
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    return Rotation.from_matrix(np.column_stack([x, y, z])).as_euler("xyz")


def build_urdf(config: Config) -> str:
    """The robot's URDF text for ``config``: deterministic, so the same config gives the same bytes.

    Args:
        config: the configuration; robot, arm, gripper and sim.model sections are used.

    Returns:
        The URDF document.
    """
    robot, arm, grip, model = config.robot, config.arm, config.gripper, config.sim.model
    links: list[_Link] = []
    joints: list[_Joint] = []
    frame_mass = model.frame_mass
    big = config.sim.base_motor_force

    # Virtual planar joints: the base is carried by velocity motors on these (autotrans.sim.base).
    links.append(_Link("world", 0.0))
    links.append(_Link("base_x", frame_mass))
    links.append(_Link("base_y", frame_mass))
    joints.append(
        _Joint(
            "base_x_joint",
            "prismatic",
            "world",
            "base_x",
            axis=(1, 0, 0),
            limits=(-PLANAR_RANGE, PLANAR_RANGE, big, PLANAR_SPEED_LIMIT),
        )
    )
    joints.append(
        _Joint(
            "base_y_joint",
            "prismatic",
            "base_x",
            "base_y",
            axis=(0, 1, 0),
            limits=(-PLANAR_RANGE, PLANAR_RANGE, big, PLANAR_SPEED_LIMIT),
        )
    )

    # Chassis: the collision box is the whole envelope (so short obstacles count); wheels are drawn only.
    length, width, height = robot.base_size
    chassis = _Link(
        "base",
        robot.base_mass,
        colour="yellow",
        shapes=[
            _Shape("box", (length, width, height), (0.0, 0.0, height / 2), collide=True),
        ],
    )
    # The first shape gives the inertia; draw the whole box only as collision, the body above the wheels as visual.
    chassis.shapes[0].visual = False
    chassis.shapes.append(
        _Shape(
            "box",
            (length, width, height - model.chassis_bottom),
            (0.0, 0.0, (height + model.chassis_bottom) / 2),
            collide=False,
        )
    )
    wheel_x = length / 2 - model.wheel_radius
    wheel_y = width / 2 - model.wheel_width / 2
    for sx in (1, -1):
        for sy in (1, -1):
            chassis.shapes.append(
                _Shape(
                    "cylinder",
                    (model.wheel_radius, model.wheel_width),
                    (sx * wheel_x, sy * wheel_y, model.wheel_radius),
                    (math.pi / 2, 0.0, 0.0),
                    collide=False,
                )
            )
    links.append(chassis)
    joints.append(
        _Joint(
            "base_yaw_joint",
            "revolute",
            "base_y",
            "base",
            axis=(0, 0, 1),
            limits=(-PLANAR_RANGE, PLANAR_RANGE, big, PLANAR_SPEED_LIMIT),
        )
    )

    # Basket: four walls standing on the deck, open at the top; its floor is the deck.
    inner_l, inner_w, inner_h = robot.basket_size
    wall = model.basket_wall
    basket = _Link("basket", model.basket_mass, colour="blue")
    z = inner_h / 2
    basket.shapes += [
        _Shape("box", (wall, inner_w + 2 * wall, inner_h), (inner_l / 2 + wall / 2, 0.0, z)),
        _Shape("box", (wall, inner_w + 2 * wall, inner_h), (-inner_l / 2 - wall / 2, 0.0, z)),
        _Shape("box", (inner_l, wall, inner_h), (0.0, inner_w / 2 + wall / 2, z)),
        _Shape("box", (inner_l, wall, inner_h), (0.0, -inner_w / 2 - wall / 2, z)),
    ]
    links.append(basket)
    joints.append(
        _Joint("basket_joint", "fixed", "base", "basket", xyz=(robot.basket_xy[0], robot.basket_xy[1], height))
    )

    # Sensor frames (massless in spirit): lidar with the base's axes, cameras as optical frames.
    links.append(_Link("lidar", frame_mass))
    joints.append(_Joint("lidar_joint", "fixed", "base", "lidar", xyz=robot.lidar_position))
    for name, position in (("left_camera", robot.left_camera_position), ("right_camera", robot.right_camera_position)):
        links.append(_Link(name, frame_mass))
        joints.append(
            _Joint(
                f"{name}_joint", "fixed", "base", name, xyz=position, rpy=_look_at_rpy(position, robot.camera_target)
            )
        )

    # UR10 on the standard DH chain.
    radii = arm.link_radii
    masses = model.arm_masses
    d = (arm.d1, 0.0, 0.0, arm.d4, arm.d5, arm.d6)
    a = (0.0, arm.a2, arm.a3, 0.0, 0.0, 0.0)
    base_height = model.arm_base_height
    upper_lateral = arm.shoulder_offset
    fore_lateral = arm.shoulder_offset - arm.elbow_offset
    arm_base = _Link(
        "arm_base", masses[0], [_Shape("cylinder", (radii[0], base_height), (0, 0, base_height / 2))], colour="grey"
    )
    links.append(arm_base)
    joints.append(_Joint("arm_mount", "fixed", "base", "arm_base", xyz=arm.mount_xyz, rpy=(0, 0, arm.mount_yaw)))

    shoulder_span = upper_lateral + radii[1]
    shapes: list[list[_Shape]] = [
        # shoulder: the pillar up to joint 2 and the joint-2 housing along its axis (-y here) out to the upper arm
        [
            _Shape("cylinder", (radii[1], arm.d1 - base_height), (0, 0, (arm.d1 + base_height) / 2)),
            _Shape(
                "cylinder", (radii[1], shoulder_span), (0, -(upper_lateral - radii[1]) / 2, arm.d1), (math.pi / 2, 0, 0)
            ),
        ],
        # upper arm: a capsule from joint 2 to joint 3 (along x), offset along the joint axis
        [_Shape("capsule", (radii[2], abs(arm.a2)), (arm.a2 / 2, 0, upper_lateral), (0, math.pi / 2, 0))],
        # forearm: a capsule from joint 3 to joint 4
        [_Shape("capsule", (radii[3], abs(arm.a3)), (arm.a3 / 2, 0, fore_lateral), (0, math.pi / 2, 0))],
        # wrist 1: housing around the joint-4 axis, centred where joint 5 crosses it
        [_Shape("cylinder", (radii[4], model.wrist_length), (0, 0, arm.d4))],
        # wrist 2: housing around the joint-5 axis, centred where joint 6 crosses it
        [_Shape("cylinder", (radii[5], model.wrist_length), (0, 0, arm.d5))],
        # wrist 3: the disc ending at the flange
        [_Shape("cylinder", (radii[6], model.flange_length), (0, 0, arm.d6 - model.flange_length / 2))],
    ]
    parent = "arm_base"
    origin_xyz: tuple[float, float, float] = (0.0, 0.0, 0.0)
    origin_rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)
    for i, (joint_name, link_name) in enumerate(zip(ARM_JOINTS, ARM_LINKS, strict=True)):
        links.append(_Link(link_name, masses[i + 1], shapes[i], colour="silver"))
        joints.append(
            _Joint(
                joint_name,
                "revolute",
                parent,
                link_name,
                xyz=origin_xyz,
                rpy=origin_rpy,
                limits=(arm.joint_min[i], arm.joint_max[i], arm.max_effort[i], arm.max_velocity[i]),
            )
        )
        parent = link_name
        origin_xyz = (a[i], 0.0, d[i])
        origin_rpy = (UR_ALPHA[i], 0.0, 0.0)
    links.append(_Link(TOOL_LINK, frame_mass))
    joints.append(_Joint("tool0_joint", "fixed", parent, TOOL_LINK, xyz=origin_xyz, rpy=origin_rpy))
    links.append(_Link("hand_camera", frame_mass))
    joints.append(_Joint("hand_camera_joint", "fixed", TOOL_LINK, "hand_camera", xyz=robot.hand_camera_offset))

    # Gripper: palm block from the flange to the hand base, two prismatic fingers closing along tool y.
    palm_x, palm_y = model.palm_size
    links.append(
        _Link(
            "palm",
            model.gripper_mass,
            [_Shape("box", (palm_x, palm_y, grip.palm_offset), (0, 0, grip.palm_offset / 2))],
            colour="dark",
        )
    )
    joints.append(_Joint("palm_joint", "fixed", TOOL_LINK, "palm"))
    pad_w, pad_t, pad_l = grip.pad_size
    back_t = max(grip.finger_width - pad_t, 1e-3)
    contact = (
        f'    <contact>\n      <lateral_friction value="{_f(config.sim.pad_friction)}"/>\n'
        "      <friction_anchor/>\n    </contact>"
    )
    half_open = grip.max_width / 2
    for joint_name, link_name, yaw in zip(FINGER_JOINTS, FINGER_LINKS, (0.0, math.pi), strict=True):
        # Joint position = distance of the pad's inner face from the centre line; pad at the finger's tip.
        finger = _Link(
            link_name,
            model.finger_mass,
            [
                _Shape("box", (pad_w, pad_t, pad_l), (0, pad_t / 2, grip.hand_depth - pad_l / 2)),
                _Shape("box", (pad_w, back_t, grip.hand_depth), (0, pad_t + back_t / 2, grip.hand_depth / 2)),
            ],
            colour="dark",
            contact=contact,
        )
        links.append(finger)
        joints.append(
            _Joint(
                joint_name,
                "prismatic",
                "palm",
                link_name,
                xyz=(0, 0, grip.palm_offset),
                rpy=(0, 0, yaw),
                axis=(0, 1, 0),
                limits=(0.0, half_open, grip.max_force, grip.finger_speed),
            )
        )

    materials = {
        "grey": "0.5 0.5 0.5 1",
        "yellow": "0.85 0.7 0.1 1",
        "blue": "0.2 0.3 0.7 1",
        "silver": "0.75 0.75 0.78 1",
        "dark": "0.15 0.15 0.15 1",
    }
    out = [
        '<?xml version="1.0"?>',
        "<!-- Generated by autotrans.sim.urdf from the default configuration; do not edit. -->",
        '<robot name="autotrans_robot">',
    ]
    for name, rgba in materials.items():
        out.append(f'  <material name="{name}"><color rgba="{rgba}"/></material>')
    out += [link.xml() for link in links]
    out += [joint.xml() for joint in joints]
    out.append("</robot>")
    return "\n".join(out) + "\n"


def write_urdf(config: Config, path: Path | None = None) -> Path:
    """Write the URDF for ``config`` atomically and return its path (the packaged asset by default)."""
    return write_atomic(urdf_path() if path is None else path, build_urdf(config))


def main() -> None:
    """Regenerate the committed URDF from the default configuration."""
    print(write_urdf(Config()))


if __name__ == "__main__":
    main()
