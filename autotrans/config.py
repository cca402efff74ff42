"""Every tunable number of autotrans, with the paper's value as the default.

Parameters are typed dataclasses, one section per concern. A run's configuration is the defaults,
then a TOML file (``--config FILE``), then ``--set section.key=value`` overrides, in that order.
Unknown keys, wrong types and values out of range are refused with one clear line naming the
file (or the ``--set``), the key and the fix.

Each field may carry metadata: ``help`` (one line, shown by ``autotrans config``), ``min`` /
``max`` (inclusive bounds) and ``choices``. Sections may nest: ``grasping.hand.depth``.

Where a default comes from the paper or a vendor sheet, the ``help`` says so; REFERENCE.md in the
project's shared material holds the sources.
"""

from __future__ import annotations

import dataclasses
import tomllib
import types
import typing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from autotrans.errors import InputError


def param(default: Any, help: str, *, min: float | None = None, max: float | None = None,
          choices: tuple[Any, ...] | None = None) -> Any:
    """A config field with its one-line help and its bounds."""
    metadata: dict[str, Any] = {"help": help}
    if min is not None:
        metadata["min"] = min
    if max is not None:
        metadata["max"] = max
    if choices is not None:
        metadata["choices"] = choices
    if isinstance(default, (list, dict, set)):
        raise TypeError("use a tuple for sequence defaults so configs stay immutable")
    return field(default=default, metadata=metadata)


def section(cls: type) -> Any:
    """A nested section field whose default is the section's own defaults."""
    return field(default_factory=cls)


# --------------------------------------------------------------------------------------------------
# Sections
# --------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class EngineConfig:
    """The tree engine: loading and ticking."""

    tick_rate_hz: float = param(40.0, "tree ticks per simulated second (the paper's controller ran at 40 Hz)",
                                min=1.0, max=1000.0)
    max_tree_file_bytes: int = param(1_048_576, "largest tree file the loader reads", min=1024)
    max_loops_per_tick: int = param(
        10_000,
        "cap on the cycles Repeat/RetryUntilSuccessful run inside one tick before yielding RUNNING, "
        "so a forever loop over a synchronous child cannot hang a run",
        min=1,
    )


@dataclass(frozen=True)
class RunConfig:
    """One run of a tree."""

    time_budget_s: float = param(3600.0, "simulated seconds a run may take before it is stopped as failed",
                                 min=0.001)
    runs_dir: str = param("runs", "where run folders are written unless --out is given")


@dataclass(frozen=True)
class ArmConfig:
    """The UR10 (CB3): standard DH parameters, limits, and where it sits on the base.

    Sources: Universal Robots' DH table and ur_description's joint_limits.yaml (REFERENCE.md, "UR10").
    """

    d1: float = param(0.1273, "DH d1 (m)")
    a2: float = param(-0.612, "DH a2 (m)")
    a3: float = param(-0.5723, "DH a3 (m)")
    d4: float = param(0.163941, "DH d4 (m)")
    d5: float = param(0.1157, "DH d5 (m)")
    d6: float = param(0.0922, "DH d6 (m)")
    joint_min: tuple[float, ...] = param(
        (-6.283185, -6.283185, -3.141593, -6.283185, -6.283185, -6.283185),
        "lower joint limits (rad); the elbow is +-180 degrees as in the ROS model")
    joint_max: tuple[float, ...] = param(
        (6.283185, 6.283185, 3.141593, 6.283185, 6.283185, 6.283185), "upper joint limits (rad)")
    max_velocity: tuple[float, ...] = param(
        (2.094395, 2.094395, 3.141593, 3.141593, 3.141593, 3.141593),
        "joint speed limits (rad/s): 120 deg/s base and shoulder, 180 deg/s the others")
    max_effort: tuple[float, ...] = param((330.0, 330.0, 150.0, 56.0, 56.0, 56.0), "joint torque limits (N m)")
    link_radii: tuple[float, ...] = param(
        (0.075, 0.075, 0.075, 0.06, 0.046, 0.046, 0.045),
        "collision radii of base, shoulder, upper arm, forearm, wrist 1, wrist 2, wrist 3 (m)")
    mount_xyz: tuple[float, float, float] = param(
        (0.52, 0.0, 0.83), "position of the arm's DH base frame in the robot base frame (m): front of the top deck")
    mount_yaw: float = param(3.141593, "yaw of the DH base frame in the base frame (rad); pi makes q = 0 reach forward")
    home: tuple[float, ...] = param(
        (0.0, -2.0, 2.3, -1.87, -1.5708, 0.0), "joint positions of the stowed pose, hand over the deck (rad)")


@dataclass(frozen=True)
class GripperConfig:
    """A Robotiq-2F-85-like parallel gripper, and the hand geometry grasp detection assumes.

    Sources: Robotiq's sheet (stroke 0-85 mm, grip force 20-235 N, payload 5 kg); GPD's UR5 hand
    geometry for an 85 mm hand (REFERENCE.md, "GPD", "Gripper").
    """

    max_width: float = param(0.085, "widest opening between the pads (m)", min=0.0)
    min_force: float = param(20.0, "weakest grip (N)", min=0.0)
    max_force: float = param(235.0, "strongest grip (N)", min=0.0)
    payload: float = param(5.0, "rated payload (kg)", min=0.0)
    finger_speed: float = param(0.15, "pad closing speed (m/s)", min=0.001)
    pad_size: tuple[float, float, float] = param(
        (0.022, 0.00635, 0.0375), "pad box: width across the finger, thickness, length along the approach (m)")
    finger_width: float = param(0.01, "finger thickness along the closing direction, for grasp detection (m)")
    outer_diameter: float = param(0.105, "distance across the outside of both open fingers (m)")
    hand_depth: float = param(0.06, "finger length from the hand base to the tips (m)")
    hand_height: float = param(0.02, "finger extent along the hand axis (m)")
    palm_offset: float = param(0.10, "distance from the arm's flange to the hand base along the tool axis (m)")


@dataclass(frozen=True)
class RobotConfig:
    """The mobile base and what is mounted on it (a Clearpath-Warthog-sized robot).

    Source: the paper's hardware section (REFERENCE.md, "The paper"). Mount positions are ours:
    the paper gives no drawing.
    """

    base_size: tuple[float, float, float] = param((1.52, 1.38, 0.83), "base length, width, height (m)")
    base_mass: float = param(280.0, "base mass (kg); a Warthog weighs about 280 kg", min=1.0)
    basket_size: tuple[float, float, float] = param(
        (0.51, 0.605, 0.195), "basket inside length, width, height (m), open at the top")
    basket_xy: tuple[float, float] = param((-0.18, 0.0), "basket centre on the top deck, base frame (m)")
    left_camera_position: tuple[float, float, float] = param(
        (0.72, 0.52, 0.95), "left fixed camera position, base frame (m)")
    right_camera_position: tuple[float, float, float] = param(
        (0.72, -0.52, 0.95), "right fixed camera position, base frame (m)")
    camera_target: tuple[float, float, float] = param(
        (1.35, 0.0, 0.0), "point on the floor both fixed cameras look at, base frame (m)")
    lidar_position: tuple[float, float, float] = param(
        (0.80, 0.0, 0.40), "lidar position at the front, base frame (m)")
    hand_camera_offset: tuple[float, float, float] = param(
        (0.0, 0.07, 0.04), "hand-eye camera position in the flange frame (m), looking along the tool axis")


@dataclass(frozen=True)
class GraspingConfig:
    """GPD-style grasp candidate detection and its weights-free geometric score.

    Sources: GPD's cfg/ros_eigen_params.cfg and code defaults (atenpas/gpd), the paper's 500 seeds and
    top K = 50, the paper's aperture limits (REFERENCE.md, "GPD", "The paper"). The hand geometry
    comes from the gripper section.
    """

    num_seeds: int = param(500, "random seed points per detection (the paper ran GPD with 500 samples)", min=1)
    voxel_size: float = param(0.003, "voxel edge for thinning the cloud (m; GPD's 3 mm)", min=1e-4)
    normals_radius: float = param(0.03, "neighbourhood radius for surface normals (m; GPD's 3 cm)", min=1e-4)
    normals_support_voxel: float = param(
        0.0, "group normal neighbours into cells this big (m); 0 = every neighbour, as GPD; 0.01 is ~6x faster, "
        "median error 0.2 deg", min=0.0)
    frame_radius: float = param(0.01, "radius of the normals that make a seed's local frame (m; GPD nn_radius)",
                                min=1e-4)
    num_orientations: int = param(8, "hand orientations about the curvature axis, over [-90, 90) degrees (GPD)",
                                  min=1)
    num_finger_placements: int = param(10, "lateral finger placements per orientation (GPD, hard-coded 10)", min=2)
    init_bite: float = param(0.01, "how far the fingers first reach past the seed along the approach (m; GPD)",
                             min=0.0)
    deepen_step: float = param(0.005, "step for pushing the hand deeper onto the object (m; GPD)", min=1e-4)
    friction_cone_deg: float = param(20.0, "friction cone half-angle for viable jaw contacts (deg; GPD)",
                                     min=0.0, max=90.0)
    min_viable: int = param(6, "viable contacts per jaw for a FULL antipodal grasp; support saturates here (GPD)",
                            min=1)
    extremal_threshold: float = param(0.003, "contacts lie within this of a jaw's extreme closing point (m; GPD)",
                                      min=0.0)
    min_width: float = param(0.005, "narrowest grasp kept (m; the paper's aperture limit alpha)", min=0.0)
    aperture_margin: float = param(
        0.005, "width margin to the aperture limits that counts as full (m; the paper's clearance gamma)", min=1e-6)
    clearance_full: float = param(
        0.005, "finger-to-nearest-point gap that counts as full clearance (m; the paper's gamma)", min=1e-6)
    workspace_min: tuple[float, float, float] = param(
        (-10.0, -10.0, -10.0), "lower corner of the crop box, cloud frame (m); large so nothing is cut by default")
    workspace_max: tuple[float, float, float] = param(
        (10.0, 10.0, 10.0), "upper corner of the crop box, cloud frame (m)")
    nms_distance: float = param(0.02, "grasps nearer than this AND within nms_angle_deg of a better one are dropped "
                                "(m; about one 22 mm pad width: closer grasps press on the same patch)", min=0.0)
    nms_angle_deg: float = param(20.0, "rotation angle for NMS (deg; the friction cone half-angle)", min=0.0, max=180.0)
    top_k: int = param(50, "grasps returned, best first (the paper's K = 50)", min=1)
    visibility_bin: float = param(
        0.005, "angular bin of the depth maps that tell seen-free space (rad; ~1.5 voxels at 1 m)", min=1e-5)
    visibility_margin: float = param(
        0.005, "depth tolerance when testing whether a finger is in seen-free space (m; depth noise at ~1 m)",
        min=0.0)
    finger_samples: int = param(4, "points along each finger tested for seen-free space", min=1)
    weight_antipodal: float = param(
        2.0, "score weight of antipodal quality: force closure is what holds the object, so it counts double",
        min=0.0)
    weight_support: float = param(1.0, "score weight of contacts per jaw (patch size; GPD's FULL test)", min=0.0)
    weight_bite: float = param(1.0, "score weight of bite depth (object length between the pads)", min=0.0)
    weight_clearance: float = param(1.0, "score weight of finger clearance (tolerance to cloud noise)", min=0.0)
    weight_aperture: float = param(1.0, "score weight of width margin to the aperture limits", min=0.0)


@dataclass(frozen=True)
class Config:
    """The whole configuration."""

    engine: EngineConfig = section(EngineConfig)
    run: RunConfig = section(RunConfig)
    robot: RobotConfig = section(RobotConfig)
    arm: ArmConfig = section(ArmConfig)
    gripper: GripperConfig = section(GripperConfig)
    grasping: GraspingConfig = section(GraspingConfig)


# --------------------------------------------------------------------------------------------------
# Loading and overriding
# --------------------------------------------------------------------------------------------------


def load(config_file: str | Path | None = None, overrides: typing.Sequence[str] = ()) -> Config:
    """Build a configuration from the defaults, an optional TOML file and ``section.key=value`` overrides.

    Raises:
        InputError: on an unreadable file, an unknown key, a wrong type or a value out of range.
    """
    config = Config()
    if config_file is not None:
        path = Path(config_file)
        try:
            data = tomllib.loads(path.read_text(encoding="utf-8"))
        except OSError as error:
            raise InputError(f"{path}: cannot read the config file ({error.strerror}); check the path") from None
        except tomllib.TOMLDecodeError as error:
            raise InputError(f"{path}: not valid TOML ({error}); fix the syntax") from None
        config = _merge(config, data, origin=str(path), prefix="")
    for override in overrides:
        key, sep, text = override.partition("=")
        if not sep or not key.strip():
            raise InputError(f"--set {override!r}: expected section.key=value, e.g. --set engine.tick_rate_hz=20")
        config = set_value(config, key.strip(), text.strip(), origin=f"--set {override}")
    return config


def set_value(config: Any, dotted_key: str, text: str, origin: str, prefix: str = "") -> Any:
    """Return a copy of ``config`` with ``dotted_key`` set from its text form."""
    head, _, rest = dotted_key.partition(".")
    name = f"{prefix}{head}"
    fields = {f.name: f for f in dataclasses.fields(config)}
    if head not in fields:
        raise InputError(f"{origin}: unknown key {name!r}; known here: {', '.join(fields)}")
    current = getattr(config, head)
    if dataclasses.is_dataclass(current):
        if not rest:
            raise InputError(f"{origin}: {name!r} is a section; name one of its keys, e.g. {name}."
                             f"{dataclasses.fields(current)[0].name}")
        return dataclasses.replace(config, **{head: set_value(current, rest, text, origin, f"{name}.")})
    if rest:
        raise InputError(f"{origin}: {name!r} is a value, not a section; drop '.{rest}'")
    value = _parse_text(typing.get_type_hints(type(config))[head], name, text, origin)
    return dataclasses.replace(config, **{head: _checked(fields[head], value, origin, name)})


def _merge(config: Any, data: dict[str, Any], origin: str, prefix: str) -> Any:
    fields = {f.name: f for f in dataclasses.fields(config)}
    hints = typing.get_type_hints(type(config))
    changes: dict[str, Any] = {}
    for key, value in data.items():
        name = f"{prefix}{key}"
        if key not in fields:
            raise InputError(f"{origin}: unknown key {name!r}; known here: {', '.join(fields)}")
        current = getattr(config, key)
        if dataclasses.is_dataclass(current):
            if not isinstance(value, dict):
                raise InputError(f"{origin}: {name!r} is a section; write it as a [{name}] table")
            changes[key] = _merge(current, value, origin, f"{name}.")
        else:
            if isinstance(value, dict):
                raise InputError(f"{origin}: {name!r} is a value, not a section")
            changes[key] = _checked(fields[key], _coerce(hints[key], name, value, origin), origin, name)
    return dataclasses.replace(config, **changes)


def _parse_text(kind: Any, name: str, text: str, origin: str) -> Any:
    """Parse a ``--set`` value: TOML syntax if it parses, else a bare string."""
    try:
        value = tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        value = text
    return _coerce(kind, name, value, origin)


def _coerce(kind: Any, name: str, value: Any, origin: str) -> Any:
    origin_type = typing.get_origin(kind)
    if kind is bool:
        if isinstance(value, bool):
            return value
        raise InputError(f"{origin}: {name} must be true or false, not {value!r}")
    if kind is int:
        if isinstance(value, int) and not isinstance(value, bool):
            return value
        raise InputError(f"{origin}: {name} must be a whole number, not {value!r}")
    if kind is float:
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            return float(value)
        raise InputError(f"{origin}: {name} must be a number, not {value!r}")
    if kind is str:
        if isinstance(value, str):
            return value
        raise InputError(f"{origin}: {name} must be a string, not {value!r}")
    if origin_type is tuple:
        args = typing.get_args(kind)
        if not isinstance(value, (list, tuple)):
            raise InputError(f"{origin}: {name} must be a list like [1.0, 2.0], not {value!r}")
        element = args[0]
        if len(args) == 2 and args[1] is Ellipsis:
            types_ = [element] * len(value)
        else:
            if len(value) != len(args):
                raise InputError(f"{origin}: {name} must have {len(args)} values, not {len(value)}")
            types_ = list(args)
        out = []
        for item, item_type in zip(value, types_, strict=True):
            if item_type is float and isinstance(item, (int, float)) and not isinstance(item, bool):
                out.append(float(item))
            elif item_type is int and isinstance(item, int) and not isinstance(item, bool):
                out.append(item)
            elif item_type is str and isinstance(item, str):
                out.append(item)
            else:
                raise InputError(f"{origin}: {name} holds {item!r}, which is not a {item_type.__name__}")
        return tuple(out)
    if isinstance(kind, types.UnionType) or origin_type is typing.Union:
        raise TypeError(f"config field {name} uses a union type; give it one type")
    raise TypeError(f"config field {name} has unsupported type {kind!r}")


def _checked(f: dataclasses.Field[Any], value: Any, origin: str, name: str | None = None) -> Any:
    name = name or f.name
    meta = f.metadata
    numbers = value if isinstance(value, tuple) else (value,)
    for number in numbers:
        if isinstance(number, (int, float)) and not isinstance(number, bool):
            if "min" in meta and number < meta["min"]:
                raise InputError(f"{origin}: {name} = {number!r} is below its minimum {meta['min']}")
            if "max" in meta and number > meta["max"]:
                raise InputError(f"{origin}: {name} = {number!r} is above its maximum {meta['max']}")
    if "choices" in meta and value not in meta["choices"]:
        choices = ", ".join(repr(c) for c in meta["choices"])
        raise InputError(f"{origin}: {name} = {value!r} is not one of {choices}")
    return value


def describe(config: Any | None = None, prefix: str = "") -> list[tuple[str, Any, str]]:
    """Every key of the configuration as (dotted key, value, help), in declaration order."""
    config = Config() if config is None else config
    rows: list[tuple[str, Any, str]] = []
    for f in dataclasses.fields(config):
        value = getattr(config, f.name)
        if dataclasses.is_dataclass(value):
            rows.extend(describe(value, f"{prefix}{f.name}."))
        else:
            rows.append((f"{prefix}{f.name}", value, f.metadata.get("help", "")))
    return rows


def to_toml(config: Any | None = None) -> str:
    """The configuration as a TOML document with each key's help as a comment."""
    config = Config() if config is None else config
    lines: list[str] = []

    def emit(obj: Any, table: str) -> None:
        scalars = [f for f in dataclasses.fields(obj) if not dataclasses.is_dataclass(getattr(obj, f.name))]
        if scalars and table:
            lines.append(f"[{table}]")
        for f in scalars:
            if f.metadata.get("help"):
                lines.append(f"# {f.metadata['help']}")
            lines.append(f"{f.name} = {_toml_value(getattr(obj, f.name))}")
        if scalars:
            lines.append("")
        for f in dataclasses.fields(obj):
            value = getattr(obj, f.name)
            if dataclasses.is_dataclass(value):
                emit(value, f"{table}.{f.name}" if table else f.name)

    emit(config, "")
    return "\n".join(lines)


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, tuple):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    return repr(value)

