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


# --- simulated world: sensors, scenes, disturbances (helper: simscene) ----------------------------


@dataclass(frozen=True)
class LidarConfig:
    """A SICK-LMS511-like planar lidar, simulated by ray casting.

    Source: SICK LMS5xx operating instructions and knowledge base (REFERENCE.md, "Sensors").
    """

    fov_deg: float = param(190.0, "field of view (deg); the LMS511 scans -5 to 185 deg, centred on the forward axis",
                           min=1.0, max=360.0)
    beams: int = param(381, "beams per scan; 381 is the LMS511's 0.5 deg step over 190 deg", min=2, max=16384)
    range_min: float = param(0.05, "shortest reported range (m), ours: closer returns (the robot itself) are dropped",
                             min=0.0)
    range_max: float = param(80.0, "longest range (m); LMS511 PRO reaches about 80 m", min=0.1)
    bias_max: float = param(0.025, "systematic error bound (m): each scan draws a bias U(-b, b); SICK gives +-25 mm "
                            "at 1-10 m", min=0.0)
    noise_sigma: float = param(0.007, "statistical error 1 sigma (m); SICK gives 6-7 mm at 1-10 m", min=0.0)
    scan_rate_hz: float = param(25.0, "scans per second for whoever schedules scans; the LMS511 runs at 25-100 Hz",
                                min=1.0, max=100.0)
    threads: int = param(1, "rayTestBatch threads (0 lets Bullet choose); 2 halves the cost on hull shapes", min=0)


@dataclass(frozen=True)
class CameraConfig:
    """A RealSense-D415-like depth camera rendered by PyBullet.

    Sources: Intel's D415 datasheet and "Tuning depth cameras for best performance" (REFERENCE.md,
    "Sensors"); PyBullet practicalities for the renderer.
    """

    width: int = param(
        424, "image width (px); 424x240 is the D415's smallest 16:9 depth mode and the largest that keeps both fixed "
        "cameras near 60 ms together on 2 cores (about 25-35 ms a frame with either renderer, benchmarks/"
        "bench_sensors.py); 640x360 costs about twice that, and 100k points a camera is ample for 3 mm voxels",
        min=16, max=1920)
    height: int = param(240, "image height (px); keep 16:9 with the width for the D415's fields of view",
                        min=16, max=1080)
    vfov_deg: float = param(40.0, "vertical field of view (deg); 40 deg at 16:9 gives the D415's HFOV of about 65 deg",
                            min=1.0, max=170.0)
    near: float = param(0.05, "near clipping plane of the projection (m)", min=0.001)
    far: float = param(10.0, "far clipping plane of the projection (m); beyond max_range anyway", min=0.1)
    min_range_1280: float = param(
        0.45, "minimum depth Min-Z (m) at 1280 px wide (Intel tuning guide, disparity shift 0); scales with width",
        min=0.0)
    max_range: float = param(4.0, "farthest depth kept (m); D415 depth is useful to about 3-4 m", min=0.1)
    subpixel: float = param(0.08, "stereo subpixel accuracy (px); Intel quotes < 0.1 on a textured target", min=0.0)
    baseline: float = param(0.055, "stereo baseline (m); 55 mm on the D415", min=0.001)
    renderer: str = param("auto", "auto: EGL when its plugin loads, else the TinyRenderer; egl; tiny",
                          choices=("auto", "egl", "tiny"))


@dataclass(frozen=True)
class SceneConfig:
    """How a trial's scene is built: world, pile of objects, collection bin.

    The paper gives no dimensions for its pile or bin; these are ours, chosen so the arm can reach
    the pile from the readjusted base and drop into the bin from in front of the robot.
    """

    world: str = param("dock", "world description in assets/worlds/ (file stem) or a path to one")
    object_set: str = param("garbage", "object set of the paper: bags, garbage, tools, fruits",
                            choices=("bags", "garbage", "tools", "fruits"))
    pile_radius: float = param(0.30, "objects are dropped within this radius of the pick point (m)", min=0.0)
    drop_height: float = param(0.15, "height above the floor (or the object below) the pile is dropped from (m)",
                               min=0.0)
    settle_time_s: float = param(3.0, "longest time the pile settles before the trial starts (simulated s)", min=0.0)
    settle_speed: float = param(0.02, "settling ends early once every object moves slower than this (m/s)", min=0.0)
    bin_size: tuple[float, float, float] = param(
        (0.6, 0.6, 0.9), "collection bin outside length, width, height (m); a street bin the arm can drop into",
        min=0.05)
    bin_wall: float = param(0.02, "bin wall thickness (m)", min=0.002)
    bin_mass: float = param(0.0, "bin mass (kg); 0 makes it static, as a bin chained to a post", min=0.0)
    floor_tolerance: float = param(0.03, "an object whose lowest point is below this height (m) lies on the floor",
                                   min=0.0)
    spawn_interval_s: float = param(0.15, "simulated seconds between dropping one pile object and the next",
                                    min=0.0)


@dataclass(frozen=True)
class DisturbanceProfileConfig:
    """The values of one disturbance profile."""

    wind_mean_speed: float = param(0.0, "mean wind speed (m/s)", min=0.0)
    wind_gust_speed: float = param(0.0, "gust standard deviation about the mean (m/s)", min=0.0)
    wind_gust_time_s: float = param(3.0, "correlation time of the gust process (s)", min=0.01)
    wind_direction_deg: float = param(0.0, "mean wind direction in the world frame (deg, 0 = +x)")
    wind_direction_spread_deg: float = param(20.0, "1-sigma wander of the wind direction (deg)", min=0.0)
    depth_noise_k: float = param(1.0, "multiplier on the D415's RMS depth-error floor z^2*subpixel/(f*B)", min=0.0)
    lidar_bias: bool = param(False, "draw the LMS511's per-scan systematic bias")
    lidar_noise: bool = param(True, "add the LMS511's statistical range noise")
    odometry_drift: float = param(0.0, "multiplier on the base's odometry noise (0 = exact odometry)", min=0.0)


def _ideal_profile() -> DisturbanceProfileConfig:
    # Vendor floors only: no wind, depth noise at Intel's RMS formula, unbiased lidar, exact odometry.
    return DisturbanceProfileConfig(wind_mean_speed=0.0, wind_gust_speed=0.0, depth_noise_k=1.0,
                                    lidar_bias=False, lidar_noise=True, odometry_drift=0.0)


def _realistic_profile() -> DisturbanceProfileConfig:
    # Wind: a light breeze (Beaufort 2-3, 2-4 m/s) as on the paper's outdoor test days, gusting about
    # 1.5 m/s; it moved light objects during registration there. Depth: measured D415 noise on plain
    # surfaces runs 3-5x Intel's floor, so 3x. Lidar: SICK's +-25 mm bias and 7 mm noise. Odometry:
    # the base's nominal noise.
    return DisturbanceProfileConfig(wind_mean_speed=2.5, wind_gust_speed=1.5, depth_noise_k=3.0,
                                    lidar_bias=True, lidar_noise=True, odometry_drift=1.0)


@dataclass(frozen=True)
class DisturbanceConfig:
    """Disturbances that caused the paper's failures: wind on light objects, depth noise, drift.

    ``profile`` picks one of the two profiles below; each profile's values are keys of their own.
    """

    profile: str = param("realistic", "disturbance profile: ideal (vendor floors, no wind) or realistic",
                         choices=("ideal", "realistic"))
    air_density: float = param(1.225, "air density (kg/m^3), ISA sea level", min=0.0)
    drag_coefficient: float = param(1.0, "drag coefficient of a bluff light object (cube ~1.05, cylinder ~1.0)",
                                    min=0.0)
    max_wind_mass: float = param(1.0, "wind is applied to objects up to this mass (kg); heavier ones barely move",
                                 min=0.0)
    ideal: DisturbanceProfileConfig = field(default_factory=_ideal_profile)
    realistic: DisturbanceProfileConfig = field(default_factory=_realistic_profile)

    def active(self) -> DisturbanceProfileConfig:
        """The values of the selected profile."""
        return self.ideal if self.profile == "ideal" else self.realistic

# --- end simscene ---------------------------------------------------------------------------------


@dataclass(frozen=True)
class Config:
    """The whole configuration."""

    engine: EngineConfig = section(EngineConfig)
    run: RunConfig = section(RunConfig)
    robot: RobotConfig = section(RobotConfig)
    arm: ArmConfig = section(ArmConfig)
    gripper: GripperConfig = section(GripperConfig)
    lidar: LidarConfig = section(LidarConfig)
    camera: CameraConfig = section(CameraConfig)
    scene: SceneConfig = section(SceneConfig)
    disturbances: DisturbanceConfig = section(DisturbanceConfig)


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

