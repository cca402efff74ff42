"""Wind gusts that push light objects, one of the paper's failure causes ("wind moved the object").

Each physics step the wind applies the drag force F = 0.5 * rho * Cd * A * |v| v at every light
object's centre of mass, with v the wind's velocity relative to the object and A the object's
area projected across the wind (from its convex hull, Cauchy's formula). The forces are worked out
anew at ``wind_update_hz`` (the control rate) for all objects in one numpy pass, and held between
updates: the drag changes far more slowly than a control period. The wind speed follows an
Ornstein-Uhlenbeck process about the profile's mean (standard deviation = the gust speed,
correlation time = the gust time) and its direction wanders about the mean direction the same way;
both draw from the generator given, so a seed fixes the weather.

The profile's speeds are those at the reference height (10 m, where weather stations and the
Beaufort scale measure them). Near the ground the wind is much slower: in the neutral surface layer
the mean speed follows the logarithmic law u(z) = u_ref * ln(z / z0) / ln(z_ref / z0) with the
ground's roughness length z0 (WMO-No. 8, ch. 5, and its Davenport-Wieringa roughness classes;
EN 1991-1-4, eq. 4.4, uses the same law). Each object feels the speed at the height of its centre of
mass (clamped to ``wind_min_height``). The gusts are scaled by the same factor, a simplification:
in the surface layer the gusts' standard deviation stays nearly constant with height (about 2.4 u*),
so near the ground the real wind is gustier relative to its mean than modelled here.

An object whose centre of mass lies inside an open container (the robot's basket, the bin) below its
rim is sheltered by the walls: the wind over an open cavity leaves only a slow recirculating eddy
inside it, so such an object feels the speed times ``container_shelter``. Objects heaped above the rim
feel the full wind.

Objects at rest may sleep (config ``rest``; Bullet then stops simulating them and ignores forces on
them). A sleeping object still feels the wind: the wind wakes it, and pushes it from that step on, as soon
as its force on the object exceeds the largest force the object withstood without moving, in the same pose,
from the same direction (bins of ``rest.direction_bin_deg``). That record starts anew whenever the object
moves more than ``rest.pose_tolerance`` (or turns more than ``rest.angle_tolerance``) from where it began to
rest, so a sleeping object is only ever spared a wind it has been seen to stand.

The other disturbances of a profile act elsewhere: depth noise and lidar bias in
:mod:`autotrans.sim.sensors`, odometry drift in the robot's odometry (``odometry_drift`` scales it).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from functools import cache
from pathlib import Path

import numpy as np
import pybullet as p

from autotrans.config import DisturbanceConfig, RestConfig
from autotrans.errors import InputError
from autotrans.sim.objects import ObjectSpec, load_mesh
from autotrans.sim.scene import Scene


@cache
def _hull_area_vectors(collision_mesh: Path) -> np.ndarray:
    """Face normals times face areas (F, 3) of an object's convex hull, in the object frame."""
    mesh = load_mesh(collision_mesh).convex_hull
    return mesh.face_normals * mesh.area_faces[:, None]


def projected_area(spec: ObjectSpec, direction_in_object: np.ndarray) -> float:
    """Area (m^2) of the object's silhouette seen along a unit direction given in the object frame."""
    return silhouette_area(_hull_area_vectors(spec.collision_mesh), direction_in_object)


def silhouette_area(area_vectors: np.ndarray, direction: np.ndarray) -> float:
    """Area (m^2) of a convex hull's silhouette along a unit ``direction``, from its area vectors (F, d).

    For a convex body the silhouette area is half the sum over faces of |n . d| times the face area.
    """
    return 0.5 * float(np.abs(area_vectors @ direction).sum())


def height_factor(height: float, config: DisturbanceConfig) -> float:
    """The wind speed at ``height`` (m) as a fraction of the speed at the reference height.

    ``log``: ln(z / z0) / ln(z_ref / z0) with z clamped to at least ``wind_min_height``; ``uniform``: 1.

    Raises:
        InputError: when ``wind_min_height`` is not above ``wind_roughness_length`` (the law would be
            zero or negative there) or the reference height is not.
    """
    return float(height_factors(np.array([height], dtype=float), config)[0])


def height_factors(heights: np.ndarray, config: DisturbanceConfig) -> np.ndarray:
    """:func:`height_factor` at each of ``heights`` (N,), in one numpy pass."""
    if config.wind_profile == "uniform":
        return np.ones(len(heights))
    z0 = config.wind_roughness_length
    if config.wind_min_height <= z0 or config.wind_reference_height <= z0:
        raise InputError(
            f"config: disturbances.wind_min_height = {config.wind_min_height:g} and wind_reference_height = "
            f"{config.wind_reference_height:g} must both exceed wind_roughness_length = {z0:g} (the log law's zero)"
        )
    z = np.maximum(heights, config.wind_min_height)
    return np.log(z / z0) / math.log(config.wind_reference_height / z0)


Container = Callable[[], tuple[np.ndarray, Sequence[float]]]
"""An open container, as a function giving its inside bottom centre now (4x4, z up) and inside size (m)."""


class Wind:
    """A gusting horizontal wind acting on light objects; call it once per physics step with ``dt``.

    Args:
        client: PyBullet client id.
        bodies: the objects it may push, as {body id: spec}; those heavier than ``max_wind_mass`` are skipped.
        config: the disturbance section (air density, drag coefficient, the active profile's wind).
        rng: source of the gust process.
        rest: how objects at rest sleep; None when they never sleep (then every object is pushed every step).
        containers: open containers whose walls shelter the objects inside them below the rim.
    """

    def __init__(
        self,
        client: int,
        bodies: Mapping[int, ObjectSpec],
        config: DisturbanceConfig,
        rng: np.random.Generator,
        rest: RestConfig | None = None,
        containers: Sequence[Container] = (),
    ):
        self.client = client
        self.containers = tuple(containers)
        # Each step's containers as (world-to-container rotation rows, translation, half length, half width,
        # depth), worked out once per step and only when an awake object needs them.
        self._regions: list[tuple[np.ndarray, np.ndarray, float, float, float]] | None = None
        self.config = config
        self.profile = config.active()
        self.rng = rng
        self.bodies = {body: spec for body, spec in bodies.items() if spec.mass <= config.max_wind_mass}
        # Looked up once: this runs for every object at every physics step (a third of a run's time when the
        # hull was looked up by its path at each call).
        self._area_vectors = {body: _hull_area_vectors(spec.collision_mesh) for body, spec in self.bodies.items()}
        # All hulls' area vectors stacked, so one numpy pass gives every object's silhouette at a step (the
        # per-object loop in Python cost a fifth of a run's wall time): each object's rows start at its offset.
        self._order = list(self.bodies)
        self._index = {body: i for i, body in enumerate(self._order)}
        counts = [len(self._area_vectors[body]) for body in self._order]
        self._stacked = (
            np.concatenate([self._area_vectors[body] for body in self._order]) if counts else np.zeros((0, 3))
        )
        self._starts = np.cumsum([0, *counts[:-1]]) if counts else np.zeros(0, dtype=int)
        self._rows_of = np.repeat(np.arange(len(counts)), counts)
        self._drag = 0.5 * config.air_density * config.drag_coefficient
        self.speed = self.profile.wind_mean_speed
        self.direction = math.radians(self.profile.wind_direction_deg)
        height_factor(0.0, config)  # refuse an inconsistent profile before the first step
        self._rest_config = rest if rest is not None and rest.sleeping else None
        self._period = 1.0 / config.wind_update_hz
        self._since_update = 0.0  # simulated seconds since the forces were last worked out
        self._held: list[tuple[int, list[float]]] = []  # the forces held until the next update: (body, force)
        self._updated = False
        bin_rad = math.radians(rest.direction_bin_deg) if rest is not None else 2.0 * math.pi
        self._rests = {body: _Rest(bin_rad) for body in self.bodies}

    def velocity_at(self, position: Sequence[float]) -> np.ndarray:
        """The wind's current velocity (3,) at a world ``position`` (m/s): the height profile and shelter applied."""
        return self.velocity * self.speed_factor(position)

    def speed_factor(self, position: Sequence[float]) -> float:
        """The wind speed at a world ``position`` as a fraction of the reference speed: height, then shelter."""
        return float(self._speed_factors(np.asarray(position, dtype=float)[None, :])[0])

    def sheltered(self, position: Sequence[float]) -> bool:
        """Whether ``position`` lies inside one of the open containers, over its floor and below its rim."""
        return bool(self._sheltered(np.asarray(position, dtype=float)[None, :])[0])

    def _sheltered(self, points: np.ndarray) -> np.ndarray:
        """Which of the world ``points`` (N, 3) lie inside an open container below its rim, as a mask (N,)."""
        inside = np.zeros(len(points), dtype=bool)
        if not self.containers:
            return inside
        if self._regions is None:
            self._regions = []
            for container in self.containers:
                pose, size = container()
                rotation = np.asarray(pose[:3, :3], dtype=float).T
                self._regions.append(
                    (rotation, -rotation @ np.asarray(pose[:3, 3]), size[0] / 2.0, size[1] / 2.0, size[2])
                )
        for rotation, offset, half_length, half_width, depth in self._regions:
            local = points @ rotation.T + offset
            inside |= (
                (np.abs(local[:, 0]) <= half_length)
                & (np.abs(local[:, 1]) <= half_width)
                & (local[:, 2] >= 0.0)
                & (local[:, 2] <= depth)
            )
        return inside

    def _speed_factors(self, points: np.ndarray) -> np.ndarray:
        """:meth:`speed_factor` at each of the world ``points`` (N, 3)."""
        factors = height_factors(points[:, 2], self.config)
        return np.where(self._sheltered(points), factors * self.config.container_shelter, factors)

    @property
    def velocity(self) -> np.ndarray:
        """The wind's current velocity (3,) at the reference height, world frame (m/s)."""
        return self.speed * np.array([math.cos(self.direction), math.sin(self.direction), 0.0])

    def advance(self, dt: float) -> None:
        """Move the gust process on by ``dt`` seconds (exact Ornstein-Uhlenbeck update)."""
        prof = self.profile
        decay = math.exp(-dt / prof.wind_gust_time_s)
        spread = math.sqrt(1.0 - decay * decay)
        gust = prof.wind_gust_speed * spread * self.rng.standard_normal()
        self.speed = max(0.0, prof.wind_mean_speed + (self.speed - prof.wind_mean_speed) * decay + gust)
        mean_dir = math.radians(prof.wind_direction_deg)
        wander = math.radians(prof.wind_direction_spread_deg) * spread * self.rng.standard_normal()
        self.direction = mean_dir + (self.direction - mean_dir) * decay + wander

    def force_on(self, body: int) -> np.ndarray:
        """The drag force (3,) the current wind puts on one body, world frame (N)."""
        if body not in self.bodies:
            return np.zeros(3)
        self._regions = None  # asked between steps: the containers as they are now
        position, orientation = p.getBasePositionAndOrientation(body, physicsClientId=self.client)
        linear, _ = p.getBaseVelocity(body, physicsClientId=self.client)
        return self._forces([body], [position], [orientation], [linear])[0]

    def _forces(
        self,
        bodies: Sequence[int],
        positions: Sequence[Sequence[float]],
        orientations: Sequence[Sequence[float]],
        linears: Sequence[Sequence[float]],
    ) -> np.ndarray:
        """The drag (N, 3) on each of ``bodies`` in those poses moving at ``linears`` (m/s), in one numpy pass.

        The wind relative to each body, horizontal, on the body's silhouette across that relative wind.
        """
        if not bodies:
            return np.zeros((0, 3))
        points = np.asarray(positions, dtype=float)
        moving = np.asarray(linears, dtype=float)
        relative = self.velocity[None, :] * self._speed_factors(points)[:, None]
        relative[:, :2] -= moving[:, :2]
        speeds = np.hypot(relative[:, 0], relative[:, 1])
        calm = speeds < 1e-9
        unit = relative / np.where(calm, 1.0, speeds)[:, None]
        # Each relative wind in its object's frame: R^T u, with R from the quaternion (x, y, z, w).
        x, y, z, w = np.asarray(orientations, dtype=float).T
        rotations = np.stack(
            [
                np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], axis=-1),
                np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], axis=-1),
                np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], axis=-1),
            ],
            axis=1,
        )
        in_object = np.einsum("nji,nj->ni", rotations, unit)
        # Every object's direction, zero for the objects not asked about, against all stacked hull faces.
        directions = np.zeros((len(self._order), 3))
        slots = np.array([self._index[body] for body in bodies])
        directions[slots] = in_object
        face_areas = np.abs(np.einsum("fi,fi->f", self._stacked, directions[self._rows_of]))
        areas = 0.5 * np.add.reduceat(face_areas, self._starts)[slots]
        forces = (self._drag * areas * speeds)[:, None] * relative
        forces[calm] = 0.0
        return forces

    def __call__(self, dt: float) -> None:
        """Push every light object for the coming step of ``dt`` seconds (Bullet clears forces after each step).

        Every ``1 / wind_update_hz`` seconds the gusts advance and each object's drag is worked out anew; in
        between each object keeps its force, applied at its centre of mass where it is now. A sleeping object is
        woken first when the force exceeds what it withstood (see the module's docstring).
        """
        if self.profile.wind_mean_speed <= 0.0 and self.profile.wind_gust_speed <= 0.0:
            return
        client = self.client
        self._since_update += dt
        # Half a step's slack, so a period that is a whole number of steps updates on that step.
        if self._updated and self._since_update < self._period - 0.5 * dt:
            for body, force in self._held:
                position, _ = p.getBasePositionAndOrientation(body, physicsClientId=client)
                p.applyExternalForce(body, -1, force, position, p.WORLD_FRAME, physicsClientId=client)
            return
        self.advance(self._since_update)
        self._since_update = 0.0
        self._updated = True
        self._held = []
        self._regions = None  # the basket moves with the robot
        rest_config = self._rest_config
        pushed: list[int] = []
        positions: list[Sequence[float]] = []
        orientations: list[Sequence[float]] = []
        linears: list[Sequence[float]] = []
        for body in self._order:
            linear, angular = p.getBaseVelocity(body, physicsClientId=client)
            if rest_config is not None:
                rest = self._rests[body]
                if linear == _STILL and angular == _STILL:
                    # Asleep (Bullet zeroes a sleeping body's velocity): the wind meets it head on.
                    if rest.calm_speeds is None:
                        position, orientation = p.getBasePositionAndOrientation(body, physicsClientId=client)
                        factor = self.speed_factor(position)
                        rest.settle(self._area_vectors[body], orientation, factor * factor * self._drag)
                    if not rest.exceeded(self.speed, self.direction):
                        continue
                    p.changeDynamics(body, -1, activationState=p.ACTIVATION_STATE_WAKE_UP, physicsClientId=client)
                rest.calm_speeds = None
            position, orientation = p.getBasePositionAndOrientation(body, physicsClientId=client)
            pushed.append(body)
            positions.append(position)
            orientations.append(orientation)
            linears.append(linear)
        forces = self._forces(pushed, positions, orientations, linears)
        for body, position, orientation, force in zip(pushed, positions, orientations, forces, strict=True):
            if rest_config is not None:
                self._rests[body].record(position, orientation, force, rest_config)
            if force[0] != 0.0 or force[1] != 0.0:
                self._held.append((body, force.tolist()))
                p.applyExternalForce(body, -1, self._held[-1][1], position, p.WORLD_FRAME, physicsClientId=client)


_STILL = (0.0, 0.0, 0.0)
# Angles sampled per direction bin (its two edges included) for the largest area within it.
_BIN_SAMPLES = 5


def _direction_bin(angle: float, bin_rad: float) -> int:
    """The index of the direction bin holding ``angle`` (rad), bins of ``bin_rad`` from angle 0."""
    return int((angle % (2.0 * math.pi)) // bin_rad)


class _Rest:
    """What one object withstood at rest: where it rests, and the largest wind force per direction bin there."""

    def __init__(self, bin_rad: float) -> None:
        self.anchor: tuple[Sequence[float], Sequence[float]] | None = None  # position, quaternion at rest
        self.withstood: dict[int, float] = {}
        self.bin_rad = bin_rad  # the direction bins' width (rad)
        # Set while the object sleeps, from its pose read once: per direction bin, the reference wind speed up
        # to which the force stays within what the object withstood from that bin.
        self.calm_speeds: dict[int, float] | None = None
        self.across = np.zeros((0, 2))  # the hull's area vectors against the world's x and y (F, 2)
        self.drag = 0.0  # the force per m^2 of area per (m/s)^2 of reference wind speed, at the object's height

    def settle(self, area_vectors: np.ndarray, orientation: Sequence[float], drag: float) -> None:
        """Work out the calm speeds of an object just found asleep; ``drag``: the force per m^2 per (m/s)^2.

        The force is ``drag * area(angle) * speed^2``; within a bin the area is at most its largest value at
        the bin's sampled angles plus the most it can grow between two samples (the area is Lipschitz in the
        angle with constant half the sum of the area vectors' horizontal lengths), so the calm speed errs on
        the side of waking.
        """
        rotation = np.array(p.getMatrixFromQuaternion(orientation)).reshape(3, 3)
        # The hull's area vectors against the world's x and y (F, 2): the world's axes in the object frame are
        # the first two rows of the rotation.
        across = self.across = area_vectors @ rotation[:2, :].T
        self.drag = drag
        slope = 0.5 * float(np.hypot(across[:, 0], across[:, 1]).sum())
        bins = np.array(sorted(self.withstood), dtype=float)
        samples = _BIN_SAMPLES
        angles = (bins[:, None] + np.linspace(0.0, 1.0, samples)[None, :]) * self.bin_rad
        areas = 0.5 * np.abs(across @ np.stack([np.cos(angles.ravel()), np.sin(angles.ravel())])).sum(axis=0)
        largest = areas.reshape(len(bins), samples).max(axis=1) + slope * self.bin_rad / (2.0 * (samples - 1))
        self.calm_speeds = {
            int(index): math.sqrt(self.withstood[int(index)] / (drag * area)) if drag * area > 0.0 else math.inf
            for index, area in zip(bins, largest, strict=True)
        }

    def exceeded(self, speed: float, direction: float) -> bool:
        """Whether a reference wind ``speed`` (m/s) from ``direction`` (rad) pushes harder than withstood there.

        That is, harder than this sleeping object withstood from the direction's bin. The calm speeds answer
        most steps; only above them is the force worked out exactly.
        """
        assert self.calm_speeds is not None
        index = _direction_bin(direction, self.bin_rad)
        if speed <= self.calm_speeds.get(index, 0.0):
            return False
        withstood = self.withstood.get(index, 0.0)
        if withstood <= 0.0:
            return speed > 0.0
        area = silhouette_area(self.across, np.array([math.cos(direction), math.sin(direction)]))
        return self.drag * area * speed * speed > withstood

    def record(
        self, position: Sequence[float], orientation: Sequence[float], force: np.ndarray, config: RestConfig
    ) -> None:
        """Count ``force`` as withstood in this pose; start anew when the object has left its resting pose."""
        if self.anchor is None or not self._near(position, orientation, config):
            self.anchor = (position, orientation)
            self.withstood = {}
        magnitude = math.hypot(force[0], force[1])
        if magnitude > 0.0:
            force_bin = _direction_bin(math.atan2(force[1], force[0]), self.bin_rad)
            if magnitude > self.withstood.get(force_bin, 0.0):
                self.withstood[force_bin] = magnitude

    def _near(self, here: Sequence[float], turn: Sequence[float], config: RestConfig) -> bool:
        assert self.anchor is not None
        position, q = self.anchor
        if math.dist(here, position) > config.pose_tolerance:
            return False
        # The angle between two unit quaternions is 2 acos |<q1, q2>|: within the tolerance while the dot
        # product is at least cos(tolerance / 2).
        dot = abs(turn[0] * q[0] + turn[1] * q[1] + turn[2] * q[2] + turn[3] * q[3])
        return dot >= math.cos(0.5 * min(config.angle_tolerance, math.pi))


def wind_for_scene(
    scene: Scene,
    config: DisturbanceConfig,
    rng: np.random.Generator,
    rest: RestConfig | None = None,
    containers: Sequence[Container] = (),
) -> Wind:
    """A :class:`Wind` over a scene's pile objects; register it with ``world.add_physics_callback``.

    ``rest``: how the objects sleep at rest (:func:`let_rest`), None when they never do. ``containers``: open
    containers besides the scene's bin (the robot's basket) that shelter what lies in them.
    """
    bodies = {body: scene.specs[name] for name, body in scene.objects.items()}
    # The bin stands where the scene put it (and a map survey takes it out of the world): read its inside once.
    bin_inside = scene.bin_region()
    return Wind(scene.client, bodies, config, rng, rest, (lambda: bin_inside, *containers))


def let_rest(client: int, bodies: Sequence[int], rest: RestConfig) -> None:
    """Let ``bodies`` sleep once at rest (config ``rest``), or keep them always awake when sleeping is off."""
    for body in bodies:
        if rest.sleeping:
            p.changeDynamics(
                body,
                -1,
                activationState=p.ACTIVATION_STATE_ENABLE_SLEEPING,
                sleepThreshold=rest.sleep_threshold,
                physicsClientId=client,
            )
