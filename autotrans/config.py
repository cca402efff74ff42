"""Every tunable number of autotrans, with the paper's value as the default.

Parameters are typed dataclasses, one section per concern; this module holds the data (defaults,
help lines, bounds) and nothing else. ``autotrans.config_loading`` builds a run's configuration from
the defaults, then a TOML file (``--config FILE``), then ``--set section.key=value`` overrides, and
refuses unknown keys, wrong types, non-finite numbers and values out of range with one clear line.

Each physical quantity is one key; values that follow from others are properties of their section
(``GripperConfig.outer_diameter``), not keys.

Each field may carry metadata: ``help`` (one line, shown by ``autotrans config``), ``min`` /
``max`` (inclusive bounds) and ``choices``. Sections may nest: ``grasping.hand.depth``.

Where a default comes from the paper or a vendor sheet, the ``help`` says so; REFERENCE.md in the
project's shared material holds the sources.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any


def param(
    default: Any,
    help: str,
    *,
    min: float | None = None,
    max: float | None = None,
    choices: tuple[Any, ...] | None = None,
) -> Any:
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

    tick_rate_hz: float = param(
        40.0, "tree ticks per simulated second (the paper's controller ran at 40 Hz)", min=1.0, max=1000.0
    )
    max_tree_file_bytes: int = param(1_048_576, "largest tree file the loader reads", min=1024)
    max_loops_per_tick: int = param(
        10_000,
        "most ticks in one control period: as BT.CPP's tickOnce, the tree is ticked again at once while a "
        "node asked to be woken (Repeat, RetryUntilSuccessful, SequenceWithMemory after a synchronous "
        "child); the cap keeps a forever loop over a synchronous child from hanging a period (ours)",
        min=1,
    )


@dataclass(frozen=True)
class RunConfig:
    """One run of a tree."""

    time_budget_s: float = param(3600.0, "simulated seconds a run may take before it is stopped as failed", min=0.001)
    runs_dir: str = param("runs", "where run folders are written unless --out is given")
    record_fps: float = param(10.0, "--record: frames per simulated second of the GIF", min=0.1, max=40.0)
    record_size: tuple[int, int] = param((480, 270), "--record: frame width and height (px)")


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
        "lower joint limits (rad); the elbow is +-180 degrees as in the ROS model",
    )
    joint_max: tuple[float, ...] = param(
        (6.283185, 6.283185, 3.141593, 6.283185, 6.283185, 6.283185), "upper joint limits (rad)"
    )
    max_velocity: tuple[float, ...] = param(
        (2.094395, 2.094395, 3.141593, 3.141593, 3.141593, 3.141593),
        "joint speed limits (rad/s): 120 deg/s base and shoulder, 180 deg/s the others",
    )
    max_effort: tuple[float, ...] = param((330.0, 330.0, 150.0, 56.0, 56.0, 56.0), "joint torque limits (N m)")
    shoulder_offset: float = param(
        0.220941,
        "lateral offset of the upper-arm tube from the DH plane, along the "
        "joint axes (m), ur_description's shoulder_offset; the DH chain leaves it out",
    )
    elbow_offset: float = param(
        0.049042,
        "step back of the forearm tube from the upper arm, along the joint axes (m), ur_description's elbow_offset",
    )
    link_radii: tuple[float, ...] = param(
        (0.075, 0.075, 0.075, 0.06, 0.046, 0.046, 0.045),
        "collision radii of base, shoulder, upper arm, forearm, wrist 1, wrist 2, wrist 3 (m)",
    )
    base_height: float = param(
        0.038, "height of the UR10's base disc below the shoulder (m), ur_description", min=0.001
    )
    wrist_length: float = param(0.12, "length of the wrist 1 and wrist 2 housings (m), ur_description", min=0.01)
    flange_length: float = param(
        0.0305, "length of the wrist 3 disc ending at the flange (m), ur_description", min=0.001
    )
    mount_xyz: tuple[float, float, float] = param(
        (0.66, 0.0, 0.83),
        "position of the arm's DH base frame in the robot base frame (m), ours: on the deck, 10 cm "
        "from its front edge, so the upper arm clears the deck when reaching down to the floor in front",
    )
    mount_yaw: float = param(3.141593, "yaw of the DH base frame in the base frame (rad); pi makes q = 0 reach forward")
    # The skeleton's guess (0, -2, 2.3, -1.87, -pi/2, 0) put the hand 0.17 m in front of the base, in the
    # fixed cameras' view; this one turns the arm back over the deck, tool down, fingertips above the basket rim.
    home: tuple[float, ...] = param(
        (3.141593, -2.2, 2.3, -1.671, -1.570796, 0.0),
        "joint positions of the stowed pose (rad): flange at (0.335, -0.164, 1.303) in the base frame, tool down",
    )


@dataclass(frozen=True)
class GripperConfig:
    """A Robotiq-2F-85-like parallel gripper, and the hand geometry grasp detection assumes.

    Sources: Robotiq's sheet (stroke 0-85 mm, grip force 20-235 N, payload 5 kg); GPD's UR5 hand
    geometry for an 85 mm hand (REFERENCE.md, "GPD", "Gripper"). GPD's outer diameter (0.105 m) and
    hand height are derived: ``outer_diameter`` and ``hand_height`` are properties, not keys.
    """

    max_width: float = param(
        0.085, "widest opening between the pads (m): the 2F-85's stroke, the paper's aperture limit beta", min=0.0
    )
    min_force: float = param(20.0, "weakest grip (N)", min=0.0)
    max_force: float = param(235.0, "strongest grip (N)", min=0.0)
    grasp_force: float = param(100.0, "grip force of a grasp (N): the paper closes at 100 N (issue 9)", min=0.0)
    finger_speed: float = param(0.15, "pad closing speed (m/s)", min=0.001)
    pad_size: tuple[float, float, float] = param(
        (0.02, 0.00635, 0.0375),
        "pad box (m): width across the finger (GPD's hand height for an 85 mm hand, 0.02), thickness, "
        "length along the approach",
        min=0.0,
    )
    finger_width: float = param(
        0.01, "finger thickness along the closing direction, pad included (m; GPD's finger width)", min=0.0
    )
    hand_depth: float = param(0.06, "finger length from the hand base to the tips (m; GPD's hand depth)", min=0.0)
    palm_offset: float = param(
        0.10, "distance from the arm's flange to the hand base along the tool axis (m)", min=0.001
    )
    palm_thickness: float = param(0.075, "palm block's extent along the flange's x axis (m), a 2F-85 body", min=0.001)

    @property
    def outer_diameter(self) -> float:
        """Distance across the outside of both open fingers (m): the widest opening and two fingers."""
        return self.max_width + 2.0 * self.finger_width

    @property
    def hand_height(self) -> float:
        """The fingers' extent along the hand axis, across the closing direction (m): the pads' width."""
        return self.pad_size[0]


@dataclass(frozen=True)
class RobotConfig:
    """The mobile base and what is mounted on it (a Clearpath-Warthog-sized robot).

    Source: the paper's hardware section (REFERENCE.md, "The paper"). Mount positions are ours:
    the paper gives no drawing.
    """

    base_size: tuple[float, float, float] = param((1.52, 1.38, 0.83), "base length, width, height (m)")
    base_mass: float = param(280.0, "base mass (kg); a Warthog weighs about 280 kg", min=1.0)
    basket_size: tuple[float, float, float] = param(
        (0.51, 0.605, 0.195), "basket inside length, width, height (m), open at the top"
    )
    basket_xy: tuple[float, float] = param((-0.18, 0.0), "basket centre on the top deck, base frame (m)")
    basket_wall: float = param(0.01, "thickness of the basket's four walls (m), ours", min=0.001)
    chassis_bottom: float = param(
        0.13, "height of the chassis body's underside; wheels fill the space below, drawn only (m)", min=0.0
    )
    wheel_radius: float = param(
        0.13, "wheel radius, drawn only: the base is driven through planar joints (m)", min=0.01
    )
    wheel_width: float = param(0.25, "wheel width, drawn only (m)", min=0.01)
    left_camera_position: tuple[float, float, float] = param(
        (0.72, 0.52, 0.95), "left fixed camera position, base frame (m)"
    )
    right_camera_position: tuple[float, float, float] = param(
        (0.72, -0.52, 0.95), "right fixed camera position, base frame (m)"
    )
    camera_target: tuple[float, float, float] = param(
        (1.35, 0.0, 0.0), "point on the floor both fixed cameras look at, base frame (m)"
    )
    lidar_position: tuple[float, float, float] = param((0.80, 0.0, 0.40), "lidar position at the front, base frame (m)")
    hand_camera_offset: tuple[float, float, float] = param(
        (0.0, 0.07, 0.04), "hand-eye camera position in the flange frame (m), looking along the tool axis"
    )


@dataclass(frozen=True)
class LidarConfig:
    """A SICK-LMS511-like planar lidar, simulated by ray casting.

    Source: SICK LMS5xx operating instructions and knowledge base (REFERENCE.md, "Sensors").
    """

    fov_deg: float = param(
        190.0, "field of view (deg); the LMS511 scans -5 to 185 deg, centred on the forward axis", min=1.0, max=360.0
    )
    beams: int = param(381, "beams per scan; 381 is the LMS511's 0.5 deg step over 190 deg", min=2, max=16384)
    range_min: float = param(
        0.05, "shortest reported range (m), ours: closer returns (the robot itself) are dropped", min=0.0
    )
    range_max: float = param(80.0, "longest range (m); LMS511 PRO reaches about 80 m", min=0.1)
    bias_max: float = param(
        0.025,
        "systematic error bound (m): each sensor draws one bias U(-b, b) for all its scans "
        "(a calibration offset, not noise); SICK gives +-25 mm at 1-10 m",
        min=0.0,
    )
    noise_sigma: float = param(0.007, "statistical error 1 sigma (m); SICK gives 6-7 mm at 1-10 m", min=0.0)
    threads: int = param(1, "rayTestBatch threads (0 lets Bullet choose); ours", min=0)


@dataclass(frozen=True)
class CameraConfig:
    """A RealSense-D415-like depth camera rendered by PyBullet.

    Sources: Intel's D415 datasheet and "Tuning depth cameras for best performance" (REFERENCE.md,
    "Sensors"); PyBullet practicalities for the renderer.
    """

    width: int = param(
        320,
        "rendered image width (px), ours: depth errors follow the modelled 1280x720 mode whatever is rendered, "
        "so this only sets how densely the view is sampled (4.8 mm per pixel at 1.2 m) and what rendering costs "
        "(benchmarks/bench_sensors.py and bench_grasp_quality.py measure the trade-off)",
        min=16,
        max=1920,
    )
    height: int = param(
        180, "rendered image height (px); keep 16:9 with the width for the D415's fields of view", min=16, max=1080
    )
    vfov_deg: float = param(
        40.0, "vertical field of view (deg); 40 deg at 16:9 gives the D415's HFOV of about 65 deg", min=1.0, max=170.0
    )
    near: float = param(0.05, "near clipping plane of the projection (m)", min=0.001)
    far: float = param(10.0, "far clipping plane of the projection (m); beyond max_range anyway", min=0.1)
    min_range_1280: float = param(
        0.45,
        "minimum depth Min-Z (m) at 1280 px wide (Intel tuning guide, disparity shift 0); scales with width",
        min=0.0,
    )
    max_range: float = param(4.0, "farthest depth kept (m); D415 depth is useful to about 3-4 m", min=0.1)
    modelled_width: int = param(
        1280,
        "width (px) of the D415 mode whose errors are modelled: the paper's 1280x720. Depth noise and Min-Z "
        "follow this mode's focal length; rendering at a smaller width only saves time (a 424-wide mode of the "
        "real camera would be 3 times noisier)",
        min=16,
    )
    subpixel: float = param(0.08, "stereo subpixel accuracy (px); Intel quotes < 0.1 on a textured target", min=0.0)
    baseline: float = param(0.055, "stereo baseline (m); 55 mm on the D415", min=0.001)
    renderer: str = param(
        "auto",
        "auto: the faster renderer for the cameras' image size: EGL when its plugin "
        "loads and images have at least egl_min_pixels, else the TinyRenderer; egl; tiny",
        choices=("auto", "egl", "tiny"),
    )
    egl_min_pixels: int = param(
        230_400,
        "image size (px) from which `auto` prefers EGL, ours: an EGL frame costs about the same at any size "
        "on a software renderer while the TinyRenderer's cost grows with the pixels, so they cross near 640x360",
        min=1,
    )


@dataclass(frozen=True)
class SceneConfig:
    """How a trial's scene is built: world, pile of objects, collection bin.

    The paper gives no dimensions for its pile or bin; these are ours, chosen so the arm can reach
    the pile from the readjusted base and drop into the bin from in front of the robot.
    """

    world: str = param("dock", "world description in assets/worlds/ (file stem) or a path to one")
    object_set: str = param(
        "fruits",
        "object set of the paper: bags, garbage, tools, fruits; ours: the default pile is the fruit set, the one of "
        "the four that the main job (`autotrans run collect_all`) moves into the bin today",
        choices=("bags", "garbage", "tools", "fruits"),
    )
    pile_radius: float = param(0.30, "objects are dropped within this radius of the pick point (m)", min=0.0)
    drop_height: float = param(
        0.15, "height above the floor (or the object below) the pile is dropped from (m)", min=0.0
    )
    settle_time_s: float = param(3.0, "longest time the pile settles before the trial starts (simulated s)", min=0.0)
    show_settle_s: float = param(
        1.0, "`autotrans sim show`: simulated seconds the robot settles before the picture", min=0.0
    )
    settle_check_s: float = param(
        0.1,
        "how often (simulated s) settling checks whether the pile is still: often enough to stop soon after it "
        "is, rarely enough that reading every body's velocity costs little",
        min=0.001,
    )
    settle_speed: float = param(0.02, "settling ends early once every object moves slower than this (m/s)", min=0.0)
    bin_size: tuple[float, float, float] = param(
        (0.6, 0.6, 0.9),
        "collection bin outside length, width, height (m); a street bin the arm can drop into",
        min=0.05,
    )
    bin_wall: float = param(0.02, "bin wall thickness (m)", min=0.002)
    bin_mass: float = param(0.0, "bin mass (kg); 0 makes it static, as a bin chained to a post", min=0.0)
    floor_tolerance: float = param(
        0.03, "an object whose lowest point is below this height (m) lies on the floor", min=0.0
    )
    spawn_interval_s: float = param(0.15, "simulated seconds between dropping one pile object and the next", min=0.0)
    basket_heap_height: float = param(
        0.3,
        "how far above the basket's rim an object's centre may be and still count as in the basket (m): the "
        "basket is only 0.195 m deep and the bags reach 0.36 m, so a bag heaped on another sticks out; 0.3 m takes "
        "an object resting on one in the basket (the hand at home is outside the basket's footprint)",
        min=0.0,
    )
    side_by_side_sets: tuple[str, ...] = param(
        ("bags",),
        "object sets whose objects are set down side by side around the pick point rather than dropped onto "
        "each other, as trash bags are put out standing for collection (the paper's bags stand knot up); "
        "dropped onto each other, 12 of 30 rigid bags (seeds 0-9) tumbled and lay tilted, most knot down. Ours",
    )
    side_by_side_gap: float = param(
        0.02, "side by side: the least gap between two objects' footprints (m), ours", min=0.0
    )
    start_clearance: float = param(
        0.10,
        "the robot placed at work in front of the pick or drop point keeps its base's footprint at least this "
        "far from every object's footprint (m), ours: room for the base's first readjust without a push",
        min=0.0,
    )
    start_backoff_step: float = param(
        0.05, "a start pose that would overlap an object backs off along the approach in steps of this (m)", min=0.001
    )
    start_max_backoff: float = param(
        3.0,
        "farthest the start pose at the pick or drop point may back off from its nominal place (m), ours: "
        "a pile scattered wider than this is refused rather than the robot placed out of the cameras' reach",
        min=0.0,
    )


@dataclass(frozen=True)
class DisturbanceProfileConfig:
    """The values of one disturbance profile."""

    wind_mean_speed: float = param(0.0, "mean wind speed (m/s)", min=0.0)
    wind_gust_speed: float = param(0.0, "gust standard deviation about the mean (m/s)", min=0.0)
    wind_gust_time_s: float = param(3.0, "correlation time of the gust process (s)", min=0.01)
    wind_direction_deg: float = param(0.0, "mean wind direction in the world frame (deg, 0 = +x)")
    wind_direction_spread_deg: float = param(20.0, "1-sigma wander of the wind direction (deg)", min=0.0)
    depth_noise_k: float = param(1.0, "multiplier on the D415's RMS depth-error floor z^2*subpixel/(f*B)", min=0.0)
    lidar_bias: bool = param(False, "draw the LMS511's systematic bias, once per sensor")
    lidar_noise: bool = param(True, "add the LMS511's statistical range noise")
    odometry_drift: float = param(0.0, "multiplier on the base's odometry noise (0 = exact odometry)", min=0.0)


def _ideal_profile() -> DisturbanceProfileConfig:
    # Vendor floors only: no wind, depth noise at Intel's RMS formula, unbiased lidar, exact odometry.
    return DisturbanceProfileConfig(
        wind_mean_speed=0.0,
        wind_gust_speed=0.0,
        depth_noise_k=1.0,
        lidar_bias=False,
        lidar_noise=True,
        odometry_drift=0.0,
    )


def _realistic_profile() -> DisturbanceProfileConfig:
    # Wind: a light breeze (Beaufort 2-3, 2-4 m/s) as on the paper's outdoor test days, gusting about
    # 1.5 m/s; it moved light objects during registration there. Depth: measured D415 noise on plain
    # surfaces runs 3-5x Intel's floor, so 3x. Lidar: SICK's +-25 mm bias and 7 mm noise. Odometry:
    # the base's nominal noise.
    return DisturbanceProfileConfig(
        wind_mean_speed=2.5,
        wind_gust_speed=1.5,
        depth_noise_k=3.0,
        lidar_bias=True,
        lidar_noise=True,
        odometry_drift=1.0,
    )


@dataclass(frozen=True)
class DisturbanceConfig:
    """Disturbances that caused the paper's failures: wind on light objects, depth noise, drift.

    ``profile`` picks one of the two profiles below; each profile's values are keys of their own.
    """

    profile: str = param(
        "realistic", "disturbance profile: ideal (vendor floors, no wind) or realistic", choices=("ideal", "realistic")
    )
    air_density: float = param(1.225, "air density (kg/m^3), ISA sea level", min=0.0)
    drag_coefficient: float = param(
        1.0, "drag coefficient of a bluff light object (cube ~1.05, cylinder ~1.0)", min=0.0
    )
    max_wind_mass: float = param(
        1.0, "wind is applied to objects up to this mass (kg); heavier ones barely move", min=0.0
    )
    ideal: DisturbanceProfileConfig = field(default_factory=_ideal_profile)
    realistic: DisturbanceProfileConfig = field(default_factory=_realistic_profile)
    wind_profile: str = param(
        "log",
        "how the wind speed varies with height: log (the neutral surface layer's logarithmic law, u(z) = u_ref * "
        "ln(z / z0) / ln(z_ref / z0)) or uniform (every height gets the reference speed, as before)",
        choices=("log", "uniform"),
    )
    wind_reference_height: float = param(
        10.0,
        "height at which the profiles' wind speeds are given (m): the WMO standard anemometer height over open "
        "terrain (WMO-No. 8, Guide to Instruments and Methods of Observation, ch. 5), the height Beaufort speeds "
        "refer to",
        min=0.01,
    )
    wind_roughness_length: float = param(
        0.005,
        "aerodynamic roughness length z0 of the ground around the pick point (m): WMO-No. 8's Davenport-Wieringa "
        "class 2 'smooth' (featureless land, negligible vegetation); class 1 (0.0002, tarmac with km of fetch) "
        "and class 3 'open' (0.03) bracket a paved dock; EN 1991-1-4 Table 4.1 category I gives 0.01. Ours: class 2",
        min=1e-6,
    )
    container_shelter: float = param(
        0.2,
        "wind speed inside an open container (the basket, the bin) below its rim, as a fraction of the speed "
        "outside: the wind over an open cavity leaves a slow recirculating eddy inside it, whose speeds run at "
        "about 0.1-0.3 of the outer flow for cavities as deep as the basket (depth/length about 0.4); ours, 0.2",
        min=0.0,
        max=1.0,
    )
    wind_min_height: float = param(
        0.01,
        "heights below this take the speed at this height (m), ours: keeps the log law finite and above z0 for "
        "flat objects whose centre is nearly on the ground; must exceed wind_roughness_length",
        min=1e-6,
    )
    wind_update_hz: float = param(
        40.0,
        "how often the drag on each object is worked out anew (Hz); in between each object keeps its last force, "
        "applied at its centre of mass as it moves. Ours: the control rate; the drag changes with a time constant "
        "m / (rho Cd A |v|), 0.4 s for a 10 g cup in a 3 m/s wind, 16 control periods",
        min=1e-3,
    )

    def active(self) -> DisturbanceProfileConfig:
        """The values of the selected profile."""
        return self.ideal if self.profile == "ideal" else self.realistic


@dataclass(frozen=True)
class RegistrationConfig:
    """Cloud registration from the robot's cameras (the paper's floor and basket registration)."""

    pick_area_min: tuple[float, float, float] = param(
        (0.76, -0.9, -0.05),
        "picking area, lower corner in the base frame (m): from the base's front edge, a little below the floor",
    )
    pick_area_max: tuple[float, float, float] = param(
        (2.2, 0.9, 1.0),
        "picking area, upper corner in the base frame (m): beyond the arm's reach on the floor "
        "(about 1.9 m ahead), up to 1 m high",
    )
    hand_eye_camera: str = param("hand", "the hand-eye camera's name on the robot (autotrans.sim.sensors), issue 9")
    hand_eye_views_basket: tuple[float, float, float, float, float, float, float, float, float] = param(
        (-0.26, -0.12, 1.62, -0.26, 0.12, 1.62, -0.05, 0.0, 1.65),
        "hand-eye registration over the basket: the hand base's three positions x, y, z one after the other "
        "(base frame, m), tool straight down, "
        "ours: the camera 0.85-0.9 m over the basket's bottom, so everything up to 0.4 m over it (a bag's knot "
        "on top of the bag) lies beyond the D415's 0.45 m Min-Z (at 0.6 m it saw nothing above 0.2 m), near the "
        "arm's reach; spread across it; three as in the paper; the two side views 8 cm toward the back wall "
        "(session 6): from x = -0.18 a fruit in the back corner showed 164 points, a 3 cm cap gripped 2-4 cm "
        "wide, and slipped or jammed a finger against the wall; from -0.26 it shows 489, no spot under 489",
    )
    hand_eye_views_floor: tuple[float, float, float, float, float, float, float, float, float] = param(
        (1.25, -0.15, 0.75, 1.25, 0.15, 0.75, 1.45, 0.0, 0.75),
        "hand-eye registration over the pile on the floor: the hand base's three positions x, y, z one after "
        "the other (base frame, m), tool "
        "straight down, ours: 0.75 m over the fixed cameras' target, spread across the pile",
    )
    basket_area_height: float = param(
        0.6, "the basket's registration area reaches this high over its bottom (m), ours", min=0.01
    )
    basket_floor_layer: float = param(
        0.015,
        "hand-eye over the basket: points this close to the basket's bottom (m) are kept though the self filter "
        "counts them the deck's: they are the support the segmentation fits, as the floor is; ours, under the "
        "segmentation's support distance",
        min=0.0,
    )
    basket_floor_margin: float = param(
        0.04,
        "those bottom points are kept only this far inside the basket's walls (m), ours: beyond the self filter's "
        "padding of the walls",
        min=0.0,
    )


@dataclass(frozen=True)
class RankConfig:
    """The paper's grasp rank R = w * h * v (AutOTranS, grasp ranking; REFERENCE.md, "The paper").

    The width term's constants are not keys here: alpha is ``grasping.min_width``, beta
    ``gripper.max_width`` and gamma ``grasping.aperture_margin`` (``autotrans.skills.grasping.rank``).
    """

    height_scale: float = param(0.125, "h = height_scale * |g_z - h_min|: the paper's factor 0.125", min=0.0)
    verticality_scale: float = param(0.25, "v = verticality_scale * |X_z|: the paper's factor 0.25", min=0.0)


@dataclass(frozen=True)
class FeasibilityConfig:
    """Pruning grasps whose IK has no collision-free solution (the paper's OpenRAVE check, here on FCL).

    The paper names what is checked (robot, equipment on the base, registered cloud, a flat floor at
    the grasp area) but gives no numbers; the values below are ours.
    """

    pregrasp_distance: float = param(0.10, "pre-grasp: the grasp backed off this far against the approach (m)", min=0.0)
    width_margin: float = param(
        0.01, "the gripper is checked open at the grasp's width plus this (m), at most its widest", min=0.0
    )
    octree_resolution: float = param(
        0.005,
        "voxel size of the registered cloud's octree (m); voxels inflate obstacles by up to res * sqrt(3) / 2",
        min=0.001,
        max=0.1,
    )
    palm_cloud_clearance: float = param(
        0.01,
        "the palm box checked against the cloud stops this far behind the hand base (m), since a "
        "grasp puts object points right at the hand base and voxels inflate them",
        min=0.0,
    )
    floor_height: float = param(0.0, "height of the floor plane at the grasp area, base frame (m)")
    cloud_crop_radius: float = param(
        2.0,
        "cloud points farther than this from the arm's mount cannot touch the arm (reach 1.3 m plus the "
        "gripper) and are left out of the octree (m)",
        min=0.1,
    )
    wrist_singularity_q6: float = param(0.0, "q6 chosen where the wrist is singular and q6 is free (rad)")


@dataclass(frozen=True)
class QualityConfig:
    """Grasp quality against known meshes: graspnet-style force closure and AP.

    Sources: graspnetAPI's evaluation (REFERENCE.md "GPD", last paragraph; background/grasp_anchors.md section 4).
    """

    friction_coefficients: tuple[float, ...] = param(
        (0.2, 0.4, 0.6, 0.8, 1.0, 1.2), "friction coefficients mu tried for force closure (graspnet's AP set)", min=0.0
    )
    top_k: int = param(50, "ranks AP averages precision over, k = 1..top_k (graspnet's and the paper's K = 50)", min=1)
    palm_depth: float = param(
        0.02, "length of the palm box behind the hand base for the collision test (m); graspnet's depth_base", min=0.0
    )
    contact_lines: int = param(
        12, "lines of action sampled evenly across the closing region, hand base to fingertips", min=1
    )
    ray_offset: float = param(
        0.001,
        "contact rays start this far outside each open finger's inner face (m), so touching surfaces count",
        min=0.0,
    )
    ray_pieces: int = param(
        8, "pieces each ray is cut into to look up candidate triangles (shorter pieces, fewer candidates)", min=1
    )
    tie_tolerance: float = param(
        0.0005,
        "lines whose contact separation is within this of the widest are tied; the middle one is used (m)",
        min=0.0,
    )


@dataclass(frozen=True)
class SimModelConfig:
    """Masses of the simulated robot model that ``autotrans.sim.urdf`` writes as URDF.

    The model's shapes are ``autotrans.robot_geometry``'s, from the robot, arm and gripper sections.
    Sources: ur_description (UR10 link masses), Robotiq's 2F-85 sheet (REFERENCE.md, "UR10", "Gripper").
    """

    basket_mass: float = param(5.0, "basket mass (kg)", min=0.01)
    arm_masses: tuple[float, ...] = param(
        (4.0, 7.778, 12.93, 3.87, 1.96, 1.96, 0.202),
        "UR10 link masses base, shoulder, upper arm, forearm, wrist 1-3 (kg), from ur_description",
    )
    gripper_mass: float = param(0.9, "gripper mass without the fingers (kg); the 2F-85 weighs about 0.9 kg", min=0.001)
    finger_mass: float = param(0.05, "mass of each finger (kg)", min=0.001)
    frame_mass: float = param(
        0.001,
        "mass given to sensor frames and the virtual planar-joint links (kg); "
        "Bullet needs a non-zero mass on moving links",
        min=1e-6,
    )


@dataclass(frozen=True)
class SimConfig:
    """The PyBullet world: stepping, contact, and the controllers that stand in for the robot's drivers.

    Sources: PyBullet's defaults (240 Hz, 50 iterations), the paper's 40 Hz controller, the grasp notes
    (pad friction, frictionAnchor; REFERENCE.md, "Gripper", "PyBullet practicalities").
    """

    physics_hz: float = param(
        240.0,
        "physics steps per simulated second (PyBullet's default step 1/240 s); "
        "must be a multiple of engine.tick_rate_hz, the control rate",
        min=60.0,
        max=10000.0,
    )
    solver_iterations: int = param(50, "constraint solver iterations per step (PyBullet's default)", min=1)
    grip_solver_iterations: int = param(
        150,
        "constraint solver iterations per step from a close until the next open, ours: a 10-15 g object between "
        "two 100 N pads needs them (at 50 and 100 a held can was flung out of the hand on the swing to the "
        "basket and a lying paper cup kicked out by the closing pads; at 150 both held)",
        min=1,
    )
    gravity: float = param(9.81, "gravity (m/s^2)", min=0.0)
    gui: bool = param(False, "open PyBullet's window (otherwise headless DIRECT mode)")
    ground_friction: float = param(
        1.0,
        "ground friction coefficient of a World built without a world file (a session uses the world file's "
        "ground.friction); Bullet multiplies the two bodies' coefficients, so 1.0 lets an object's own coefficient "
        "act as the pair's",
        min=0.0,
    )
    pad_friction: float = param(
        1.0, "gripper pad friction coefficient (rubber pads; the grasp notes use about 1.0)", min=0.0
    )
    base_stop_margin: float = param(
        0.02,
        "the base stops when moving on would bring it closer than this to anything (m); bumper distance",
        min=0.001,
    )
    base_lookahead_steps: int = param(
        2,
        "physics steps the base's stop check looks ahead: a velocity motor needs one step to act on a new "
        "command, so one step more than that is the least that stops the base in time",
        min=1,
    )
    base_near_factor: float = param(
        2.0,
        "within this many stop margins of an obstacle the base still counts as at the obstacle it stopped at "
        "(one collision, not a new one each time it edges closer); 2 leaves a margin's width of hysteresis",
        min=1.0,
    )
    base_candidate_periods: float = param(
        2.0,
        "the stop check's candidate bodies (refreshed once a control period) are those the robot could reach "
        "in this many control periods at full speed: 2 keeps a body that enters during the period a candidate",
        min=1.0,
    )
    base_vertical_normal: float = param(
        0.7,
        "closest points whose normal's vertical component exceeds this (about 45 deg from horizontal) are "
        "things resting on or hanging under the robot, like objects in the basket; they do not block driving",
        min=0.0,
        max=1.0,
    )
    base_motor_force: float = param(
        1.0e5,
        "force (N) and torque (N m) of the virtual planar-joint motors that carry the base along its "
        "commanded velocity; large, so the base follows its commands whatever the arm does",
        min=1.0,
    )
    arm_tracking_gain: float = param(
        20.0,
        "position-error gain (1/s) of the arm's trajectory tracking: joint speed = reference speed + gain x "
        "error, clipped to the speed limits",
        min=0.1,
        max=200.0,
    )
    arm_hold_gain: float = param(
        0.3, "PyBullet position-control gain holding the arm still between trajectories", min=0.0, max=1.0
    )
    arm_hold_velocity_gain: float = param(
        1.0,
        "PyBullet position-control velocity gain holding the arm still (PyBullet's default 1.0: full damping "
        "of the joint speed toward zero)",
        min=0.0,
        max=1.0,
    )
    arm_goal_tolerance: float = param(0.005, "joint error (rad) under which a trajectory counts as reached", min=1e-5)
    arm_settle_time: float = param(
        1.0,
        "simulated seconds after a trajectory's end the arm may take to settle before it counts as done "
        "anyway (blocked by contact, say)",
        min=0.0,
    )
    arm_settle_velocity: float = param(
        0.01, "joint speed (rad/s) under which the arm counts as settled at a trajectory's end; ours", min=1e-5
    )
    gripper_stopped_speed: float = param(0.002, "finger speed (m/s) under which the fingers count as stopped", min=1e-5)
    gripper_stopped_time: float = param(
        0.05, "seconds the fingers must stay stopped before a close or open is done", min=0.0
    )
    gripper_start_steps: int = param(
        2,
        "physics steps after an open or close before stopped fingers count as done: the motors start moving "
        "in the step after the command, so two steps in a finger that is still has stopped",
        min=1,
    )
    gripper_open_force: float = param(100.0, "motor force used to open the fingers (N)", min=1.0)
    gear_erp: float = param(
        1.0,
        "error reduction of the gear constraint keeping the fingers centred; gear "
        "constraints drift without it (bullet3 #2791)",
        min=0.0,
        max=1.0,
    )
    gear_max_force: float = param(1000.0, "force limit of the gear constraint between the fingers (N)", min=1.0)
    model: SimModelConfig = section(SimModelConfig)


@dataclass(frozen=True)
class BaseConfig:
    """The differential-drive base's limits and its odometry's errors.

    Sources: the Warthog's spec and the paper's drive speed (REFERENCE.md, "The paper"); ROS
    base_local_planner's acceleration limits; the odometry error magnitudes are ours.
    """

    max_linear: float = param(
        1.0,
        "forward speed limit (m/s); the Warthog tops out near 5 m/s, the paper drove at "
        "0.5 m/s (navigation's speed belongs to navigation)",
        min=0.01,
    )
    max_angular: float = param(1.0, "turn-rate limit (rad/s), base_local_planner's max_vel_theta", min=0.01)
    linear_acceleration: float = param(
        2.5, "forward acceleration limit (m/s^2), base_local_planner's acc_lim_x", min=0.01
    )
    angular_acceleration: float = param(
        3.2, "angular acceleration limit (rad/s^2), base_local_planner's acc_lim_theta", min=0.01
    )
    caster_lag: float = param(
        0.3,
        "time constant (s) with which the velocity follows the command: the rear casters keep pushing for a "
        "moment after a turn reverses (the paper); ours",
        min=0.0,
    )
    odom_linear_scale_sigma: float = param(
        0.01,
        "standard deviation of the odometry's fixed distance-scale error (wheel diameter), drawn per world; "
        "wheel diameter and track width are the dominant systematic odometry errors (Borenstein and Feng, "
        "UMBmark); the magnitude is ours",
        min=0.0,
    )
    odom_angular_scale_sigma: float = param(
        0.02,
        "standard deviation of the odometry's fixed turn-rate scale error (effective track width; casters and "
        "skidding make it larger than the distance error), drawn per world; the magnitude is ours",
        min=0.0,
    )
    odom_trans_noise: float = param(
        0.01, "random-walk error of distance travelled, m per sqrt(m); rate-independent; ours", min=0.0
    )
    odom_rot_noise_per_trans: float = param(
        0.005, "random-walk heading error per distance travelled, rad per sqrt(m); ours", min=0.0
    )
    odom_rot_noise_per_rot: float = param(
        0.02, "random-walk heading error per angle turned, rad per sqrt(rad); ours", min=0.0
    )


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
        0.01,
        "group normal neighbours into cells this big (m), ours; 0 = every neighbour, as GPD. Coarser cells are "
        "faster and less exact (benchmarks/bench_grasp_detection.py measures both)",
        min=0.0,
    )
    frame_radius: float = param(
        0.01, "radius of the normals that make a seed's local frame (m; GPD nn_radius)", min=1e-4
    )
    num_orientations: int = param(8, "hand orientations about the curvature axis, over [-90, 90) degrees (GPD)", min=1)
    num_finger_placements: int = param(10, "lateral finger placements per orientation (GPD, hard-coded 10)", min=2)
    init_bite: float = param(0.01, "how far the fingers first reach past the seed along the approach (m; GPD)", min=0.0)
    deepen_step: float = param(0.005, "step for pushing the hand deeper onto the object (m; GPD)", min=1e-4)
    friction_cone_deg: float = param(
        20.0, "friction cone half-angle for viable jaw contacts (deg; GPD)", min=0.0, max=90.0
    )
    min_viable: int = param(
        6, "viable contacts per jaw for a FULL antipodal grasp; support saturates here (GPD)", min=1
    )
    extremal_threshold: float = param(
        0.003, "contacts lie within this of a jaw's extreme closing point (m; GPD)", min=0.0
    )
    min_width: float = param(
        0.005, "narrowest grasp kept (m): the paper's aperture limit alpha, also the grasp rank's", min=0.0
    )
    aperture_margin: float = param(
        0.005,
        "width margin to the aperture limits [min_width, gripper.max_width] that counts as full (m): the paper's "
        "gamma, used by the detector's score and the grasp rank's w",
        min=1e-6,
    )
    clearance_full: float = param(
        0.005,
        "finger-to-nearest-point gap that counts as full clearance in the detector's score (m), ours: the same "
        "5 mm as the paper's gamma",
        min=1e-6,
    )
    workspace_min: tuple[float, float, float] = param(
        (-10.0, -10.0, -10.0), "lower corner of the crop box, cloud frame (m); large so nothing is cut by default"
    )
    workspace_max: tuple[float, float, float] = param(
        (10.0, 10.0, 10.0), "upper corner of the crop box, cloud frame (m)"
    )
    nms_distance: float = param(
        0.02,
        "grasps nearer than this AND within nms_angle_deg of a better one are dropped "
        "(m; about one 22 mm pad width: closer grasps press on the same patch)",
        min=0.0,
    )
    nms_angle_deg: float = param(20.0, "rotation angle for NMS (deg; the friction cone half-angle)", min=0.0, max=180.0)
    top_k: int = param(50, "grasps returned, best first (the paper's K = 50)", min=1)
    visibility_bin: float = param(
        0.005, "angular bin of the depth maps that tell seen-free space (rad; ~1.5 voxels at 1 m)", min=1e-5
    )
    visibility_margin: float = param(
        0.005, "depth tolerance when testing whether a finger is in seen-free space (m; depth noise at ~1 m)", min=0.0
    )
    finger_samples: int = param(4, "points along each finger tested for seen-free space", min=1)
    tip_margin: float = param(
        0.008,
        "a jaw's contacts nearer than this to the fingertips sit where the closing region is cut: the object "
        "still widens past the tips (m), ours: about the 2F-85 pad's rounded tip, above the 3 mm extremal band",
        min=0.0,
    )
    wrap_contacts: int = param(
        3,
        "contacts of a jaw shallower than the tip margin that show the fingers reach past the object's widest "
        "section; fewer scale the score down (ours: a few points, above single noisy returns)",
        min=1,
    )
    weight_antipodal: float = param(
        2.0, "score weight of antipodal quality: force closure is what holds the object, so it counts double", min=0.0
    )
    weight_support: float = param(1.0, "score weight of contacts per jaw (patch size; GPD's FULL test)", min=0.0)
    weight_bite: float = param(1.0, "score weight of bite depth (object length between the pads)", min=0.0)
    weight_clearance: float = param(1.0, "score weight of finger clearance (tolerance to cloud noise)", min=0.0)
    weight_aperture: float = param(1.0, "score weight of width margin to the aperture limits", min=0.0)


@dataclass(frozen=True)
class GlobalCostmapConfig:
    """The global costmap: costmap_2d's static layer from the map, then its inflation layer.

    Sources: the paper's 2.0 m global inflation; ROS costmap_2d's static layer (lethal_cost_threshold,
    track_unknown_space) and inflation layer (REFERENCE.md, "ROS navigation semantics").
    """

    inflation_radius: float = param(
        2.0, "distance from an obstacle out to which the global costmap inflates (m; the paper's 2.0 m)", min=0.0
    )
    cost_scaling_factor: float = param(
        4.0,
        "decay rate k of the global inflation cost 252 exp(-k (d - inscribed)) (1/m); ours: with the 0.69 m "
        "inscribed radius the cost still reaches 1 at the 2.0 m band's edge (ln 252 / 1.31 = 4.2), where ROS "
        "costmap_2d's default 10 reaches 0 by 1.25 m",
        min=0.0,
    )
    track_unknown: bool = param(
        True,
        "unknown map cells stay NO_INFORMATION (255; the planner's allow_unknown decides) instead of free; "
        "ROS costmap_2d static layer's track_unknown_space default",
    )
    lethal_threshold: int = param(
        100,
        "map occupancy at or above which a cell is lethal (0..100); other known cells are free (trinary); "
        "ROS costmap_2d static layer's lethal_cost_threshold",
        min=1,
        max=100,
    )
    obstacle_range: float = param(
        20.0,
        "the global costmap's obstacle layer: hits of the last scans out to this distance from their sensor are "
        "obstacles when a path is planned (m; 0 = the local costmap's obstacles only); ours: the LMS511 sees a "
        "bin 20 m away, and a first plan that knows it needs no second",
        min=0.0,
    )
    static_tolerance: float = param(
        0.5,
        "an obstacle hit nearer than this to a wall of the prior map is taken for that wall (m); ours: a 0.15 "
        "degree heading error moves a hit 20 m away by 0.05 m, a map wall's own cells lie up to a cell off",
        min=0.0,
    )


@dataclass(frozen=True)
class LocalCostmapConfig:
    """The local costmap: a rolling window around the robot with an obstacle layer and inflation.

    Sources: the paper's 0.5 m local inflation; ROS costmap_2d's rolling window (Costmap2DROS width,
    height, resolution) and obstacle layer (obstacle_range, raytrace_range) (REFERENCE.md).
    """

    window_size: float = param(10.0, "side of the square rolling window (m); ROS costmap_2d's 10 m", min=0.5)
    window_resolution: float = param(0.05, "cell side of the rolling window (m); ROS costmap_2d's 0.05", min=0.005)
    window_inflation_radius: float = param(
        0.5,
        "distance from an obstacle out to which the local costmap inflates (m; the paper's 0.5 m, below the "
        "0.69 m inscribed radius, so the local planner checks the footprint polygon)",
        min=0.0,
    )
    window_cost_scaling_factor: float = param(
        10.0,
        "decay rate of the local inflation cost (1/m); ROS costmap_2d inflation layer's default (it only matters "
        "when the local inflation radius exceeds the inscribed radius)",
        min=0.0,
    )
    obstacle_range: float = param(
        4.5,
        "hits farther than this from their sensor are not marked (m); ours: inside the half window, where ROS "
        "costmap_2d's 2.5 m suits short indoor sensors",
        min=0.0,
    )
    raytrace_range: float = param(
        5.0,
        "rays clear free space out to this distance from their sensor (m); ours: the half window, where ROS "
        "costmap_2d's 3.0 m suits short indoor sensors",
        min=0.0,
    )


@dataclass(frozen=True)
class GlobalPlannerConfig:
    """The global planner: navfn's traversal cost, searched by an 8-connected Dijkstra.

    Sources: ROS navfn (COST_NEUTRAL, COST_FACTOR, allow_unknown, default_tolerance; REFERENCE.md and the
    navigation background notes); the path's smoothing and spacing are ours.
    """

    neutral_cost: float = param(50.0, "cost of crossing one free cell (navfn's COST_NEUTRAL)", min=1.0)
    cost_factor: float = param(
        0.8, "traversal cost per unit of costmap value: neutral + factor * c (navfn's COST_FACTOR)", min=0.0
    )
    allow_unknown: bool = param(
        True, "plan through NO_INFORMATION cells at the highest passable cost (navfn's allow_unknown)"
    )
    default_tolerance: float = param(
        0.0,
        "when the goal cell cannot be reached, end at the reachable cell nearest the goal within this "
        "square half-size (m; navfn's default_tolerance)",
        min=0.0,
    )
    smoothing_cells: int = param(
        5, "moving-average window over the cell path, in cells (1 = the raw 8-connected path); ours", min=1
    )
    max_point_gap: float = param(
        0.5, "largest distance between consecutive path points (m); the navigation parts' contract", min=0.01, max=0.5
    )


@dataclass(frozen=True)
class LocalPlannerConfig:
    """Trajectory rollout, as ROS base_local_planner's TrajectoryPlannerROS drives a differential base.

    Sources: base_local_planner's cfg/BaseLocalPlanner.cfg and trajectory_planner_ros.cpp defaults, the
    paper's speed and pdist_scale > gdist_scale (REFERENCE.md, "The paper", "ROS navigation semantics").
    The acceleration limits are the base's (``base.linear_acceleration``, ``base.angular_acceleration``).
    """

    max_vel_x: float = param(0.5, "navigation's forward speed limit (m/s): the paper drove at 0.5 m/s", min=0.01)
    min_vel_x: float = param(
        0.1, "slowest forward speed sampled (m/s), base_local_planner's code default min_vel_x", min=0.0
    )
    max_vel_theta: float = param(1.0, "turn-rate limit of the samples (rad/s), base_local_planner's", min=0.01)
    min_in_place_vel_theta: float = param(
        0.4, "slowest in-place turn sampled (rad/s), base_local_planner's min_in_place_vel_theta", min=0.0
    )
    escape_vel: float = param(
        -0.1, "backing-up speed when no trajectory is valid (m/s), base_local_planner's escape_vel", max=0.0
    )
    sim_time: float = param(1.7, "seconds each sampled velocity is simulated, base_local_planner's .cfg", min=0.05)
    sim_granularity: float = param(
        0.025, "largest distance between checked poses of a trajectory (m), base_local_planner's", min=0.001
    )
    angular_sim_granularity: float = param(
        0.025, "largest turn between checked poses of a trajectory (rad), base_local_planner's .cfg", min=0.001
    )
    vx_samples: int = param(
        6,
        "forward speeds sampled in the window reachable in one control period, ours: ROS's .cfg has 20, but "
        "the 40 Hz window is only 2 * acc_lim_x / 40 wide",
        min=1,
    )
    vtheta_samples: int = param(20, "turn rates sampled per forward speed, base_local_planner's vtheta_samples", min=1)
    pdist_scale: float = param(
        0.8,
        "weight of the distance to the global path (per cell), ours: ROS's .cfg pair 0.6 / 0.8 swapped, "
        "since the paper sets pdist_scale > gdist_scale",
        min=0.0,
    )
    gdist_scale: float = param(
        0.6, "weight of the distance to the local goal (per cell), ours (see pdist_scale)", min=0.0
    )
    occdist_scale: float = param(
        0.01, "weight of the highest cost under the footprint along a trajectory, base_local_planner's", min=0.0
    )
    oscillation_reset_dist: float = param(
        0.05, "distance after which the in-place oscillation flags clear (m), base_local_planner's", min=0.0
    )
    escape_reset_dist: float = param(
        0.10, "distance backed up before forward motion is allowed again (m), base_local_planner's", min=0.0
    )
    escape_reset_theta: float = param(
        1.570796,
        "turn after which escaping ends (rad), base_local_planner's .cfg escape_reset_theta (pi/2)",
        min=0.0,
    )
    xy_goal_tolerance: float = param(0.10, "goal position tolerance (m), base_local_planner's", min=0.001)
    yaw_goal_tolerance: float = param(0.05, "goal heading tolerance (rad), base_local_planner's", min=0.001)
    latch_xy_goal_tolerance: bool = param(
        True,
        "once inside the position tolerance only rotate, even if the robot drifts out; ROS's default is off, ours "
        "on: turning in place on casters moves the base's centre by centimetres, and without the latch the robot "
        "left the 0.10 m tolerance while turning and oscillated there for 30 s (navigation benchmark pairs 0, 8)",
    )
    trans_stopped_vel: float = param(
        0.01,
        "forward speed under which the robot counts as stopped (m/s); TrajectoryPlannerROS hard-codes 0.01",
        min=0.0,
    )
    rot_stopped_vel: float = param(
        0.01,
        "turn rate under which the robot counts as stopped (rad/s); TrajectoryPlannerROS hard-codes 0.01",
        min=0.0,
    )
    prune_distance: float = param(
        1.0,
        "the plan is followed from its first point this near the robot (m); ROS's prunePlan hard-codes 1 m",
        min=0.0,
    )
    lethal_cost_threshold: int = param(
        254,
        "a footprint over a cell of this cost or more is a collision: lethal (254) and unknown (255), as Nav2 "
        "DWB's ObstacleFootprintCritic checks the footprint polygon; base_local_planner's footprintCost also "
        "refuses inscribed cells (253), which with the paper's 0.5 m local inflation (below the 0.69 m inscribed "
        "radius) asks every corner to keep 0.5 m from every obstacle, more room than the streets' parked vans leave",
        min=1,
        max=255,
    )
    footprint_cover_spacing: float = param(
        0.2,
        "side of the squares whose circles cover the footprint polygon for the collision check (m), ours: "
        "the check is conservative by at most about half of this plus half a cell's diagonal",
        min=0.01,
    )


@dataclass(frozen=True)
class ReadjustConfig:
    """The paper's base readjust on the mean distances of the two fixed cameras' scans, and its bounds.

    Sources: the paper's thresholds (REFERENCE.md, "The paper"); speeds and bounds are ours.
    """

    forward_sum_threshold: float = param(
        1.75, "drive forward while mu_left + mu_right is at least this (m): the paper's 1.75 m", min=0.0
    )
    turn_difference_threshold: float = param(
        0.3, "turn while |mu_left - mu_right| is at least this (m): the paper's 0.3 m", min=0.0
    )
    readjust_speed: float = param(0.1, "forward speed while readjusting (m/s), ours: a slow creep", min=0.001)
    readjust_turn_rate: float = param(0.2, "turn rate while readjusting (rad/s), ours", min=0.001)
    readjust_time_limit_s: float = param(
        30.0, "simulated seconds a readjust may take before it stops as bounded (s), ours", min=0.0
    )
    readjust_distance_limit: float = param(
        1.0, "farthest the base may drive forward while readjusting (m), ours: about the arm's reach", min=0.0
    )
    readjust_angle_limit: float = param(1.047198, "largest turn while readjusting (rad), ours: 60 degrees", min=0.0)
    stall_time_s: float = param(
        2.0,
        "a phase whose odometry shows under min_progress_fraction of the commanded motion over this long is blocked "
        "(s), ours: something at the bumper (the sim base stops 2 cm short of any body), so the base goes no nearer",
        min=0.1,
    )
    min_progress_fraction: float = param(
        0.25, "share of the commanded motion below which a phase counts as blocked, ours", min=0.0, max=1.0
    )
    within_reach_sum: float = param(
        2.1,
        "a readjust stopped by a bound or a block still succeeds when mu_left + mu_right is at most this (m), ours: "
        "objects about 1.65 m ahead of the base centre on its axis (the arm's mount at 0.66 m plus 1.0 m of floor "
        "reach, robot.mount_xyz) lie 1.07 m from each camera at (0.72, +-0.52) m",
        min=0.0,
    )
    within_reach_difference: float = param(
        0.6,
        "... and |mu_left - mu_right| at most this (m), ours: a pile 1.5 m ahead and 0.5 m to one side (1 m from "
        "the arm's mount) gives about 0.5 m",
        min=0.0,
    )


@dataclass(frozen=True)
class AmclConfig:
    """Localisation on the prior map: an AMCL-style particle filter.

    Sources: ROS amcl (navigation noetic, ``amcl_node.cpp``, ``amcl_laser.cpp``, ``amcl_odom.cpp``,
    ``pf/pf.c``, ``pf/pf_kdtree.c``); where its code and its ``cfg/AMCL.cfg`` differ, the value the
    node runs with (REFERENCE.md, "ROS navigation semantics").
    """

    min_particles: int = param(100, "fewest particles KLD sampling keeps, amcl's min_particles", min=1)
    max_particles: int = param(
        5000, "most particles, also the size of the initial set, amcl's max_particles", min=1, max=1_000_000
    )
    kld_err: float = param(
        0.01, "KLD sampling: bound on the error between true and sampled distribution, amcl's kld_err", min=1e-6
    )
    kld_z: float = param(
        0.99,
        "KLD sampling: the normal quantile of the bound; amcl's kld_z, used as the quantile itself as pf.c does",
        min=0.0,
    )
    kld_bin_xy: float = param(0.5, "KLD and cluster histogram bin side (m), pf_kdtree's hard-coded 0.5", min=1e-3)
    kld_bin_yaw_deg: float = param(
        10.0, "KLD and cluster histogram bin in heading (deg), pf_kdtree's hard-coded 10", min=0.1, max=360.0
    )
    update_min_d: float = param(
        0.2, "odometry travel along x or y (m) before the filter updates, amcl's update_min_d", min=0.0
    )
    update_min_a: float = param(
        0.523599, "odometry turn (rad) before the filter updates, amcl's update_min_a (pi/6)", min=0.0
    )
    resample_interval: int = param(2, "filter updates between resamplings, amcl's resample_interval", min=1)
    laser_max_beams: int = param(
        30, "beams of each scan the sensor model uses, evenly spaced, amcl's laser_max_beams", min=2
    )
    laser_z_hit: float = param(0.95, "likelihood field: weight of the Gaussian hit term, amcl's laser_z_hit", min=0.0)
    laser_z_rand: float = param(
        0.05, "likelihood field: weight of the uniform random term, amcl's laser_z_rand", min=0.0
    )
    laser_sigma_hit: float = param(
        0.2, "likelihood field: std dev of the hit term (m), amcl's laser_sigma_hit", min=1e-4
    )
    laser_likelihood_max_dist: float = param(
        2.0, "likelihood field: distance to the nearest obstacle is capped here (m), amcl's value", min=0.0
    )
    odom_model_type: str = param(
        "diff",
        "odometry motion model, amcl's odom_model_type: diff (amcl's default, which uses the variance "
        "expressions as standard deviations) or diff-corrected (their square roots)",
        choices=("diff", "diff-corrected"),
    )
    odom_alpha1: float = param(0.2, "rotation noise from rotation, amcl's odom_alpha1", min=0.0)
    odom_alpha2: float = param(0.2, "rotation noise from translation, amcl's odom_alpha2", min=0.0)
    odom_alpha3: float = param(0.2, "translation noise from translation, amcl's odom_alpha3", min=0.0)
    odom_alpha4: float = param(0.2, "translation noise from rotation, amcl's odom_alpha4", min=0.0)
    odom_min_bearing_travel: float = param(
        0.01,
        "below this odometry travel (m) the motion counts as a turn in place (no bearing), amcl_odom.cpp's 0.01",
        min=0.0,
    )
    recovery_alpha_slow: float = param(
        0.001,
        "decay of the slow average of the measurement likelihood, amcl's recovery_alpha_slow (the node's code "
        "default; the .cfg says 0 = off)",
        min=0.0,
        max=1.0,
    )
    recovery_alpha_fast: float = param(
        0.1, "decay of the fast average of the measurement likelihood, amcl's recovery_alpha_fast", min=0.0, max=1.0
    )
    recovery_reset_averages: bool = param(
        False,
        "restart both likelihood averages after random particles were drawn, as amcl's pf.c does; ours: off, as "
        "Thrun's Augmented MCL, since after the restart a kidnapped filter that settles on a wrong hypothesis "
        "never draws random particles again",
    )


@dataclass(frozen=True)
class CloudToScanConfig:
    """A camera cloud flattened to a planar scan, as ROS pointcloud_to_laserscan does.

    Sources: pointcloud_to_laserscan (ROS 1 nodelet and ROS 2 node, the same parameters); the height
    band's lower edge from the D415 noise model (camera.*) and the fixed cameras' placement (robot.*).
    """

    band_min_height: float = param(
        0.05,
        "lowest point kept (m above the floor), pointcloud_to_laserscan's min_height; ours: over 6 sigma of the "
        "floor's height noise where the fixed cameras see it farthest (under 8 mm with the realistic profile's "
        "3x D415 floor), half a 10 cm can's height",
        min=0.0,
    )
    band_max_height: float = param(
        2.0, "highest point kept (m), pointcloud_to_laserscan's max_height; ours: costmap_2d's max_obstacle_height"
    )
    band_min_range: float = param(
        0.0,
        "nearest point kept, horizontal distance from the base origin (m), pointcloud_to_laserscan's range_min",
        min=0.0,
    )
    band_max_range: float = param(
        4.0,
        "farthest point kept (m); pointcloud_to_laserscan's range_max is unbounded, ours: the D415's useful depth",
        min=0.0,
    )
    bin_angle_min: float = param(-3.141593, "first bin's angle (rad), pointcloud_to_laserscan's angle_min (-pi)")
    bin_angle_max: float = param(3.141593, "last bin's angle (rad), pointcloud_to_laserscan's angle_max (pi)")
    bin_angle_increment: float = param(
        0.0174533, "bin width (rad), pointcloud_to_laserscan's angle_increment (1 deg)", min=1e-5
    )
    use_inf: bool = param(True, "empty bins are +inf, else band_max_range + inf_epsilon; pointcloud_to_laserscan's")
    inf_epsilon: float = param(
        1.0,
        "with use_inf false, empty bins are this far beyond band_max_range (m), pointcloud_to_laserscan's",
        min=0.0,
    )


@dataclass(frozen=True)
class MoveBaseConfig:
    """The navigation executive (move_base's state machine, autotrans.skills.navigation.executive).

    Sources: move_base's parameters (move_base/src/move_base.cpp, cfg/MoveBase.cfg, noetic) and
    RotateRecovery's (rotate_recovery/src/rotate_recovery.cpp); the blocked-path replanning is Nav2's
    idea (its tree replans); the rest is ours, each said so.
    """

    planner_patience_s: float = param(
        5.0,
        "simulated seconds the planner may keep failing before recoveries start (move_base planner_patience)",
        min=0.0,
    )
    controller_patience_s: float = param(
        15.0,
        "simulated seconds without a valid command before recoveries start (move_base controller_patience, "
        "its code default)",
        min=0.0,
    )
    planner_retry_period_s: float = param(
        0.5,
        "simulated seconds between planning attempts while planning fails; ours: move_base retries at once "
        "(planner_frequency 0), but a deterministic planner on an unchanged costmap answers the same",
        min=0.0,
    )
    recovery_behavior_enabled: bool = param(True, "run recovery behaviours before aborting (move_base)")
    clearing_rotation_allowed: bool = param(True, "the recoveries include rotating in place (move_base)")
    conservative_reset_dist: float = param(
        3.0,
        "the conservative reset forgets obstacles outside a square this wide around the robot (m), move_base's "
        "conservative_reset_dist; the aggressive reset keeps a square 4 circumscribed radii wide, as move_base",
        min=0.0,
    )
    oscillation_timeout_s: float = param(
        30.0,
        "recover when the robot has not moved oscillation_distance in this time; 0 = off (move_base's default, "
        "which leaves a robot that alternates valid and failed control cycles in place stalled for ever); "
        "ours: twice the longest turn to a goal heading (2 pi at min_in_place_vel_theta, 16 s) and some",
        min=0.0,
    )
    oscillation_distance: float = param(
        0.5, "how far the robot must move to count as not oscillating (m; move_base)", min=0.0
    )
    replan_on_blocked_path: bool = param(
        True, "plan anew when the path ahead runs into an obstacle of the local costmap; ours, as Nav2 replans"
    )
    blocked_path_lookahead: float = param(
        2.5,
        "how far along the path the blocked-path check looks (m); ours: costmap_2d's obstacle_range, how far "
        "obstacles are marked",
        min=0.0,
    )
    blocked_path_tolerance: float = param(
        0.10,
        "a path point nearer than the robot's inscribed radius less this to a lethal cell of the local costmap "
        "blocks the path (m); ours: two local cells, since the local costmap's copy of a mapped wall may lie a "
        "cell off the map's, and a path the global planner keeps an inscribed radius from the map's walls must "
        "not count as blocked by their copies",
        min=0.0,
    )
    rotate_yaw_tolerance: float = param(
        0.10, "heading tolerance that ends the rotate recovery (rad; base_local_planner yaw_goal_tolerance)", min=1e-4
    )
    rotate_check_step: float = param(
        0.017, "heading step of the rotate recovery's collision check (rad; rotate_recovery sim_granularity)", min=1e-4
    )
    rotate_timeout_s: float = param(
        30.0,
        "simulated seconds after which a rotate recovery that cannot finish gives up; ours (ROS has none)",
        min=0.0,
    )


@dataclass(frozen=True)
class NavigationStackConfig:
    """How the navigation stack is put together on the robot (autotrans.skills.navigation.navigation_stack).

    Sources: amcl's initial pose covariance, costmap_2d's update rate and obstacle-layer default,
    the paper's two fixed cameras; the map path and the camera rate are ours.
    """

    map_file: str = param(
        "maps/dock.yaml",
        "the prior map (map_server YAML); a path that does not exist as given is looked up in the package's "
        "assets (assets/maps/dock.yaml is written by autotrans map build)",
    )
    initial_sigma_xy: float = param(
        0.5, "standard deviation of the initial pose in x and y (m); amcl's initial_cov_xx = 0.5 * 0.5", min=0.0
    )
    initial_sigma_yaw: float = param(
        0.2618, "standard deviation of the initial heading (rad); amcl's initial_cov_aa = (pi/12)^2", min=0.0
    )
    local_costmap_rate_hz: float = param(
        5.0, "how often the local costmap takes the sensors' observations (Hz; costmap_2d update_frequency)", min=0.1
    )
    lidar_scan_rate_hz: float = param(
        10.0,
        "how often the lidar is read for the localiser and the local costmap (Hz); ours: the filter updates every "
        "0.2 m (0.4 s at 0.5 m/s) and the costmap at 5 Hz, so more scans go unused",
        min=0.1,
    )
    camera_scan_rate_hz: float = param(
        2.0,
        "how often the fixed cameras' clouds become scans for the local costmap and the readjust (Hz); ours: a new "
        "look every 0.25 m at 0.5 m/s, the cameras seeing about 1-3 m ahead; each look renders both cameras",
        min=0.1,
    )
    camera_scan_sources: tuple[str, ...] = param(
        ("left", "right"), "the fixed cameras whose clouds become scans, left first (the paper's mu_l, mu_r)"
    )
    clear_along_no_return: bool = param(
        False, "beams with no return clear the local costmap to their range limit (costmap_2d inf_is_valid, false)"
    )


@dataclass(frozen=True)
class MappingConfig:
    """Building the prior map from odometry and lidar: a log-odds occupancy grid with scan matching.

    A stand-in for GMapping (``autotrans.skills.navigation.mapping`` says what it keeps and drops).
    Sources: slam_gmapping's defaults (REFERENCE.md, "ROS navigation semantics"; background
    nav_anchors.md, section 5.2), OctoMap's default sensor model, map_server's thresholds.
    """

    delta: float = param(0.05, "map cell size (m), GMapping's delta", min=0.005, max=1.0)
    linear_update: float = param(
        1.0, "distance the robot must drive before the next scan is used (m), GMapping's linearUpdate", min=0.0
    )
    angular_update: float = param(
        0.5, "angle the robot must turn before the next scan is used (rad), GMapping's angularUpdate", min=0.0
    )
    usable_range: float = param(
        40.0,
        "beams mark and clear the map up to this range (m), GMapping's maxUrange; ours, half the LMS511's 80 m: "
        "far walls pin the scan match along the streets (benchmarks/bench_mapping.py compares ranges), and "
        "beyond it the 0.5 deg beams lie more than 0.35 m apart",
        min=0.1,
    )
    clear_no_return: bool = param(
        False,
        "beams without a return clear the map out to usable_range, as slam_gmapping does with maximum-range "
        "readings; ours: off, because a beam without a return may have been blocked by the robot itself (the "
        "lidar's outermost beams graze the chassis), and clearing along it would erase walls",
    )
    hit_probability: float = param(
        0.7, "occupancy probability a beam's end point gives its cell (OctoMap's prob_hit)", min=0.5, max=1.0
    )
    miss_probability: float = param(
        0.4, "occupancy probability a beam passing through gives a cell (OctoMap's prob_miss)", min=0.0, max=0.5
    )
    clamp_low: float = param(
        0.12,
        "lowest occupancy probability a cell keeps, so it can change again (OctoMap's clamping_thres_min)",
        min=0.0,
        max=0.5,
    )
    clamp_high: float = param(
        0.97, "highest occupancy probability a cell keeps (OctoMap's clamping_thres_max)", min=0.5, max=1.0
    )
    occupied_probability: float = param(
        0.65, "cells above this probability are written occupied (100), map_server's occupied_thresh", min=0.5, max=1.0
    )
    free_probability: float = param(
        0.5,
        "cells below this probability are written free (0), the rest of the seen cells unknown; ours: more "
        "evidence of free space than of an obstacle",
        min=0.0,
        max=0.5,
    )
    scan_matching: bool = param(
        True, "correct each odometry step by matching the scan against the map so far (GMapping's scan matcher)"
    )
    match_window_linear: float = param(
        0.3, "half-width of the searched position window around the odometry prediction (m), ours", min=0.0
    )
    match_window_angular: float = param(
        0.1, "half-width of the searched heading window around the odometry prediction (rad), ours", min=0.0
    )
    match_step_linear: float = param(0.05, "position step of the exhaustive search (m), GMapping's lstep", min=0.001)
    match_step_angular: float = param(
        0.01, "heading step of the exhaustive search (rad), ours: finer than GMapping's astep 0.05", min=0.0001
    )
    match_iterations: int = param(
        5, "halvings of the steps in the local refinement after the search, GMapping's iterations", min=0
    )
    match_sigma: float = param(
        0.05, "spread of the likelihood field around occupied cells (m), GMapping's sigma", min=0.001
    )
    match_prior_linear: float = param(
        0.15,
        "standard deviation of the odometry prior on the matched position (m), ours: keeps the match on the "
        "odometry where the scan cannot tell (a long street)",
        min=0.001,
    )
    match_prior_angular: float = param(
        0.05, "standard deviation of the odometry prior on the matched heading (rad), ours", min=0.0001
    )
    match_beam_step: int = param(2, "use every n-th beam for matching, ours (GMapping's lskip + 1)", min=1)
    min_match_score: float = param(
        0.2,
        "least mean likelihood of the scan's points for a match to be trusted; below it the odometry is kept "
        "(ours, after GMapping's minimumScore)",
        min=0.0,
        max=1.0,
    )
    map_margin: float = param(1.0, "unknown border kept around the seen cells of the written map (m), ours", min=0.0)


@dataclass(frozen=True)
class MapSurveyConfig:
    """Driving the robot along a world's exploration route to record the data a map is built from.

    The driver steers on the simulator's true pose, as a tele-operator would by eye; the map itself
    is built only from odometry and lidar.
    """

    survey_speed: float = param(
        1.0, "forward speed of the survey drive (m/s), ours: the base's limit; mapping is not navigation", min=0.01
    )
    survey_turn_in_place: float = param(
        0.6, "heading error above which the driver turns on the spot before driving on (rad), ours", min=0.0
    )
    survey_heading_gain: float = param(1.5, "turn rate per radian of heading error (1/s), ours", min=0.0)
    survey_waypoint_tolerance: float = param(
        0.4, "distance at which a route waypoint counts as reached (m), ours", min=0.01
    )
    survey_time_limit: float = param(
        1800.0, "simulated seconds the survey may take; a drive that has not ended by then fails (ours)", min=1.0
    )
    quality_sight_range: float = param(
        10.0,
        "map quality is judged on the obstacle faces and free cells within this distance of the route (m), ours",
        min=0.1,
    )
    quality_street_width: float = param(
        2.0, "free cells within this distance of the route are the streets the map must show free (m), ours", min=0.05
    )


# --- perception before grasping, drop points, hand-state check (issue 9) ---------------------------

#: Pixels of the D415 mode the paper used (1280 x 720): its point-count thresholds are counts of these.
PAPER_CAMERA_PIXELS = 1280 * 720


@dataclass(frozen=True)
class SegmentationConfig:
    """Support-surface removal and object clusters before grasp detection (GPD's ``sampleAbovePlane``, ours).

    GPD fits a RANSAC plane at 0.01 m and samples only off it; the other numbers are ours, chosen for
    the D415's noise at 1-2 m in the realistic profile (benchmarks/bench_segmentation.py measures them).
    """

    plane_sample_points: int = param(
        3000,
        "the support plane is fitted on this many points drawn at random from the cloud (all of a smaller "
        "one), ours: a plane needs few; scoring 200 hypotheses on them takes a few ms",
        min=3,
    )
    plane_iterations: int = param(200, "RANSAC plane hypotheses, ours (floor share >= 30 %: miss < 1e-3)", min=1)
    plane_inlier_distance: float = param(
        0.01, "RANSAC inlier distance to a plane hypothesis (m), GPD's sampleAbovePlane", min=0.0001
    )
    plane_max_tilt_deg: float = param(
        15.0, "largest angle between the support plane's normal and +z (deg), ours", min=0.0, max=90.0
    )
    plane_min_points: int = param(100, "fewest inliers (of the thinned cloud) a support plane needs, ours", min=3)
    plane_max_below: float = param(
        0.2,
        "a support has nothing under it: a plane with more points than this share of its inliers lower than "
        "support_distance under it (the tops of objects, with their sides below) is refused, ours",
        min=0.0,
    )
    plane_height_window: float = param(
        0.05,
        "when the support's height is known (floor, basket bottom), a plane more than this far from it is "
        "refused and the known height is used instead (m), ours",
        min=0.0,
    )
    support_distance: float = param(
        0.02,
        "points closer to the support plane than this, or below it, are the support (m), ours: about 2 sigma "
        "of the realistic profile's depth noise at 1.6 m range",
        min=0.0,
    )
    cluster_tolerance: float = param(
        0.02,
        "Euclidean clustering: points closer than this join one cluster (m), ours: ~3 pixel spacings at "
        "1.3 m for the 320-wide render",
        min=0.0001,
    )
    min_cluster_points: int = param(30, "smaller clusters are noise, not objects (points), ours", min=1)


@dataclass(frozen=True)
class SelfFilterConfig:
    """Removing the robot's own points from a cloud (ROS robot_self_filter's padding and scale)."""

    self_padding: float = param(
        0.02,
        "added to every collision shape's size before testing points (m); robot_self_filter's default is "
        "0.01, ours doubled for the realistic profile's depth noise",
        min=0.0,
    )
    self_scale: float = param(
        1.0, "every collision shape's size is multiplied by this first; robot_self_filter's default 1.0", min=0.0
    )


@dataclass(frozen=True)
class DropPointConfig:
    """Where to drop a held object: the paper's bin rule (equations 5-7) and spots over the basket."""

    bin_floor_margin: float = param(
        0.05, "points up to this height above the floor are dropped before clustering (m), the paper's h_min + 0.05"
    )
    bin_clearance: float = param(
        0.30, "the drop point lies this far above the bin's highest point (m), the paper's max z + 0.30", min=0.0
    )
    bin_min_points: int = param(
        10_000,
        "fewest points of the biggest cluster for it to count as the bin, at the paper's 1280x720; scaled by "
        "the rendered pixels (10 000 * w * h / 921 600, 625 at 320x180)",
        min=1,
    )
    bin_cluster_tolerance: float = param(
        0.05, "Euclidean clustering distance for the bin (m), ours: the bin's walls are seen sparsely", min=0.0001
    )
    bin_default_position: tuple[float, float, float] = param(
        (1.35, 0.0, 1.20),
        "drop point when no bin is seen, base frame (m), ours: over the fixed cameras' target, where the base "
        "readjust puts the bin, 0.30 m above a 0.9 m bin; within the arm's reach",
    )
    basket_grid: tuple[int, int] = param(
        (3, 2), "drop spots over the basket along its length and width, ours: consecutive drops use the next", min=1
    )
    basket_margin: float = param(
        0.10, "spots keep this far from the basket's inner walls (m), ours: half a can's length", min=0.0
    )
    basket_clearance: float = param(
        0.25, "drop height above the basket's rim (m), ours: clears a heap at the rim", min=0.0
    )


@dataclass(frozen=True)
class HandStateConfig:
    """The paper's hand-state check after close and lift (REFERENCE.md, "The paper")."""

    closed_width: float = param(
        0.004,
        "an opening at most this wide counts as fully closed (m), ours: a bag knot's film is 1-3 mm thick",
        min=0.0,
    )
    occluded_points: int = param(
        100_000,
        "fewer points under the gripper than this means the view is occluded, object held; the paper's "
        "100 000 of 1280x720 (10.9 %), scaled by the rendered pixels (6 250 at 320x180)",
        min=1,
    )
    view_half_width: float = param(
        1.0, "half width of the box under the gripper whose points count (m), flange x and y, ours", min=0.0
    )
    view_depth: float = param(
        3.0, "depth of that box beyond the fingertips along the tool axis (m), ours: the D415's useful range", min=0.0
    )
    wrist_speed_fraction: float = param(
        0.5, "the wrist turns at this fraction of its speed limit (1), ours", min=0.01, max=1.0
    )


@dataclass(frozen=True)
class ObjectFrictionConfig:
    """Spinning and rolling friction of the pile objects, per material (a scene applies them as it loads objects).

    Both are lengths, as Bullet takes them: it resists spinning about the contact normal with a torque of
    ``spinning`` x normal force and rolling with ``rolling`` x normal force, each multiplied by the
    partner's lateral friction (btManifoldResult's combined spinning and rolling friction), so the values
    are those against a partner of lateral friction 1.0 (the gripper's pads, asphalt). Bullet keeps one
    value per body: an object takes its gripped material's (``ObjectSpec.material``).

    Spinning, ours: a uniformly pressed disc contact of radius a resists spinning with (2/3) mu N a, so
    spinning = (2/3) x the material's lateral friction x a, with a = 0.011 m, half the 22 mm width of the
    2F-85's pad (REFERENCE.md, "Gripper"), where Bullet's default is 0. Rolling: rolling-resistance
    coefficient x radius. Measured coefficients: 0.01-0.015 for a car tyre on asphalt, about 0.001 for
    steel on steel (Gillespie, Fundamentals of Vehicle Dynamics, SAE 1992, ch. 4; the Engineering ToolBox
    table); for a light hollow can, bottle or cup on asphalt, ours: 0.03-0.05 (its thin wall rides over
    the asphalt's texture) x a 3-4 cm radius gives about 1.5 mm.
    """

    spinning_plastic_film: float = param(
        0.0044, "spinning friction of LDPE trash-bag film (m), ours: (2/3) x mu 0.6 x 11 mm", min=0.0, max=0.1
    )
    rolling_plastic_film: float = param(
        0.005, "rolling friction of LDPE trash-bag film (m), ours: a sagging bag barely rolls", min=0.0, max=0.1
    )
    spinning_plastic: float = param(
        0.0029, "spinning friction of a PET bottle (m), ours: (2/3) x mu 0.4 x 11 mm", min=0.0, max=0.1
    )
    rolling_plastic: float = param(
        0.0015, "rolling friction of a PET bottle on asphalt (m), ours: Crr 0.03-0.05 x 3.3 cm radius", min=0.0, max=0.1
    )
    spinning_aluminium: float = param(
        0.0033, "spinning friction of a painted aluminium can (m), ours: (2/3) x mu 0.45 x 11 mm", min=0.0, max=0.1
    )
    rolling_aluminium: float = param(
        0.0015, "rolling friction of an aluminium can on asphalt (m), ours: Crr 0.03-0.05 x 3.3 cm", min=0.0, max=0.1
    )
    spinning_paper: float = param(
        0.0037, "spinning friction of a coated paper cup (m), ours: (2/3) x mu 0.5 x 11 mm", min=0.0, max=0.1
    )
    rolling_paper: float = param(
        0.0015, "rolling friction of a paper cup on asphalt (m), ours: Crr 0.03-0.05 x 3-4.5 cm", min=0.0, max=0.1
    )
    spinning_steel: float = param(
        0.0033, "spinning friction of steel tool heads (m), ours: (2/3) x mu 0.45 x 11 mm", min=0.0, max=0.1
    )
    rolling_steel: float = param(
        0.0, "rolling friction of steel tool heads (m): flat plates do not roll", min=0.0, max=0.1
    )
    spinning_steel_tube: float = param(
        0.0033, "spinning friction of a steel handle socket (m), ours: (2/3) x mu 0.45 x 11 mm", min=0.0, max=0.1
    )
    rolling_steel_tube: float = param(
        0.0, "rolling friction of a steel handle socket (m): part of a tool lying flat", min=0.0, max=0.1
    )
    spinning_wood: float = param(
        0.0040, "spinning friction of an ash tool handle (m), ours: (2/3) x mu 0.55 x 11 mm", min=0.0, max=0.1
    )
    rolling_wood: float = param(
        0.0005, "rolling friction of an ash handle on asphalt (m), ours: Crr ~0.035 x 14 mm radius", min=0.0, max=0.1
    )
    spinning_rubber: float = param(
        0.0066, "spinning friction of the hand fork's rubber grip (m), ours: (2/3) x mu 0.9 x 11 mm", min=0.0, max=0.1
    )
    rolling_rubber: float = param(
        0.001, "rolling friction of a rubber grip on asphalt (m), ours: Crr ~0.06 x 16 mm radius", min=0.0, max=0.1
    )
    spinning_fruit_skin: float = param(
        0.0033, "spinning friction of apple and orange skin (m), ours: (2/3) x mu 0.45 x 11 mm", min=0.0, max=0.1
    )
    rolling_fruit_skin: float = param(
        0.0015, "rolling friction of fruit on asphalt (m), ours: Crr ~0.04 x 4 cm radius (soft skin)", min=0.0, max=0.1
    )


@dataclass(frozen=True)
class AttemptConfig:
    """Thresholds for classifying a grasp attempt from the world's ground truth (metrics only), ours.

    The paper names the failure causes (REFERENCE.md, "The paper": failure causes) but no thresholds.
    """

    moved_before_grasp: float = param(
        0.05,
        "an attempt that holds nothing after the close failed because its object moved before the grasp when "
        "the object nearest the grasp point had moved farther than this since perception (m), ours: more than "
        "half the 85 mm stroke, farther than a closing finger itself pushes an object it misses",
        min=0.0,
    )
    target_radius: float = param(
        0.15,
        "the attempt's object is the one whose centre lies nearest the grasp point at perception, within this "
        "radius (m), ours: the longest gripped half of a 0.3 m object; none nearer means no object moved",
        min=0.0,
    )


@dataclass(frozen=True)
class MotionConfig:
    """Collision-free arm motion, its time parametrisation, and the grasp and drop motions.

    Sources: the paper and issue 9 (approach 10 cm, lift 0.3 m); the URScript manual (``movej``'s
    default joint acceleration 1.4 rad/s^2, since UR publishes no acceleration limits: ur_description's
    joint_limits.yaml says so); OMPL's and MoveIt's planning defaults. Values marked "ours" are choices.
    """

    check_resolution: float = param(
        0.03,
        "largest joint step (rad, any joint) between configurations checked for collision along a motion, "
        "straight or planned; ours, finer than MoveIt's default (0.005 of the joint space's extent, about "
        "0.14 rad for the UR10)",
        min=1e-4,
        max=0.5,
    )
    planning_time_limit: float = param(
        1.0,
        "seconds of the planning thread's CPU time RRT-Connect may search before the motion counts as impossible "
        "(at most ten times that of wall time; ours: a wall-clock limit left it some 300 checks on a loaded machine)",
        min=0.01,
    )
    simplify_path: bool = param(True, "simplify RRT-Connect's path with OMPL's path simplifier (MoveIt does)")
    max_acceleration: tuple[float, ...] = param(
        (1.4, 1.4, 1.4, 1.4, 1.4, 1.4),
        "joint acceleration limits (rad/s^2): URScript movej's default joint acceleration",
        min=0.01,
    )
    velocity_scale: float = param(
        0.8,
        "fraction of the joint speed limits trajectories are timed for; ours: leaves the tracking controller "
        "room to correct errors within the limits",
        min=0.01,
        max=1.0,
    )
    sample_period: float = param(
        0.02, "time between the samples of a timed trajectory (s); ours: shorter than a control period", min=1e-3
    )
    spline_spacing: float = param(
        0.05,
        "paths are resampled at this joint spacing (rad) before the spline that is timed goes through them; "
        "ours: the spline stays near the checked path, and samples that leave it are checked again",
        min=1e-3,
    )
    cartesian_step: float = param(
        0.005, "spacing of the hand poses solved along a straight Cartesian move (m); ours", min=1e-4
    )
    max_joint_jump: float = param(
        0.2,
        "a straight Cartesian move fails where a joint would turn more than this between two hand poses "
        "(rad); ours: keeps the move on one IK branch",
        min=1e-3,
    )
    lift_height: float = param(0.3, "how far the hand rises straight up after closing (m): issue 9's 0.3 m", min=0.0)
    retreat_height: float = param(
        0.15, "how far the hand rises straight up after opening over a drop point (m); ours", min=0.0
    )
    drop_yaw_samples: int = param(
        16, "hand yaws (about the vertical) tried for a tool-down drop pose, evenly spread; ours", min=1
    )
    reached_tolerance: float = param(
        0.05,
        "a motion whose arm stops farther than this from its goal (rad, any joint) failed; ours, ten times "
        "the simulated arm's settle tolerance, for an arm carrying a load",
        min=1e-4,
    )
    arm_timeout_margin: float = param(
        5.0,
        "simulated seconds past a trajectory's duration before a motion counts as timed out; ours",
        min=0.0,
    )
    gripper_timeout: float = param(
        3.0,
        "simulated seconds an open or close may take before it counts as timed out (the full stroke at "
        "the 2F-85's speed takes about 0.6 s); ours",
        min=0.01,
    )


@dataclass(frozen=True)
class PickingConfig:
    """Executing a grasp in the pick trees, ours.

    The paper's gripper (a Robotiq 2F-85) reports the end of a close itself; the simulated fingers,
    closed on nothing, chatter against their joint limit and never come to rest, so the close is
    also over once the opening is at the closed end of the stroke.
    """

    closed_end_width: float = param(
        0.0005,
        "a close is over once the opening has stayed at most this (m) for closed_end_time, ours: the fingers "
        "have met; a bag knot's film (1-3 mm) stops them wider",
        min=0.0,
        max=0.085,
    )
    closed_end_time: float = param(
        0.1,
        "seconds the fingers must stay met before the close is over, ours: an object squeezed out as the fingers "
        "meet has left them by then (the simulator's fingers count as stopped after 0.05 s at rest)",
        min=0.0,
    )


@dataclass(frozen=True)
class SelectionConfig:
    """Choosing the grasp to execute among the reachable ones (issue 9, item 2); every value is ours.

    The paper ranks by R = w * h * v alone; here R orders only the good grasps (jaw support seen on both
    jaws, detection score near the best, shaped for the object), see ``autotrans.skills.grasping.selection``.
    The switches turn each change off, for benchmarks/bench_grasp_selection.py to measure it alone.
    """

    min_jaw_contacts: int = param(
        1,
        "a grasp needs at least this many viable contacts seen on a jaw (the score's viable_left and "
        "viable_right); 0 keeps grasps with no jaw support, ours",
        min=0,
    )
    prefer_both_jaws: bool = param(True, "prefer grasps with min_jaw_contacts seen on each jaw, when any has")
    score_fraction: float = param(
        0.8,
        "R orders only the grasps whose detection score is at least this share of the best one's (among the "
        "reachable, supported, well-shaped ones); 0 orders every grasp by R as the paper does, ours",
        min=0.0,
        max=1.0,
    )
    pair_wrap: bool = param(
        True,
        "wrap the pre-grasp and grasp configurations together, so no joint turns by a full turn between them "
        "near the +-2 pi limits (False: the grasp wrapped alone, as before issue 9)",
    )
    max_joint_step: float = param(
        3.141593,
        "an IK branch on which a joint moves more than this between pre-grasp and grasp is refused (rad), issue 9's pi",
        min=0.0,
    )
    prefer_centroid: bool = param(True, "on long objects prefer grasps near the cluster's centroid")
    long_object_length: float = param(
        0.7,
        "a cluster longer than this (horizontal extent along its main axis, m) is a long object, ours: above "
        "the largest bag (0.58 m), below the shortest long tool (1.29 m)",
        min=0.0,
    )
    centroid_distance: float = param(
        0.12,
        "on a long object the grasp's contact centre must lie within this horizontal distance of the cluster's "
        "centroid, or of the nearest grasp's distance when none comes that close (m), ours: the tools pivoted "
        "out when held 0.4-0.8 m away (issue 9)",
        min=0.0,
    )
    prefer_widest: bool = param(
        True, "prefer grasps whose closing line passes at or below the object's widest horizontal section"
    )
    round_object_size: float = param(
        0.15,
        "the widest-section preference applies to clusters no longer than this (m), ours: fruit is 0.07-0.08 m; "
        "bags (0.26 m and more) are held by their knots, above their widest section",
        min=0.0,
    )
    slice_height: float = param(
        0.01, "horizontal slices of a cluster for finding its widest section (m), ours: ~2 depth-noise sigmas", min=1e-4
    )
    slice_min_points: int = param(5, "slices with fewer points are not measured, ours", min=1)
    widest_share: float = param(
        0.97,
        "slices at least this share of the widest slice's width count as the widest section, ours: a "
        "standing can is widest all the way up, a sphere only within a quarter radius of its equator",
        min=0.0,
        max=1.0,
    )
    widest_tolerance: float = param(
        0.005,
        "the closing line may pass this far above the widest section's top (m), ours: half a slice",
        min=0.0,
    )
    retry_elsewhere_radius: float = param(
        0.04,
        "a grasp within this distance (m) of one of the last retry_elsewhere_count chosen grasps (odometry "
        "frame) is tried only when no other good grasp is left, ours: a crushed cup was gripped 8 times "
        "running while 6 other objects lay by (autotrans run collect_all, seed 0)",
        min=0.0,
    )
    retry_elsewhere_count: int = param(
        2, "how many of the latest chosen grasps retry_elsewhere_radius keeps clear of; 0: off, ours", min=0
    )


@dataclass(frozen=True)
class RecordingConfig:
    """Seeing a run: the recording's cameras, the rerun log's rate and the live tree's redraws (all ours)."""

    chase_distance: float = param(6.0, "--record --view chase: camera distance behind the robot (m); ours", min=0.5)
    chase_elevation_deg: float = param(
        45.0, "--record --view chase: how far the camera looks down (deg); ours", min=0.0, max=89.0
    )
    top_distance: float = param(
        24.0, "--record --view top: camera height above the robot (m); ours, about 20 m of street in view", min=1.0
    )
    log_rate_hz: float = param(
        10.0, "--log: robot poses, scans and the active node logged per simulated second; ours", min=0.1, max=1000.0
    )
    watch_redraw_hz: float = param(
        10.0, "--watch: most redraws of the live tree per wall-clock second on a terminal; ours", min=0.1
    )


@dataclass(frozen=True)
class TaskRunConfig:
    """The main job's run folder and progress line: the driven path, where objects count as left, redraws (ours)."""

    path_period_s: float = param(
        0.5,
        "the driven path (true and estimated) is sampled every this many simulated seconds for map.png; ours",
        min=0.025,
    )
    left_at_pick_radius: float = param(
        1.0,
        "an object on the floor within this distance of the pick point counts as left at the pick point (m); "
        "ours: the pile radius plus what a failed grasp may push an object",
        min=0.0,
    )
    progress_redraw_hz: float = param(
        4.0, "the progress line's most redraws per wall-clock second on a terminal; ours", min=0.1
    )


@dataclass(frozen=True)
class DropPlacementConfig:
    """Placing a held object in its container: shape-aware spots, carrying height, lowering (issue 9); all ours.

    The held object is the registered cloud's cluster at the grasp, carried as rigidly held; a spot is
    chosen so that its outline fits the container's inner footprint, or, when it cannot (a tool longer than
    the basket's diagonal), overhangs the least with its middle over the container.
    """

    fit_margin: float = param(
        0.02, "the held object's outline keeps this far inside the container's inner walls (m), ours", min=0.0
    )
    yaw_samples: int = param(
        36, "hand headings tried for the fit, evenly over a full turn (1), ours: 10 degrees apart", min=1, max=360
    )
    release_height: float = param(
        0.08,
        "the held object's lowest point is lowered to this height over the basket's floor before the gripper "
        "opens (m), ours: under the 0.195 m rim, so nothing bounces out, above a first layer of cans",
        min=0.0,
    )
    rest_gap: float = param(
        0.03,
        "an object too long for the container is released with its lowest point this far above the rim (m), ours: "
        "it comes to rest across the rim",
        min=0.0,
    )
    carry_clearance: float = param(
        0.06,
        "the held object's lowest point passes this far above the container's rim on the way over it (m), ours",
        min=0.0,
    )
    cluster_distance: float = param(
        0.03,
        "the held object is the cluster with a point this close to the grasp's closing region (m), ours: a few voxels",
        min=0.001,
    )
    max_points: int = param(
        3000, "points of the held object's cluster kept for the fit (1), ours: evenly thinned", min=10
    )
    bin_top_band: float = param(
        0.02,
        "the bin's points within this of its highest are its top as seen (m); all on its near half, the fixed "
        "cameras' view ends on its front wall (the 0.95 m cameras see the default 0.9 m bin only to 0.715 m) and "
        "the height comes from drop_point.bin_default_position; ours",
        min=0.0,
    )
    carry_tilt_deg: float = param(
        30.0,
        "the carrying height allows the held object to tilt this far about the grasp (deg), ours: tools gripped "
        "0.3-0.4 m off their middle pivoted 29-36 degrees in the fingers after the lift here",
        min=0.0,
        max=90.0,
    )
    carry_speed_fraction: float = param(
        0.4,
        "the motions carrying a placed object over its container (rise, over, lower) are timed for this fraction "
        "of motion.velocity_scale and of the acceleration limits (1), ours: a tool gripped off its centre of "
        "mass pivots in the fingers and swings out of them when swung at full speed",
        min=0.01,
        max=1.0,
    )


@dataclass(frozen=True)
class HandViewConfig:
    """Where the hand-eye camera looks from in the hand-state check's closed case (issue 9); ours."""

    beyond_min_range: float = param(
        0.40,
        "before counting, the hand rises until the support under the hand-eye camera (the floor, or the basket's "
        "floor over the basket) lies this far beyond the camera's Min-Z (m), ours: an empty hand then sees the "
        "support and anything up to 0.40 m tall on it (a bag is 0.36 m), never nothing",
        min=0.0,
    )
    rise_tries: int = param(
        3, "when that height is out of reach, rises of 1/2, 1/4, ... of it are tried, this many in all (1)", min=1
    )


@dataclass(frozen=True)
class GripConfig:
    """Making grasps grip (issue 9, session 4): the executed approach's depth, the closing axis, the basket; ours.

    See ``autotrans.skills.grasping.execution`` (depth) and ``autotrans.skills.grasping.selection`` (closing
    tilt). Friction figures: Bullet multiplies the pads' 1.0 by the object's 0.4-0.6 (``sim.pad_friction``,
    ``sim/objects.py``), so a squeeze whose line leaves the contact normals by more than atan(0.4) = 22 deg
    pushes the object out.
    """

    extra_depth: float = param(
        0.04,
        "the approach may end this much deeper than the detector's grasp along its approach (m), ours: the "
        "2F-85's pads cover only the fingers' last 37.5 mm, GPD's hand base stops 1-2 cm over a can's lid",
        min=0.0,
        max=0.2,
    )
    palm_clearance: float = param(
        0.01,
        "the deeper approach keeps the palm this far short of the nearest cloud point between the open "
        "fingers (m), ours: a palm 4 mm over a can's lid pressed it over (tests/sim/test_execute_grasp.py)",
        min=0.0,
    )
    finger_clearance: float = param(
        0.01, "and the fingertips this far short of cloud points in front of them (m), ours", min=0.0
    )
    noise_share: float = param(
        0.2,
        "the nearest share of those points is set aside as depth noise, ours: the realistic profile puts a "
        "can's lid up to 1 cm high, GPD's palm stops at the highest point",
        min=0.0,
        max=0.9,
    )
    support_clearance: float = param(
        0.012,
        "and every fingertip corner this far above the support (m), ours: the floor's depth noise and the pads' 6 mm",
        min=0.0,
    )
    blocked_tolerance: float = param(
        0.005,
        "an approach stopped by the object still closes the fingers when the hand is within this of the "
        "detector's grasp depth or deeper (m), ours: a bag's film, half seen, stops the deeper approach",
        min=0.0,
    )
    prefer_level_closing: bool = param(
        True, "prefer grasps whose closing axis lies within max_closing_tilt of horizontal, when any does"
    )
    max_closing_tilt_deg: float = param(
        20.0,
        "largest angle between a preferred grasp's closing axis and the horizontal (deg), ours: under "
        "atan(0.4) = 22 deg, the weakest pad-object friction, since the objects' sides are mostly vertical",
        min=0.0,
        max=90.0,
    )
    basket_max_approach_deg: float = param(
        40.0,
        "grasping in the basket: only grasps approaching within this of straight down are tried (deg), ours: "
        "the walls are 0.195 m high around objects 0.03-0.3 m across",
        min=0.0,
        max=90.0,
    )
    basket_opening_margin: float = param(
        0.025,
        "grasping in the basket: the hand opens to the grasp's width and this (m), and SelectGrasp checks it "
        "so, ours: fully open, a finger met the deck; opened 1 cm wider than a bag's knot, the fingers closed on film",
        min=0.0,
    )
    basket_support_fallback: bool = param(
        True,
        "grasping in the basket: when no reachable grasp has jaw support seen, rank the reachable ones without "
        "it rather than fail (the hand-eye views from above see few sides: 5 of 8 tool scenes failed so)",
    )
    rim_clearance: float = param(
        0.03,
        "grasping in the basket: the pre-grasp lies back far enough for the open fingertips to be this far "
        "over the rim (m), ours",
        min=0.0,
    )
    basket_inside_margin: float = param(
        0.025,
        "grasping in the basket: points within this of the basket walls' inner faces (m, horizontally) are "
        "the walls, not objects, ours: the hand camera's depth noise and the walls' seen rim",
        min=0.0,
        max=0.2,
    )


@dataclass(frozen=True)
class ExperimentConfig:
    """An experiment campaign (``autotrans experiment``): which tree runs each object set, how many trials, limits.

    The paper's protocol (REFERENCE.md, "The paper": Table I): bags are collected one by one, the other
    sets all at once; 5 trials per set (6 for garbage); the pile, the bin and the robot's start at
    different places of the test area each trial (Fig. 9). The place rules below are ours.
    """

    sets: tuple[str, ...] = param(
        ("bags", "garbage", "tools", "fruits"), "object sets of a campaign, in order (the paper's four, Table I)"
    )
    trials: int = param(5, "trials per object set (the paper's Table I: 5 per set, 6 for garbage)", min=1)
    tree_bags: str = param(
        "CollectOneByOne", "tree that collects the bags (the paper: one by one, a bag fills the basket)"
    )
    tree_garbage: str = param("CollectAll", "tree that collects the garbage (the paper: collect all)")
    tree_tools: str = param("CollectAll", "tree that collects the tools (the paper: collect all)")
    tree_fruits: str = param("CollectAll", "tree that collects the fruits (the paper: collect all)")
    trial_budget_s: float = param(
        1800.0,
        "wall-clock seconds one trial may take before its process is stopped and the trial recorded as over "
        "budget, ours: issue 10's target (5 trials of each of 4 sets in 30 minutes) is 90 s a trial; 20x that",
        min=0.1,
    )
    place_tries: int = param(
        2000, "random places drawn per trial before the campaign gives up finding free ones (ours)", min=1
    )
    place_margin: float = param(
        0.5,
        "extra free space (m) kept around the pile, the bin and the robot's footprint beyond what the world's own "
        "checks ask, ours: room for the readjust manoeuvre and the localisation error",
        min=0.0,
    )
    min_pick_drop_distance: float = param(
        8.0, "the pick and drop points lie at least this far apart (m), ours: the paper's Fig. 9 spreads them", min=0.0
    )
    max_pick_drop_distance: float = param(
        40.0, "the pick and drop points lie at most this far apart (m), ours: the paper's test area's size", min=0.0
    )
    min_start_distance: float = param(
        3.0,
        "the robot starts at least this far (m) from the pile's and the bin's free circles, ours: it drives to both",
        min=0.0,
    )


@dataclass(frozen=True)
class DropCarryConfig:
    """How DropAt carries a held object over its container, and how the bin is seen half hidden (issue 9); ours.

    A straight joint motion between two tool-down configurations tilted the hand by up to 90 degrees halfway
    (the wrist joints unwind on the way): an orange and a bag held by its knot fell out sideways. The carry is
    a hand path instead: around the arm's base joint axis, the hand tool down all along.
    """

    ramp_fraction: float = param(
        0.3,
        "the hand reaches the release pose's distance from the arm's axis, height and tool-down heading within "
        "this fraction of the turn about the base joint (1), ours: it rises and pulls in while leaving the pile, "
        "then swings level",
        min=0.01,
        max=1.0,
    )
    arc_step_deg: float = param(
        10.0,
        "the carrying arc's waypoints are this far apart about the base joint's axis (deg), ours: its chords then "
        "stray under 4 mm from the arc at the arm's 1 m reach",
        min=0.5,
        max=90.0,
    )
    max_tries: int = param(
        6,
        "when every joint motion to a release tips the tool, hand paths are tried to at most this many release "
        "places (1), ours: each costs up to three straight-move plans of 2-3 m",
        min=1,
    )
    moved_distance: float = param(
        0.02,
        "a point of the held object's cluster counts as lifted when the same cameras' view after the lift has no "
        "point within this (m), ours: two of the clouds' 1 cm voxels",
        min=0.001,
    )
    min_moved_fraction: float = param(
        0.2,
        "the lifted points stand for the held object only when they are at least this share of its cluster (1), "
        "ours: fewer, and the view after the lift missed it (the arm in the way)",
        min=0.0,
        max=1.0,
    )
    bin_wall_inset: float = param(
        0.02,
        "the bin's walls are taken this thick inside the outline the fixed cameras see (m), for its inner opening; "
        "ours: a street bin's 2 cm (scene.bin_wall)",
        min=0.0,
    )
    max_tilt_deg: float = param(
        30.0,
        "a carrying motion may tilt the tool axis this far from straight down (deg), ours: as carry_tilt_deg; when "
        "no hand path is found, the joint motion to the release pose is checked against it",
        min=0.0,
        max=90.0,
    )


@dataclass(frozen=True)
class NormalScalesConfig:
    """Grasp detection's normals on thin parts: a finer scale where GPD's 3 cm one bends (issue 9, tools; ours).

    GPD's 3 cm normal radius spans the whole seen half of a 28-32 mm tool handle, so the normals at its
    sides lean toward the camera and no jaw contact looks viable (1 of 6 reachable grasps had jaw support
    seen on a floor of tools). Each normal is also estimated at ``fine_radius``; where the two differ by
    more than ``bend_deg`` the surface curves within GPD's neighbourhood and the fine one is kept (where
    ``fine_min_points`` make a surface), elsewhere GPD's (less depth noise on broad faces).
    """

    fine_radius: float = param(
        0.015,
        "radius of the finer normal estimate (m), ours: about a tool handle's radius (14-16 mm); 0 = GPD's radius only",
        min=0.0,
    )
    bend_deg: float = param(
        25.0,
        "the fine normal replaces GPD's where they differ by more than this (deg), ours: above the fine "
        "estimate's depth-noise scatter on a flat face",
        min=0.0,
        max=90.0,
    )
    fine_min_points: int = param(
        10,
        "the fine normal is used only where at least this many points lie within fine_radius, ours: a seen "
        "surface holds ~70 at 3 mm voxels, a line of points (a wire, a depth-hole's rim) 3, whose PCA normal is "
        "any direction across it",
        min=3,
    )


@dataclass(frozen=True)
class SlenderObjectConfig:
    """Which clusters the selection's long-object rule holds near their centroid besides the long ones (ours).

    A tool in the basket is cut off at its walls: its cluster is 0.41-0.61 m long, under the rule's
    ``selection.long_object_length`` (0.7 m, above a bag), so the rule never applied there and a shovel was held
    0.2 m from its centroid (issue 9, tools). Such a cluster is slender, a bag is not: the extent along its main
    axis is many times the extent along its least one (the thickness, whatever the tilt across a rim).
    """

    min_length: float = param(
        0.3,
        "a slender cluster at least this long (m) is held near its centroid, ours: three and a half openings of "
        "the hand; a bottle (0.21 m) is not",
        min=0.0,
    )
    length_to_thickness: float = param(
        5.0,
        "slender: main-axis extent at least this many times the least principal extent, ours: tool clusters in "
        "the basket measure 5.7-20, bags 2-2.5; 0 = no slender rule",
        min=0.0,
    )


@dataclass(frozen=True)
class RecheckConfig:
    """The look before the approach (issue 9, session 5): is the object still at the grasp? Ours.

    See ``autotrans.skills.grasping.recheck``. ExecuteGrasp captures ``cameras`` at the pre-grasp and tests
    the grasp's region of the registered cloud for seen-free space in them and in the registration's later
    views; when the object has left, it fails with OBJECT_MOVED before any attempt begins.
    """

    look: bool = param(True, "look before the approach (False: approach on the registered cloud alone)")
    cameras: tuple[str, ...] = param(
        ("left", "right", "hand"),
        "the cameras captured at the pre-grasp, ours: the fixed cameras see the pile (the arm hides part of it, "
        "which then counts as unknown), the hand camera sees the floor beyond its 0.45 m Min-Z",
    )
    margin: float = param(
        0.03,
        "a later view sees a point free when its surface lies this much farther along the ray (m), ours: three "
        "times the realistic profile's 1 cm depth noise at 1.5 m, so a still object is not taken for gone",
        min=0.0,
    )
    region_margin: float = param(
        0.01, "the closing region is the grasp's width and this across (m), ours: a few voxels", min=0.0
    )
    support_margin: float = param(
        0.01,
        "only points at least this far above the support count (m), ours: the floor's depth noise; the floor "
        "seen through an object's old place must lie farther than margin behind it",
        min=0.0,
    )
    least_points: int = param(
        15, "fewer region points than this are not judged, ours: a few voxels of a clear bottle", min=1
    )
    tested_points: int = param(
        400, "region points tested at most (evenly thinned), ours: the share is what counts", min=1
    )
    max_free_share: float = param(
        0.7,
        "the object has moved when at least this share of the region's points is seen free, ours: objects that "
        "left showed 88-100 %, a bag's thin knot standing still 51 % (tests/sim/test_pick_place.py)",
        min=0.0,
        max=1.0,
    )


@dataclass(frozen=True)
class HandFitConfig:
    """How the open hand fits its object (issue 9, session 5), ours: centred, around a section it fits, pads parallel.

    The 2F-85's 85 mm leave 1-1.5 cm a side around a 6.6 cm can or a 7-9 cm paper cup, and GPD's candidates
    lie up to a centimetre off the object's middle. See ``autotrans.skills.grasping.centring`` and SelectGrasp.
    """

    centre: bool = param(
        False,
        "centre each grasp on its object's section before the feasibility checks (measured on: garbage floor 7/8; "
        "off by default: with it a can of tests/sim/test_pick_place.py was dropped beside the basket)",
    )
    end_share: float = param(
        0.02,
        "the section's ends are these quantiles of its points across the closing axis, ours: depth noise",
        min=0.0,
        max=0.49,
    )
    min_clearance: float = param(
        0.004, "only sections that fit the open hand with this much room a side are centred (m), ours", min=0.0
    )
    max_shift: float = param(0.02, "a grasp moves at most this far (m), ours: a quarter of the opening", min=0.0)
    cluster_points: int = param(20, "clusters with fewer points are left alone, ours", min=1)
    prefer_fit: bool = param(
        False,
        "SelectGrasp tries first the grasps whose object section fits the open hand (one wider is gripped along a "
        "chord, whose contact normals leave the closing line by more than the friction angle); off, measured: "
        "without centring it chose grasps at a can's tapered top (tests/sim/test_pick_place.py), garbage from the "
        "basket 2/8 on, 5/8 off (bench_grasp_success.py --scenes 8, floor 6/8 both)",
    )
    parallel_tilt_deg: float = param(
        5.0,
        "and of those first the ones whose closing axis lies within this of horizontal (deg), ours: a fingertip "
        "6 cm down a vertical wall drifts 6 cm x tan(tilt) sideways, under the 1 cm room a side around a can "
        "(a 8 deg tilt pressed a standing can's lid edge and popped it out)",
        min=0.0,
        max=90.0,
    )


@dataclass(frozen=True)
class ContactEscapeConfig:
    """Leaving a contact the closed hand was left in (issue 10, session 6), ours.

    See ``autotrans.skills.grasping.contact_escape``: a motion whose start is in collision (a finger a few
    millimetres into the basket's wall after the squeeze) starts with a small unchecked shift of the hand to
    the nearest free configuration, as MoveIt's FixStartStateCollision adapter samples a free start nearby.
    """

    distances: tuple[float, ...] = param(
        (0.005, 0.01, 0.02, 0.03),
        "hand shifts tried (m), shortest first, ours: the simulated contact and the arm's give under a 100 N "
        "squeeze overlap bodies by millimetres; 3 cm at most is a move of the held object, not a sweep",
        min=0.0,
        max=0.1,
    )
    max_joint_change: float = param(
        0.2, "the shift turns no joint more than this (rad), ours: a few centimetres at the hand", min=0.0
    )


@dataclass(frozen=True)
class RestConfig:
    """Bodies at rest put to sleep (issue 10, session 6: a run's wall time), ours.

    A pile object lying still costs a physics step as much as a moving one (its contacts are solved every
    step). With sleeping on, Bullet stops simulating an object once its squared speed (linear plus angular)
    has stayed under ``sleep_threshold`` for Bullet's 2 s, and wakes it when an awake body touches it (a
    finger, a dropped object, the basket). The wind does not touch sleeping bodies in Bullet, so
    ``autotrans.sim.disturbances.Wind`` wakes a sleeping object itself when its force there exceeds what the
    object withstood in the same pose from the same direction. The robot never sleeps.
    """

    sleeping: bool = param(True, "put pile objects at rest to sleep (off: every object simulated every step)")
    sleep_threshold: float = param(
        1.0e-4,
        "an object may sleep while its squared linear plus angular speed stays below this ((m/s)^2 + (rad/s)^2), "
        "ours: 1 cm/s; Bullet's multibody default 0.05 (22 cm/s) would stop a sliding cup",
        min=0.0,
        max=1.0,
    )
    pose_tolerance: float = param(
        0.001,
        "an object that moved more than this from where it began to rest starts its record of the winds it "
        "withstood anew (m), ours",
        min=0.0,
    )
    angle_tolerance: float = param(0.01, "the same for its turn (rad), ours", min=0.0)
    direction_bin_deg: float = param(
        5.0,
        "the wind directions an object's record tells apart (deg), ours: a force from within the same bin "
        "pushes the same way to within 1 % of it (1 - cos 5 deg < 0.4 %, sin 5 deg = 9 % sideways)",
        min=0.1,
        max=360.0,
    )


@dataclass(frozen=True)
class GoalApproachConfig:
    """How a goal beside an obstacle is approached (autotrans.skills.navigation.approach), ours.

    The base (1.52 x 1.38 m, circumscribed radius 1.03 m) works 1.35 m from the pile's or the bin's centre
    (``robot.camera_target``): there it cannot turn in place without sweeping a corner into what it works at,
    so it must arrive already facing it. As Nav2's docking server (opennav_docking: navigate to a staging pose,
    then a straight approach), the plan goes to a staging pose behind the goal along its heading, where the
    turn is clear, and ends with the straight drive in. A goal whose footprint overlaps an obstacle seen now
    is moved back along its heading to the nearest clear pose (as the trial chooses the work poses,
    ``scene.start_backoff_step``); a goal with neither a turn nor a staged approach (wedged between the bin and
    a wall) turns about the point it faces to the nearest heading that has one.
    """

    enabled: bool = param(True, "plan a staged, straight approach to a goal the base cannot turn at; ours")
    staging_step: float = param(
        0.25, "the staging pose is tried this far behind the goal, then in such steps (m); ours", min=0.01
    )
    max_staging_distance: float = param(
        2.5,
        "farthest the staging pose lies behind the goal (m); ours: a turn clear of a pile of 0.8 m radius "
        "needs 1.0 + 0.8 m from its centre, 0.5 m behind a goal 1.35 m from it, with room to spare",
        min=0.0,
    )
    turn_check_step: float = param(
        0.05, "heading step of the in-place turn checks at the goal and the staging pose (rad); ours", min=1e-3
    )
    footprint_padding: float = param(
        0.14,
        "the footprint is grown by this for the approach's checks (m); ours: the local planner's footprint test "
        "is conservative by up to half its footprint_cover_spacing plus half a cell's diagonal (0.1 + 0.035 m), "
        "so a turn the approach finds clear is one the local planner allows",
        min=0.0,
    )
    facing_distance: float = param(
        1.35,
        "a goal faces a point this far ahead (m; robot.camera_target, where the robot works at the pile or bin): "
        "when neither a turn nor a staged approach works at the goal's heading, the goal turns about that point "
        "to the nearest heading where one does",
        min=0.0,
    )
    facing_turn_step_deg: float = param(
        10.0, "heading step of the turn about the faced point (deg); ours", min=0.1, max=180.0
    )
    max_facing_turn_deg: float = param(
        120.0,
        "largest turn of the goal about the faced point (deg); ours: 0 keeps the goal's heading",
        min=0.0,
        max=180.0,
    )
    goal_backoff_step: float = param(
        0.05,
        "a goal whose footprint overlaps an obstacle moves back along its heading in these steps (m); ours",
        min=0.005,
    )
    max_goal_backoff: float = param(
        0.6,
        "farthest a goal is moved back (m); ours: the base readjust may drive 1.0 m forward to make it up",
        min=0.0,
    )


@dataclass(frozen=True)
class NavigationRecoveryConfig:
    """Bounds on move_base's replanning and a back-up recovery (autotrans.skills.navigation.executive).

    move_base replans at every controller failure and starts its recoveries only after ``controller_patience``
    without a valid command; a robot whose failed cycles alternate with valid ones (in and out of the goal
    tolerance) replans for ever (the session-5 campaign: 606 plans in 286 s). Nav2 bounds the same loop with
    its replanning rate and the recoveries' retry count. Nav2's default recovery tree also backs up (BackUp,
    0.30 m at 0.05 m/s in nav2_bt_navigator's navigate_to_pose_w_replanning_and_recovery.xml), which frees a
    base whose corners would sweep into a pile it worked at when it turns.
    """

    max_controller_replans: int = param(
        5,
        "controller failures replanned within move_base.controller_patience_s before the recoveries start; ours",
        min=1,
    )
    back_up: bool = param(True, "a back-up recovery follows the first rotation (Nav2's BackUp)")
    backup_distance: float = param(0.30, "how far the back-up recovery drives back (m), Nav2's BackUp", min=0.0)
    backup_speed: float = param(0.05, "the back-up recovery's speed (m/s), Nav2's BackUp", min=0.001)
    backup_timeout_s: float = param(
        15.0,
        "simulated seconds after which the back-up stops however far it got (s), ours: twice its drive",
        min=0.0,
    )


@dataclass(frozen=True)
class DropReleaseConfig:
    """Long objects into the bin upright, and the bin's rim where the fixed cameras cannot see it (issue 9); ours.

    A rake (1.5 m), hoe (1.4 m) or shovel (1.05 m) laid flat over the 0.56 m opening comes to rest across the
    rim, or tips out over it (the paper names long objects falling out of the bin). Hanging straight down over
    the opening's middle, it passes through the opening whatever its length and leans inside. Seen in the
    basket by the hand-eye camera, a tool is seen short (its ends stick out of the views), so the length that
    sends an object upright is a lower bound on tools, above the garbage and fruit seen.
    """

    upright_min_length: float = param(
        0.40,
        "a held object seen at least this long (m) is released into the bin hanging upright, ours: tools were seen "
        "0.47-1.41 m long, bottles 0.30 m, fruits 0.21 m (two touching)",
        min=0.0,
    )
    carry_height: float = param(
        1.60,
        "an upright object is carried over the bin with the hand base at least this high (m), ours: room under the "
        "hand for the part of a tool the cameras did not see, within the arm's reach over the bin",
        min=0.0,
    )
    rim_at_least_default: bool = param(
        True,
        "the bin's rim is taken at least at the default drop pose's height less drop_point.bin_clearance (0.9 m), "
        "ours: the 0.95 m fixed cameras' view ends 0.64-0.72 m up on a 0.9 m bin, so its seen top is not its rim",
    )


@dataclass(frozen=True)
class BaseGrazeConfig:
    """When the simulated base may move on along a body it has stopped beside (autotrans.sim.base).

    The base stops before it comes within ``sim.base_stop_margin`` of anything. Beside a body at that margin, a
    motion along the body's surface has a closing speed of zero, but Bullet's closest-point normal jitters by a
    few degrees between steps, so half the steps look like closing and the base backs 1 cm in 15 s (the
    campaign's garbage-000: a bottle lying along the chassis side). Ours.
    """

    max_angle_deg: float = param(
        5.0,
        "a motion within this angle of the body's surface at its closest point grazes it and is not refused "
        "(deg); ours: above the normal's jitter, far below a corner turning into the body",
        min=0.0,
        max=90.0,
    )
    floor_fraction: float = param(
        0.5,
        "a graze may bring the base down to this fraction of the stop margin, never nearer; ours",
        min=0.0,
        max=1.0,
    )


@dataclass(frozen=True)
class ReachConfig:
    """Grasps the arm can reach (issues 9 and 10, session 7): out of the support, in the workspace before the top K.

    The detector searches the object clusters with the support removed, so nothing stops its fingers at the
    floor, and it keeps the best K of all candidates wherever they lie: a tool lying half beyond the arm's
    reach had 26 of its 50 grasps without an IK solution and 19 with the fingertips in the floor (campaign s6,
    tools-001, 17 SelectGrasp failures in a row). GPD limits its grasps to a workspace before keeping the
    best (``workspace_grasps``), and its fingers stop at the floor's points.
    """

    clear_support: bool = param(
        True,
        "a grasp whose open fingertips reach within grip.support_clearance of the support is backed off along "
        "its approach until they do not (skills/grasping/execution.py, clear_of_support)",
    )
    min_bite_points: int = param(
        1,
        "a backed-off grasp is kept only when its closing region still holds this many of its object's points, "
        "GPD's validity rule (at least one point between the fingers)",
        min=1,
    )
    reachable_before_top_k: bool = param(
        True,
        "DetectGrasps keeps only candidates with an IK solution at the grasp and its pre-grasp on one branch "
        "before choosing the best K (GPD's workspace filter, with the arm's own reach)",
    )


@dataclass(frozen=True)
class LowObstacleConfig:
    """Obstacles below the lidar's plane near the base, and a base that does not move when driven.

    A pile object lying on the floor is lower than the lidar (0.40 m up); only the fixed cameras see it, and
    only in front. ROS robots give a depth camera its own obstacle (voxel) layer beside the laser's, so the
    laser's rays, which pass over it, do not clear it. A base held by something no sensor sees (commanded,
    but its odometry does not move) is stalled; move_base would wait out its oscillation timeout.
    Sources: costmap_2d's layered costmap (one obstacle layer per sensor); Nav2's progress checker for the
    stall idea; the thresholds are ours.
    """

    camera_obstacle_layer: bool = param(
        True,
        "the fixed cameras mark and clear an obstacle layer of their own, which the lidar's rays do not clear "
        "(ROS: a depth camera's layer beside the laser's); false: one layer shared with the lidar",
    )
    stall_timeout_s: float = param(
        3.0,
        "a base commanded to move whose odometry shows no motion for this long is stalled: the controller "
        "fails at once (recoveries follow) instead of waiting out the oscillation timeout (s); 0 = off; ours",
        min=0.0,
    )
    stall_command_linear: float = param(
        0.03, "commands faster than this forward speed (m/s) count as asking the base to move; ours", min=0.0
    )
    stall_command_angular: float = param(
        0.05, "commands faster than this turn rate (rad/s) count as asking the base to move; ours", min=0.0
    )
    stall_fraction: float = param(
        0.1,
        "the base is not moving while its measured speed and turn rate are both below this fraction of the "
        "command's; ours",
        min=0.0,
        max=1.0,
    )


@dataclass(frozen=True)
class ArmRecoveryConfig:
    """What MoveArm does when the arm stops short of its goal (blocked by contact), ours.

    A real arm pressed against something (a held long tool against its own links, a bag caught on the basket)
    stops short again on every identical retry. MoveArm frees it once (opens the gripper, so that a held or
    pinched object is let go; rises straight up, out of the contact) and tries the move again from the joints
    it actually has; when that stops short too, the arm counts as blocked (ARM_BLOCKED) and the trees stop
    retrying (``ArmFree``) instead of repeating the move until the run's budget ends.
    """

    free_and_retry: bool = param(True, "free a blocked arm once and try the move again before it fails; ours")
    open_gripper: bool = param(
        True, "the recovery opens the gripper first: whatever it holds or pinches is let go; ours"
    )
    rise_height: float = param(
        0.1,
        "how far the hand rises straight up (m), as far as the scene allows, before the move is tried again; "
        "ours: clears a contact under the hand or a link resting on an object",
        min=0.0,
        max=0.5,
    )


@dataclass(frozen=True)
class ScoreFloorConfig:
    """Floors under the detection score of the grasp SelectGrasp chooses (issue 9, session 8); ours.

    The preferences (jaw support, object fit, level closing) each keep the best grasps they can find, so a tier of
    weak grasps could win over a strong grasp elsewhere. In campaign s7 (attempt classes against the chosen grasp's
    score; /work/diag/s8/grasp/NOTES.md) the chosen grasps held their object: garbage 41 of 47 scoring 0.7 or more,
    17 of 30 at 0.5-0.7, 16 of 60 under 0.5; tools 13 of 13, 3 of 15, 5 of 13; bags 13 of 15 at 0.5 or more, 8 of
    101 under. Within each tier of the hand-fit preference, the grasps at or above the highest floor are ordered
    first (the selection's preferences among them), then those above the next, and only when none is left the
    weaker ones, as before. From the floor, grasps under ``least_floor`` are not tried at all.
    """

    floors: tuple[float, ...] = param(
        (0.7, 0.5),
        "detection-score floors, tried highest first: the grasps scoring at least one are preferred to every "
        "weaker grasp whatever their other preferences; () = off (the preferences alone, as in session 7), ours "
        "from campaign s7 (see the class docstring)",
        min=0.0,
        max=1.0,
    )
    least_floor: float = param(
        0.2,
        "a grasp from the floor scoring under this is refused, as one without jaw support is (SelectGrasp fails "
        "NO_SUPPORTED when none is left), as GPD drops candidates under its classifier's min_score_diff; ours: in "
        "campaign s7 such grasps held 2 of 77 bags and 1 of 7 tools",
        min=0.0,
        max=1.0,
    )
    least_basket: float = param(
        0.0,
        "the same in the basket, ours: the hand-eye views show few sides, and low-scored grasps held there "
        "(garbage 7 of 7 and fruits 8 of 8 under 0.5 in campaign s7)",
        min=0.0,
        max=1.0,
    )
    within_tiers: bool = param(
        True,
        "apply the floors within each tier of the hand-fit preference (hand_fit.prefer_fit: level pads on an "
        "object fitting the open hand first, which a score does not see: a standing can's lid edge pressed by "
        "pads tilted 8 deg popped it out) rather than above the tiers; ours",
    )


@dataclass(frozen=True)
class DropSpillConfig:
    """Keeping dropped objects in the basket and the bin (session 8, "spill"); ours.

    The upright bin release (``drop_release``) is for long, thin tools: a full trash bag is seen 0.55 x 0.45 m
    across but 0.20-0.22 m thick, the tools 0.05-0.12 m (campaign s7's drop points); hung upright a bag is
    carried 1.6 m high and swung into the bin by its knot, and one fell out of it.
    """

    upright_max_thickness: float = param(
        0.16,
        "a held object is hung upright into the bin only when its smallest seen extent is at most this (m), ours: "
        "between the tools' 0.05-0.12 m and the bags' 0.20-0.22 m in campaign s7",
        min=0.0,
    )


@dataclass(frozen=True)
class BasePushConfig:
    """Light loose bodies the simulated base pushes aside instead of stopping for (autotrans.sim.base); ours.

    A 280 kg base on its tyres (friction about 0.8) drives with some 2 kN of traction; sliding a 3 kg bag on
    the floor takes under 30 N. The sim base stops before touching any body, so a 15 g cup at its bumper held
    it for good (the session-7 campaign's drop legs from the pile: garbage-003 and tools-002 stalled). Bodies
    this light are left to the contact solver: the chassis shoves them as a real base does.
    """

    max_mass_kg: float = param(
        5.0,
        "a loose (dynamic) body of at most this mass does not stop the chassis: it is pushed by contact (kg); ours: "
        "the heaviest pile object is a 3 kg bag, under 2 % of the base's 280 kg",
        min=0.0,
    )


@dataclass(frozen=True)
class NavigationEscapeConfig:
    """A way out for a robot whose start the low obstacles around it cut off (autotrans.skills.navigation); ours.

    The cameras mark the pile's objects around a robot working at the pile; with the basket full their marks
    enclose its start, so no plan leaves (the session-7 campaign's garbage-002 and -004: NO_PLAN with 0 plans).
    Nav2's ClearCostmapAroundRobot forgets the marks within a reset distance of the robot; here the marks of the
    cameras' layer (obstacles below the lidar's plane: light objects a 280 kg base pushes aside) within
    ``radius`` of the start are ignored for the rest of that goal when no plan leaves otherwise. What the lidar
    sees and the static map always count.
    """

    pass_through: bool = param(
        True, "plan through the low obstacles around an enclosed start; false: NO_PLAN as before"
    )
    last_resort: bool = param(
        False,
        "also open the zone when move_base's recoveries are spent near the goal's start; ours: off, in its one trial "
        "(s8 re-run of tools-004) it hid the marks of a kerb, which only the cameras see and the prior map lacks, "
        "and the base turned into it",
    )
    radius: float = param(
        2.0,
        "the cameras' marks within this distance of the enclosed start are ignored for the goal (m); ours: the "
        "robot's circumscribed radius (1.03 m) and the 1 m its cameras see ahead of the bumper",
        min=0.0,
    )


@dataclass(frozen=True)
class FlatObjectConfig:
    """Crushed garbage lying flat on the floor, 2-4 cm high (session 9, "crushed"); ours.

    GPD turns the hand about the axes its ``hand_axes`` lists (0 normal, 1 binormal, 2 curvature axis); its
    default is the curvature axis alone. On a flat top every normal is the same, so the curvature axis is any
    horizontal direction the depth noise picks, and the one hand pointing straight down closes along it: rarely
    across the object's narrow width. Turning about the normal as well tries straight-down hands closing every
    180 / ``normal_turns`` degrees (off by default: levelling does the job). On a low object a hand whose
    closing axis is tilted keeps one finger high once its lowest fingertip is held over the floor, so the
    near-vertical grasps are levelled and tried first there (``autotrans.skills.grasping.low_objects``).
    """

    normal_turns: int = param(
        0,
        "hand turns about each seed's normal over the half turn (GPD's hand_axes 0, its num_orientations 8; the "
        "zero turn is the curvature axis' own); 0 = the curvature axis alone (GPD's default); ours: 8 held 15 of 16 "
        "crushed objects alone on the floor against 14 of 16 with the levelling alone, but lost 2 of 8 "
        "bench_grasp_success garbage/floor scenes (other top-50 grasps) and added 0.7-1 s per detection",
        min=0,
    )
    normal_max_tilt_deg: float = param(
        30.0,
        "the turns about the normal are tried only at seeds whose normal lies within this of straight up (deg), "
        "ours: flat tops; everywhere they made the detection 2.5 times slower (1.7 -> 4.4 s on the garbage pile)",
        min=0.0,
        max=180.0,
    )
    prefer_low_pads: bool = param(
        True,
        "on a low object SelectGrasp tries first the grasps whose both fingertips reach low; ours",
    )
    max_height: float = param(
        0.06,
        "an object whose seen top is at most this over the support is low (m), ours: the 2F-85's 37.5 mm pads "
        "over the 12 mm support clearance cover four fifths of it (a crushed cup's rim is 4.8 cm high)",
        min=0.0,
    )
    top_share: float = param(
        0.02, "the highest share of an object's points set aside as depth noise for its height, ours", min=0.0, max=0.5
    )
    tip_clearance: float = param(
        0.005,
        "a levelled grasp's fingertips end this far over the support (m), ours: a crushed can's widest section is "
        "1.3-1.6 cm up; with the pads' lower edge at grip.support_clearance (12 mm) the squeeze rolled it out of "
        "the hand 3 times in 8 (focused scene), at 4-5 mm it held (the straight-down hand has no corner lower "
        "than its tips, and the floor under a base standing on it is where the robot's geometry puts it)",
        min=0.0,
    )
    level_max_tilt_deg: float = param(
        30.0,
        "a grasp on a low object is levelled when it approaches within this of straight down and closes within it of "
        "level (deg), ours: the detector's near-vertical hands on crushed garbage leaned 2-25 deg (session 8 dumps)",
        min=0.0,
        max=90.0,
    )
    room_a_side: float = param(
        0.0015,
        "a levelled grasp fits when its object's section leaves this much room a side in the open hand (m), ours: a "
        "crushed can is 8.0 cm across in the 8.5 cm hand, and a finger landing on its rounded edge slides down it",
        min=0.0,
    )
    max_slide: float = param(
        0.08,
        "and slid at most this far along its hand axis toward the object's centroid (m), ours: half a crushed "
        "bottle's 18 cm (at a can's end its 2.7 cm bevel let the pads close past it)",
        min=0.0,
    )
    max_centring: float = param(
        0.03, "a levelled grasp is moved at most this far across to centre its object (m), ours", min=0.0
    )
    support_unseen: bool = param(
        True,
        "rank the suited levelled grasps without the jaw support the detector saw (a 2-4 cm body's sides are "
        "rarely seen, as in the basket: grip.basket_support_fallback) when none of them has it; ours",
    )
    in_basket: bool = param(
        True,
        "turn hands about the normal (when normal_turns > 0) and level the grasps on low objects in the basket as "
        "well as on the floor; ours: levelling alone held a crushed can, cup or bottle lying in the basket 8 times "
        "in 8 (4 objects, 2 places; without it 0 in 8) and kept bench_grasp_success garbage/basket at 8/8; the "
        "turns there had lost 2 of those 8 scenes",
    )


@dataclass(frozen=True)
class RolloutExtrasConfig:
    """Two departures of the trajectory rollout from base_local_planner (skills.navigation.local_planner); ours.

    - base_local_planner samples no forward speed below ``local_planner.min_vel_x`` (0.1 m/s), so within
      ``min_vel_x * sim_time`` (0.17 m) of the goal every trajectory runs past it; with heading scoring off, one
      that ends a cell past the goal scores worse than turning in place where the robot stands, and the robot
      turned in place 0.13 m short of a pick goal (outside the 0.10 m tolerance) until move_base's oscillation
      timeout started the recoveries (campaign s8, bags-002: 2 to 4 plans per pick goal).
    - The rollout's footprint test is conservative (up to half ``footprint_cover_spacing`` plus half a cell's
      diagonal), and costmap_2d's footprint clearing frees only the cells under the footprint itself: a robot
      that stopped a few centimetres beside a kerb only the cameras see already "touched" it at its own pose,
      so every trajectory, the escape back-up and each recovery were refused at once (s8 garbage-001: 11 plans
      in 0.4 s, CONTROLLER_FAILED with 10 objects in the basket). ``keep_start_clearance`` lets such a robot
      move but not nearer; off by default (see the field).
    """

    slow_near_goal: bool = param(
        True,
        "near the goal, sample forward speeds down to the distance to the goal over sim_time, so the shortest "
        "trajectory ends at the goal; false: ROS's floor at local_planner.min_vel_x",
    )
    keep_start_clearance: bool = param(
        False,
        "an obstacle the conservative test finds touching at the robot's own pose, outside the footprint's outline, "
        "refuses only motions that bring a circle nearer to it than it is now; ours, off: in garbage-001's wedge "
        "(kerb marks 1-7 cm beside both sides) it freed no trajectory, and it is unmeasured in trials",
    )


@dataclass(frozen=True)
class WorkTargetConfig:
    """The approach to a pick or drop goal chosen as if the cameras already saw what it faces; ours.

    A pick goal faces the pile and a drop goal the bin, ``goal_approach.facing_distance`` ahead (the trial
    gives the robot those points). The first plan is made far away, before the cameras see either; close
    to the goal they do, and move_base replanned with a staged approach (the base cannot turn in place
    beside them): campaign s8, 9 goals "blocked path". As Nav2's docking server knows the dock's pose and
    stages its approach from the first plan, the planner marks a disc of the target's radius at the faced
    point for the goal's plans; the cameras' marks of the real pile or bin then add to it.
    """

    anticipate: bool = param(True, "mark the faced target for the plans of a pick or drop goal; false: as before")
    disc_radius: float = param(
        0.30,
        "radius of the target's disc (m); ours: scene.pile_radius (0.3 m) and the default bin's half width (0.3 m), "
        "so the disc keeps clear of the footprint at the goal (its goal is not moved) yet bars the turn there",
        min=0.0,
    )


@dataclass(frozen=True)
class Config:
    """The whole configuration."""

    engine: EngineConfig = section(EngineConfig)
    run: RunConfig = section(RunConfig)
    robot: RobotConfig = section(RobotConfig)
    arm: ArmConfig = section(ArmConfig)
    gripper: GripperConfig = section(GripperConfig)
    registration: RegistrationConfig = section(RegistrationConfig)
    rank: RankConfig = section(RankConfig)
    feasibility: FeasibilityConfig = section(FeasibilityConfig)
    quality: QualityConfig = section(QualityConfig)
    sim: SimConfig = section(SimConfig)
    base: BaseConfig = section(BaseConfig)
    grasping: GraspingConfig = section(GraspingConfig)
    lidar: LidarConfig = section(LidarConfig)
    camera: CameraConfig = section(CameraConfig)
    scene: SceneConfig = section(SceneConfig)
    disturbances: DisturbanceConfig = section(DisturbanceConfig)
    global_costmap: GlobalCostmapConfig = section(GlobalCostmapConfig)
    local_costmap: LocalCostmapConfig = section(LocalCostmapConfig)
    global_planner: GlobalPlannerConfig = section(GlobalPlannerConfig)
    local_planner: LocalPlannerConfig = section(LocalPlannerConfig)
    readjust: ReadjustConfig = section(ReadjustConfig)
    amcl: AmclConfig = section(AmclConfig)
    cloud_to_scan: CloudToScanConfig = section(CloudToScanConfig)
    move_base: MoveBaseConfig = section(MoveBaseConfig)
    navigation: NavigationStackConfig = section(NavigationStackConfig)
    mapping: MappingConfig = section(MappingConfig)
    map_survey: MapSurveyConfig = section(MapSurveyConfig)
    object_friction: ObjectFrictionConfig = section(ObjectFrictionConfig)
    attempts: AttemptConfig = section(AttemptConfig)
    segmentation: SegmentationConfig = section(SegmentationConfig)
    self_filter: SelfFilterConfig = section(SelfFilterConfig)
    drop_point: DropPointConfig = section(DropPointConfig)
    hand_state: HandStateConfig = section(HandStateConfig)
    motion: MotionConfig = section(MotionConfig)
    picking: PickingConfig = section(PickingConfig)
    selection: SelectionConfig = section(SelectionConfig)
    recording: RecordingConfig = section(RecordingConfig)
    task: TaskRunConfig = section(TaskRunConfig)
    drop_placement: DropPlacementConfig = section(DropPlacementConfig)
    hand_view: HandViewConfig = section(HandViewConfig)
    grip: GripConfig = section(GripConfig)
    experiment: ExperimentConfig = section(ExperimentConfig)
    drop_carry: DropCarryConfig = section(DropCarryConfig)
    normal_scales: NormalScalesConfig = section(NormalScalesConfig)
    slender: SlenderObjectConfig = section(SlenderObjectConfig)
    recheck: RecheckConfig = section(RecheckConfig)
    hand_fit: HandFitConfig = section(HandFitConfig)
    contact_escape: ContactEscapeConfig = section(ContactEscapeConfig)
    rest: RestConfig = section(RestConfig)
    goal_approach: GoalApproachConfig = section(GoalApproachConfig)
    navigation_recovery: NavigationRecoveryConfig = section(NavigationRecoveryConfig)
    drop_release: DropReleaseConfig = section(DropReleaseConfig)
    reach: ReachConfig = section(ReachConfig)
    low_obstacles: LowObstacleConfig = section(LowObstacleConfig)
    base_graze: BaseGrazeConfig = section(BaseGrazeConfig)
    arm_recovery: ArmRecoveryConfig = section(ArmRecoveryConfig)
    score_floor: ScoreFloorConfig = section(ScoreFloorConfig)
    drop_spill: DropSpillConfig = section(DropSpillConfig)
    base_push: BasePushConfig = section(BasePushConfig)
    navigation_escape: NavigationEscapeConfig = section(NavigationEscapeConfig)
    flat_objects: FlatObjectConfig = section(FlatObjectConfig)
    rollout_extras: RolloutExtrasConfig = section(RolloutExtrasConfig)
    work_target: WorkTargetConfig = section(WorkTargetConfig)
