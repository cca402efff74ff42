"""Writes the robot's URDF from the configuration: ``autotrans.robot_geometry``'s links and joints as URDF.

Run ``python -m autotrans.sim.urdf`` to regenerate ``assets/robots/autotrans_robot.urdf``
from the default configuration (a test checks the committed file matches byte for byte).

The shapes, link frames and joint origins are the robot geometry's (the collision scene that prunes
grasps is built from the same description); this module adds what only the simulator needs: masses
and inertia (of each link's first shape), colours, joint limits, the pads' friction, and the virtual
planar joints that carry the base. The model's tree, root first::

    world -(prismatic x)- base_x -(prismatic y)- base_y -(revolute z)- base
    base - ... as in autotrans.robot_geometry

The base's root is carried on virtual planar joints of a fixed-base multibody (see
``autotrans.sim.base`` for why).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from autotrans.config import Config
from autotrans.files import write_atomic
from autotrans.package_data import assets_dir
from autotrans.robot_geometry import (
    ARM_JOINTS,
    ARM_LINKS,
    BASE_LINK,
    BODY_LINKS,
    FINGER_JOINTS,
    FINGER_LINKS,
    HAND_LINKS,
    TOOL_LINK,
    Joint,
    Shape,
    robot_geometry,
)

# Re-exported: the simulator finds links and joints by these names.
__all__ = [
    "ARM_JOINTS",
    "ARM_LINKS",
    "BASE_LINK",
    "BODY_LINKS",
    "FINGER_JOINTS",
    "FINGER_LINKS",
    "HAND_LINKS",
    "PLANAR_JOINTS",
    "TOOL_LINK",
    "URDF_NAME",
    "build_urdf",
    "urdf_path",
    "write_urdf",
]

URDF_NAME = "autotrans_robot.urdf"
PLANAR_JOINTS = ("base_x_joint", "base_y_joint", "base_yaw_joint")

# The virtual planar joints' range and speed limit: far beyond any world and any command, so they never bind
# (the base's real limits are BaseConfig's, applied by autotrans.sim.base).
PLANAR_RANGE = 1.0e4
PLANAR_SPEED_LIMIT = 100.0

# A link with a mass but no shape (a sensor frame) gets the inertia of a small box this big (m).
_FRAME_INERTIA_BOX = Shape("box", (0.01, 0.01, 0.01))


def urdf_path() -> Path:
    """Where the generated URDF lives."""
    return assets_dir() / "robots" / URDF_NAME


def _f(value: float) -> str:
    """A number as URDF text: short, exact enough, and the same on every machine."""
    text = f"{float(value):.9g}"
    return "0" if text == "-0" else text


def _v(values: tuple[float, ...]) -> str:
    return " ".join(_f(v) for v in values)


def _geometry_xml(shape: Shape) -> str:
    if shape.kind == "box":
        return f'<box size="{_v(shape.size)}"/>'
    return f'<{shape.kind} radius="{_f(shape.size[0])}" length="{_f(shape.size[1])}"/>'


def _inertia(shape: Shape, mass: float) -> tuple[float, float, float]:
    """Principal moments of ``mass`` spread over ``shape``, about the shape's centre and axes."""
    if shape.kind == "box":
        x, y, z = shape.size
        return (mass * (y * y + z * z) / 12, mass * (x * x + z * z) / 12, mass * (x * x + y * y) / 12)
    r, length = shape.size
    if shape.kind == "capsule":
        length += 2 * r  # close enough for a link's inertia: the capsule as a cylinder over its full length
    side = mass * (3 * r * r + length * length) / 12
    return (side, side, mass * r * r / 2)


@dataclass
class _Link:
    name: str
    mass: float
    shapes: list[Shape] = field(default_factory=list)
    colour: str = "grey"
    contact: str = ""

    def xml(self) -> str:
        lines = [f'  <link name="{self.name}">']
        if self.mass > 0:
            main = self.shapes[0] if self.shapes else _FRAME_INERTIA_BOX
            ixx, iyy, izz = _inertia(main, self.mass)
            lines += [
                "    <inertial>",
                f'      <origin xyz="{_v(main.xyz)}" rpy="{_v(main.rpy)}"/>',
                f'      <mass value="{_f(self.mass)}"/>',
                f'      <inertia ixx="{_f(ixx)}" ixy="0" ixz="0" iyy="{_f(iyy)}" iyz="0" izz="{_f(izz)}"/>',
                "    </inertial>",
            ]
        for shape in self.shapes:
            origin = f'<origin xyz="{_v(shape.xyz)}" rpy="{_v(shape.rpy)}"/>'
            if shape.visible:
                lines += [
                    "    <visual>",
                    f"      {origin}",
                    f"      <geometry>{_geometry_xml(shape)}</geometry>",
                    f'      <material name="{self.colour}"/>',
                    "    </visual>",
                ]
            if shape.collides:
                lines += [
                    "    <collision>",
                    f"      {origin}",
                    f"      <geometry>{_geometry_xml(shape)}</geometry>",
                    "    </collision>",
                ]
        if self.contact:
            lines.append(self.contact)
        lines.append("  </link>")
        return "\n".join(lines)


def _joint_xml(joint: Joint, limits: tuple[float, float, float, float] | None) -> str:
    """A joint as URDF; ``limits`` are (lower, upper, effort, velocity) for a moving joint."""
    lines = [
        f'  <joint name="{joint.name}" type="{joint.kind}">',
        f'    <parent link="{joint.parent}"/>',
        f'    <child link="{joint.child}"/>',
        f'    <origin xyz="{_v(joint.xyz)}" rpy="{_v(joint.rpy)}"/>',
    ]
    if joint.kind != "fixed":
        lines.append(f'    <axis xyz="{_v(joint.axis)}"/>')
    if limits is not None:
        lower, upper, effort, velocity = limits
        lines.append(
            f'    <limit lower="{_f(lower)}" upper="{_f(upper)}" effort="{_f(effort)}" velocity="{_f(velocity)}"/>'
        )
    lines.append("  </joint>")
    return "\n".join(lines)


def _masses(config: Config) -> dict[str, float]:
    """Each link's mass (kg): the base's, the model's, and ``frame_mass`` for frames without shapes."""
    model = config.sim.model
    masses = {BASE_LINK: config.robot.base_mass, "basket": model.basket_mass, "palm": model.gripper_mass}
    masses |= dict(zip(("arm_base", *ARM_LINKS), model.arm_masses, strict=True))
    masses |= {name: model.finger_mass for name in FINGER_LINKS}
    return masses


def build_urdf(config: Config) -> str:
    """The robot's URDF text for ``config``: deterministic, so the same config gives the same bytes.

    Args:
        config: the configuration; the robot, arm and gripper sections give the geometry
            (``autotrans.robot_geometry``), sim and sim.model the masses, friction and motor forces.

    Returns:
        The URDF document.
    """
    geometry = robot_geometry(config.robot, config.arm, config.gripper)
    arm, grip = config.arm, config.gripper
    frame_mass = config.sim.model.frame_mass
    big = config.sim.base_motor_force
    planar_limits = (-PLANAR_RANGE, PLANAR_RANGE, big, PLANAR_SPEED_LIMIT)

    # Virtual planar joints: the base is carried by velocity motors on these (autotrans.sim.base).
    links = [_Link("world", 0.0), _Link("base_x", frame_mass), _Link("base_y", frame_mass)]
    planar = [
        Joint("base_x_joint", "prismatic", "world", "base_x", axis=(1, 0, 0)),
        Joint("base_y_joint", "prismatic", "base_x", "base_y", axis=(0, 1, 0)),
        Joint("base_yaw_joint", "revolute", "base_y", BASE_LINK, axis=(0, 0, 1)),
    ]

    masses = _masses(config)
    colours = {BASE_LINK: "yellow", "basket": "blue", "arm_base": "grey", "palm": "dark"}
    colours |= {name: "silver" for name in ARM_LINKS} | {name: "dark" for name in FINGER_LINKS}
    contact = (
        f'    <contact>\n      <lateral_friction value="{_f(config.sim.pad_friction)}"/>\n'
        "      <friction_anchor/>\n    </contact>"
    )
    for link in geometry.links:
        links.append(
            _Link(
                link.name,
                masses.get(link.name, frame_mass),
                list(link.shapes),
                colour=colours.get(link.name, "grey"),
                contact=contact if link.name in FINGER_LINKS else "",
            )
        )
    limits = {
        name: (arm.joint_min[i], arm.joint_max[i], arm.max_effort[i], arm.max_velocity[i])
        for i, name in enumerate(ARM_JOINTS)
    }
    limits |= {name: (0.0, grip.max_width / 2, grip.max_force, grip.finger_speed) for name in FINGER_JOINTS}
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
    out += [_joint_xml(joint, planar_limits) for joint in planar]
    out += [_joint_xml(joint, limits.get(joint.name)) for joint in geometry.joints]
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
