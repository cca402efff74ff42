"""Simulated sensors: an LMS511-like lidar (ray casting) and D415-like depth cameras (rendering).

Both follow their vendor's error model (REFERENCE.md, "Sensors"), scaled by the active
disturbance profile. Poses come from small callables so the sensors do not depend on the robot
model: ``pose_fn()`` is the sensor's 4x4 world pose, ``base_fn()`` the robot base's.

The depth cameras see everything in view, the robot's own body included, as a real camera does (the
robot's points are removed by perception's self filter, with the robot's geometry). Besides the
stereo noise they have the D415's holes on dark and transparent surfaces: a pixel on an object whose
material has a ``depth_dropout`` (:data:`autotrans.sim.objects.MATERIALS`: black bags, clear bottles)
has no depth with that probability, drawn from the camera's generator. Which body a pixel shows comes
from PyBullet's segmentation mask; that is the sensor's physics (what surface the light came from),
not perception.

Rendering: PyBullet's EGL plugin (headless OpenGL, also on Mesa's llvmpipe) is several times
faster than the TinyRenderer. Once loaded it serves every ``getCameraImage`` of its client and
only draws bodies created after it was loaded, so :func:`prepare_renderer` must run right after
``connect`` and before any body is made. Known pitfall: with the EGL plugin loaded, a
collision-only ``GEOM_PLANE`` body crashes the process; build the ground from a thin box.
"""

from __future__ import annotations

import functools
import importlib.util
import math
import os
from collections.abc import Callable

import numpy as np
import pybullet as p

from autotrans.config import CameraConfig, DisturbanceConfig, DisturbanceProfileConfig, LidarConfig, RobotConfig
from autotrans.errors import InputError
from autotrans.interfaces import LaserScan, PointCloud
from autotrans.sim import quiet_native_output
from autotrans.sim.objects import MATERIALS, OBJECT_SETS

PoseFn = Callable[[], np.ndarray]
ClockFn = Callable[[], float]

# rayTestBatch accepts at most 16 384 rays a call and has been seen to drop one at the limit (bullet3 #4215).
_MAX_RAYS_PER_CALL = 16_000
# A ray that hits the ignored body (the robot itself) is cast again from just past the hit.
_RECAST_STEP = 1e-3
_MAX_RECASTS = 4

# Client id -> renderer chosen for it ("egl" or "tiny"); set by prepare_renderer.
_RENDERERS: dict[int, str] = {}

# OpenCV optical frame (x right, y down, z forward) -> OpenGL camera frame (x right, y up, z backward).
_CV_TO_GL = np.diag([1.0, -1.0, -1.0, 1.0])


def prepare_renderer(
    client: int, choice: str = "auto", pixels: int | None = None, egl_min_pixels: int = 230_400
) -> str:
    """Choose the renderer of a fresh client; call it before creating any body.

    Args:
        client: the PyBullet client id.
        choice: "egl", "tiny", or "auto": EGL when its plugin loads and the cameras' images have at least
            ``egl_min_pixels`` pixels, else the TinyRenderer. (On Mesa's llvmpipe an EGL frame costs about
            25 ms whatever its size, while the TinyRenderer's cost grows with the pixels, so below about
            640 x 360 the TinyRenderer is the faster one; benchmarks/bench_sensors.py measures both.)
        pixels: pixels of the cameras' images; None counts as large (EGL when it loads).
        egl_min_pixels: the image size from which "auto" prefers EGL.

    Returns:
        "egl" or "tiny", the renderer the client's cameras will use.

    Raises:
        InputError: when "egl" is asked for and the plugin does not load.
    """
    if choice not in ("auto", "egl", "tiny"):
        raise InputError(f"camera.renderer = {choice!r} is not one of 'auto', 'egl', 'tiny'")
    chosen = "tiny"
    small = pixels is not None and pixels < egl_min_pixels
    if choice == "egl" or (choice == "auto" and not small):
        spec = importlib.util.find_spec("eglRenderer")
        plugin = -1
        if spec is not None and spec.origin is not None:
            with quiet_native_output():
                plugin = p.loadPlugin(spec.origin, "_eglRendererPlugin", physicsClientId=client)
                if plugin >= 0:  # the first image opens the GL context, which prints driver banners
                    p.getCameraImage(1, 1, renderer=p.ER_BULLET_HARDWARE_OPENGL, physicsClientId=client)
        if plugin >= 0:
            chosen = "egl"
        elif choice == "egl":
            raise InputError(
                "camera.renderer = 'egl': PyBullet's EGL plugin did not load (no libEGL/Mesa?); "
                "set camera.renderer to 'auto' or 'tiny'"
            )
    _RENDERERS[client] = chosen
    return chosen


def forget_renderer(client: int) -> None:
    """Drop the renderer choice of a client that is being disconnected (PyBullet reuses client ids)."""
    _RENDERERS.pop(client, None)


def renderer_of(client: int) -> str:
    """The renderer :func:`prepare_renderer` chose for ``client`` ("tiny" when it was never called)."""
    return _RENDERERS.get(client, "tiny")


def look_at(position: np.ndarray, target: np.ndarray, up: np.ndarray | None = None) -> np.ndarray:
    """The 4x4 pose of an optical frame (x right, y down, z forward) at ``position`` looking at ``target``.

    Args:
        position: (3,) camera position.
        target: (3,) point the optical axis passes through.
        up: (3,) direction that should appear up in the image; world z by default.
    """
    position = np.asarray(position, dtype=float)
    forward = np.asarray(target, dtype=float) - position
    forward /= np.linalg.norm(forward)
    up_vec = np.array([0.0, 0.0, 1.0]) if up is None else np.asarray(up, dtype=float)
    right = np.cross(forward, up_vec)
    if np.linalg.norm(right) < 1e-9:  # looking straight along `up`: any right vector will do
        right = np.cross(forward, np.array([1.0, 0.0, 0.0]))
    right /= np.linalg.norm(right)
    down = np.cross(forward, right)
    pose = np.eye(4)
    pose[:3, 0], pose[:3, 1], pose[:3, 2], pose[:3, 3] = right, down, forward, position
    return pose


def _default_profile() -> DisturbanceProfileConfig:
    return DisturbanceConfig().active()


class SimLidar:
    """An LMS511-like planar lidar: beams fanned about the sensor's x axis in its x-y plane.

    The vendor's systematic error is one bias per sensor, drawn from ``rng`` when it is made; the
    statistical error is fresh noise on every beam of every scan.

    Args:
        client: PyBullet client id.
        pose_fn: returns the lidar's 4x4 world pose (x forward, z up).
        config: beam layout, range and the vendor's error figures.
        rng: noise source (one per sensor, from the world's seeded generators).
        ignore_body: a body the beams pass through (the robot's own).
        profile: disturbance profile deciding whether bias and noise apply; the default config's when None.
        clock: simulated time for the scan's stamp.
    """

    def __init__(
        self,
        client: int,
        pose_fn: PoseFn,
        config: LidarConfig,
        rng: np.random.Generator,
        ignore_body: int | None = None,
        profile: DisturbanceProfileConfig | None = None,
        clock: ClockFn | None = None,
    ):
        self.client = client
        self.pose_fn = pose_fn
        self.config = config
        self.rng = rng
        self.ignore_body = ignore_body
        self.profile = profile if profile is not None else _default_profile()
        self.clock = clock
        fov = math.radians(config.fov_deg)
        self.angle_min = -fov / 2.0
        self.angle_increment = fov / (config.beams - 1)
        angles = self.angle_min + self.angle_increment * np.arange(config.beams)
        self._directions = np.stack([np.cos(angles), np.sin(angles), np.zeros_like(angles)], axis=1)
        # The systematic error belongs to the unit (its calibration), not to one scan: drawn once, and drawn
        # whatever the profile says so the noise stream that follows does not depend on the profile.
        self.bias = config.bias_max * float(rng.uniform(-1.0, 1.0))
        """This sensor's systematic range error (m), added to every scan when the profile asks for it."""

    def _cast(self, starts: np.ndarray, ends: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Hit body ids, fractions and positions of a batch of rays of any size."""
        bodies: list[int] = []
        fractions: list[float] = []
        positions: list[tuple[float, float, float]] = []
        for i in range(0, len(starts), _MAX_RAYS_PER_CALL):
            hits = p.rayTestBatch(
                starts[i : i + _MAX_RAYS_PER_CALL],
                ends[i : i + _MAX_RAYS_PER_CALL],
                numThreads=self.config.threads,
                physicsClientId=self.client,
            )
            bodies.extend(h[0] for h in hits)
            fractions.extend(h[2] for h in hits)
            positions.extend(h[3] for h in hits)
        return np.array(bodies, dtype=int), np.array(fractions), np.array(positions, dtype=float).reshape(-1, 3)

    def true_ranges(self) -> np.ndarray:
        """Noise-free ranges of every beam (inf where nothing is hit within range)."""
        pose = self.pose_fn()
        origin = pose[:3, 3]
        directions = self._directions @ np.ascontiguousarray(pose[:3, :3].T)
        travelled = np.zeros(len(directions))
        ranges = np.full(len(directions), np.inf)
        pending = np.arange(len(directions))
        for _ in range(_MAX_RECASTS + 1):
            starts = origin + directions[pending] * travelled[pending, None]
            remaining = self.config.range_max - travelled[pending]
            ends = starts + directions[pending] * remaining[:, None]
            bodies, fractions, _ = self._cast(starts, ends)
            hit = bodies >= 0
            through = hit & (bodies == self.ignore_body) if self.ignore_body is not None else np.zeros_like(hit)
            done = hit & ~through
            ranges[pending[done]] = travelled[pending[done]] + fractions[done] * remaining[done]
            travelled[pending[through]] += fractions[through] * remaining[through] + _RECAST_STEP
            pending = pending[through]
            if len(pending) == 0:
                break
        return ranges

    def scan(self) -> LaserScan:
        """Take one scan in the lidar frame, with the vendor's bias and noise as the profile asks."""
        ranges = self.true_ranges()
        finite = np.isfinite(ranges)
        if self.profile.lidar_bias and self.config.bias_max > 0:
            ranges[finite] += self.bias
        if self.profile.lidar_noise and self.config.noise_sigma > 0:
            ranges[finite] += self.rng.normal(0.0, self.config.noise_sigma, int(finite.sum()))
        ranges[finite & ((ranges < self.config.range_min) | (ranges > self.config.range_max))] = np.inf
        return LaserScan(
            ranges=ranges,
            angle_min=self.angle_min,
            angle_increment=self.angle_increment,
            range_min=self.config.range_min,
            range_max=self.config.range_max,
            frame="lidar",
            stamp=self.clock() if self.clock else 0.0,
        )


class SimDepthCamera:
    """A D415-like depth camera: renders a depth image and returns its points as a cloud.

    Args:
        name: the camera's name (also the frame name of clouds captured in its own frame).
        client: PyBullet client id.
        pose_fn: returns the camera's optical-frame 4x4 world pose (x right, y down, z forward).
        base_fn: returns the robot base's 4x4 world pose, for clouds in the base frame.
        config: resolution, fields of view, ranges and the stereo error model.
        rng: noise and depth-hole source.
        profile: disturbance profile giving the noise multiplier k; the default config's when None.
        clock: simulated time for the cloud's stamp.
        renderer: "egl" or "tiny"; by default what :func:`prepare_renderer` chose for the client.
    """

    def __init__(
        self,
        name: str,
        client: int,
        pose_fn: PoseFn,
        base_fn: PoseFn,
        config: CameraConfig,
        rng: np.random.Generator,
        profile: DisturbanceProfileConfig | None = None,
        clock: ClockFn | None = None,
        renderer: str | None = None,
    ):
        self.name = name
        self.client = client
        self.pose_fn = pose_fn
        self.base_fn = base_fn
        self.config = config
        self.rng = rng
        self.profile = profile if profile is not None else _default_profile()
        self.clock = clock
        self.renderer = renderer if renderer is not None else renderer_of(client)
        w, h = config.width, config.height
        self.fy = 0.5 * h / math.tan(math.radians(config.vfov_deg) / 2.0)
        self.fx = self.fy  # PyBullet renders square pixels
        self.hfov_deg = math.degrees(2.0 * math.atan(0.5 * w / self.fx))
        # D415 Min-Z grows with the disparity search range in pixels, i.e. with the image width.
        # Errors are those of the modelled mode (the paper's 1280x720), whatever size is rendered.
        self.modelled_fx = self.fx * config.modelled_width / w
        self.min_range = config.min_range_1280 * config.modelled_width / 1280.0
        self._projection = p.computeProjectionMatrixFOV(
            config.vfov_deg, w / h, config.near, config.far, physicsClientId=client
        )
        u, v = np.meshgrid(np.arange(w) + 0.5, np.arange(h) + 0.5)
        self._ray_x = ((u - 0.5 * w) / self.fx).ravel()
        self._ray_y = ((v - 0.5 * h) / self.fy).ravel()

    def noise_sigma(self, z: np.ndarray) -> np.ndarray:
        """RMS depth error at depth ``z``: k * z^2 * subpixel / (f_px * baseline), f_px of the modelled mode."""
        return self.profile.depth_noise_k * z * z * self.config.subpixel / (self.modelled_fx * self.config.baseline)

    def render(self, pose: np.ndarray | None = None) -> np.ndarray:
        """Render one frame: metric depth (H, W) along the optical axis, inf where there is no valid return.

        No valid return: nothing within range, closer than Min-Z, or a hole on a dark or transparent
        surface (drawn from the camera's generator, see :func:`depth_dropouts`).

        Args:
            pose: the camera's optical-frame world pose; ``pose_fn()`` when None.
        """
        cfg = self.config
        pose = self.pose_fn() if pose is None else pose
        view = np.linalg.inv(pose @ _CV_TO_GL)
        renderer = p.ER_BULLET_HARDWARE_OPENGL if self.renderer == "egl" else p.ER_TINY_RENDERER
        dropouts = depth_dropouts(self.client)
        # The segmentation mask only says which surface a pixel shows, for the holes; without such surfaces
        # in the world, skipping it saves EGL a pass.
        flags = 0 if dropouts else p.ER_NO_SEGMENTATION_MASK
        with quiet_native_output():  # EGL prints its driver banner when an image size is first used
            _, _, _, depth_buffer, seg = p.getCameraImage(
                cfg.width,
                cfg.height,
                view.ravel(order="F").tolist(),
                self._projection,
                renderer=renderer,
                flags=flags,
                physicsClientId=self.client,
            )
        d = np.asarray(depth_buffer, dtype=float).reshape(cfg.height, cfg.width)
        z = cfg.far * cfg.near / (cfg.far - (cfg.far - cfg.near) * d)
        invalid = (d >= 1.0) | (z < self.min_range) | (z > cfg.max_range)
        if dropouts:
            bodies = np.asarray(seg, dtype=np.int64).reshape(cfg.height, cfg.width)
            probability = np.zeros(bodies.shape)
            for body, chance in dropouts.items():
                probability[bodies == body] = chance
            candidates = np.flatnonzero(~invalid & (probability > 0.0))
            holes = self.rng.random(len(candidates)) < probability.ravel()[candidates]
            invalid.ravel()[candidates[holes]] = True
        z[invalid] = np.inf
        return z

    def capture(self, frame: str = "base") -> PointCloud:
        """Take one depth image and return its valid points with the camera's viewpoint.

        Args:
            frame: "base" (the robot base frame), "camera" (the optical frame; the cloud's frame is the
                camera's name) or "world".
        """
        if frame not in ("base", "camera", "world"):
            raise ValueError(f"unknown frame {frame!r}; use 'base', 'camera' or 'world'")
        pose = self.pose_fn()
        z = self.render(pose).ravel()
        valid = np.isfinite(z)
        zv = z[valid]
        zv = zv + self.rng.standard_normal(zv.shape) * self.noise_sigma(zv)
        rays_x, rays_y = self._ray_x[valid], self._ray_y[valid]
        stamp = self.clock() if self.clock else 0.0
        if frame == "camera":
            rotation, origin, frame_name = np.eye(3), np.zeros(3), self.name
        else:
            if frame == "base":
                pose = np.linalg.inv(self.base_fn()) @ pose
            rotation, origin, frame_name = pose[:3, :3], pose[:3, 3], frame
        # Each output column is (R[i] . ray) * z + t[i], with ray = (x/z, y/z, 1): a few vector operations,
        # about three times faster than stacking the optical-frame points and multiplying by R.
        points = np.empty((len(zv), 3))
        for i in range(3):
            points[:, i] = (rotation[i, 0] * rays_x + rotation[i, 1] * rays_y + rotation[i, 2]) * zv + origin[i]
        return PointCloud(points=points, frame=frame_name, viewpoints=origin.reshape(1, 3), stamp=stamp)


@functools.cache
def _mesh_dropouts() -> dict[str, float]:
    """Depth-dropout probability by the real path of each generated object's visual mesh (non-zero ones)."""
    table: dict[str, float] = {}
    for specs in OBJECT_SETS.values():
        for spec in specs:
            chance = MATERIALS[spec.material].depth_dropout
            if chance > 0.0:
                table[os.path.realpath(spec.mesh)] = chance
    return table


def depth_dropouts(client: int) -> dict[int, float]:
    """The depth-hole probability of every body of ``client`` made of a material with holes, by body id.

    A body is known as a generated object by its visual mesh file; the probability is that of the object's
    material (:attr:`autotrans.sim.objects.Material.depth_dropout`). Asked anew at every frame, so
    objects loaded or removed since count as they are now.
    """
    table = _mesh_dropouts()
    found: dict[int, float] = {}
    if not table:
        return found
    for index in range(p.getNumBodies(physicsClientId=client)):
        body = p.getBodyUniqueId(index, physicsClientId=client)
        for shape in p.getVisualShapeData(body, physicsClientId=client):
            mesh = shape[4].decode(errors="replace")
            chance = table.get(os.path.realpath(mesh)) if mesh else None
            if chance:
                found[body] = chance
                break
    return found


def mounted(parent_fn: PoseFn, offset: np.ndarray) -> PoseFn:
    """The pose function of a sensor fixed to a moving parent: ``parent_fn() @ offset``."""
    offset = np.array(offset, dtype=float)
    return lambda: parent_fn() @ offset


def robot_sensors(
    client: int,
    base_fn: PoseFn,
    flange_fn: PoseFn,
    robot: RobotConfig,
    lidar: LidarConfig,
    camera: CameraConfig,
    rng_fn: Callable[[str], np.random.Generator],
    ignore_body: int | None = None,
    profile: DisturbanceProfileConfig | None = None,
    clock: ClockFn | None = None,
) -> tuple[SimLidar, dict[str, SimDepthCamera]]:
    """The paper's sensor set on a robot: the front lidar and the left, right and hand-eye cameras.

    Mount points come from the robot section: the lidar at ``lidar_position`` facing forward, the two
    fixed cameras at ``left/right_camera_position`` looking at ``camera_target`` (all in the base frame),
    and the hand-eye camera at ``hand_camera_offset`` in the flange frame looking along the tool axis.

    Args:
        client: PyBullet client id.
        base_fn: the robot base's 4x4 world pose (x forward, z up, origin on the floor).
        flange_fn: the tool flange's 4x4 world pose (z = tool axis).
        robot: mount positions.
        lidar: lidar parameters.
        camera: camera parameters (all three cameras share them).
        rng_fn: a seeded generator per sensor name ("lidar", "left", "right", "hand").
        ignore_body: the robot's own body, which the lidar's beams pass through (the cameras see it).
        profile: the active disturbance profile.
        clock: simulated time for stamps.

    Returns:
        The lidar and the cameras by name.
    """
    scanner = SimLidar(
        client,
        mounted(base_fn, _translation(robot.lidar_position)),
        lidar,
        rng_fn("lidar"),
        ignore_body=ignore_body,
        profile=profile,
        clock=clock,
    )
    cameras: dict[str, SimDepthCamera] = {}
    for name, position in (("left", robot.left_camera_position), ("right", robot.right_camera_position)):
        offset = look_at(np.array(position), np.array(robot.camera_target))
        cameras[name] = SimDepthCamera(
            name,
            client,
            mounted(base_fn, offset),
            base_fn,
            camera,
            rng_fn(name),
            profile=profile,
            clock=clock,
        )
    # The flange's own axes serve as the hand camera's optical axes: z along the tool axis.
    cameras["hand"] = SimDepthCamera(
        "hand",
        client,
        mounted(flange_fn, _translation(robot.hand_camera_offset)),
        base_fn,
        camera,
        rng_fn("hand"),
        profile=profile,
        clock=clock,
    )
    return scanner, cameras


def _translation(xyz: tuple[float, float, float]) -> np.ndarray:
    matrix = np.eye(4)
    matrix[:3, 3] = xyz
    return matrix
