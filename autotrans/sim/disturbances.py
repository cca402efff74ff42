"""Wind gusts that push light objects, one of the paper's failure causes ("wind moved the object").

Each physics step the wind applies the drag force F = 0.5 * rho * Cd * A * |v| v at every light
object's centre of mass, with v the wind's velocity relative to the object and A the object's
area projected across the wind (from its convex hull, Cauchy's formula). The wind speed follows an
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

The other disturbances of a profile act elsewhere: depth noise and lidar bias in
:mod:`autotrans.sim.sensors`, odometry drift in the robot's odometry (``odometry_drift`` scales it).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from functools import cache
from pathlib import Path

import numpy as np
import pybullet as p

from autotrans.config import DisturbanceConfig
from autotrans.errors import InputError
from autotrans.sim.objects import ObjectSpec, load_mesh
from autotrans.sim.scene import Scene


@cache
def _hull_area_vectors(collision_mesh: Path) -> np.ndarray:
    """Face normals times face areas (F, 3) of an object's convex hull, in the object frame."""
    mesh = load_mesh(collision_mesh).convex_hull
    return mesh.face_normals * mesh.area_faces[:, None]


def projected_area(spec: ObjectSpec, direction_in_object: np.ndarray) -> float:
    """Area (m^2) of the object's silhouette seen along a unit direction given in the object frame.

    For a convex body the silhouette area is half the sum over faces of |n . d| times the face area.
    """
    return 0.5 * float(np.abs(_hull_area_vectors(spec.collision_mesh) @ direction_in_object).sum())


def height_factor(height: float, config: DisturbanceConfig) -> float:
    """The wind speed at ``height`` (m) as a fraction of the speed at the reference height.

    ``log``: ln(z / z0) / ln(z_ref / z0) with z clamped to at least ``wind_min_height``; ``uniform``: 1.

    Raises:
        InputError: when ``wind_min_height`` is not above ``wind_roughness_length`` (the law would be
            zero or negative there) or the reference height is not.
    """
    if config.wind_profile == "uniform":
        return 1.0
    z0 = config.wind_roughness_length
    if config.wind_min_height <= z0 or config.wind_reference_height <= z0:
        raise InputError(
            f"config: disturbances.wind_min_height = {config.wind_min_height:g} and wind_reference_height = "
            f"{config.wind_reference_height:g} must both exceed wind_roughness_length = {z0:g} (the log law's zero)"
        )
    z = max(height, config.wind_min_height)
    return math.log(z / z0) / math.log(config.wind_reference_height / z0)


class Wind:
    """A gusting horizontal wind acting on light objects; call it once per physics step with ``dt``.

    Args:
        client: PyBullet client id.
        bodies: the objects it may push, as {body id: spec}; those heavier than ``max_wind_mass`` are skipped.
        config: the disturbance section (air density, drag coefficient, the active profile's wind).
        rng: source of the gust process.
    """

    def __init__(
        self, client: int, bodies: Mapping[int, ObjectSpec], config: DisturbanceConfig, rng: np.random.Generator
    ):
        self.client = client
        self.config = config
        self.profile = config.active()
        self.rng = rng
        self.bodies = {body: spec for body, spec in bodies.items() if spec.mass <= config.max_wind_mass}
        # Looked up once: this runs for every object at every physics step (a third of a run's time when the
        # hull was looked up by its path at each call).
        self._area_vectors = {body: _hull_area_vectors(spec.collision_mesh) for body, spec in self.bodies.items()}
        self._drag = 0.5 * config.air_density * config.drag_coefficient
        self.speed = self.profile.wind_mean_speed
        self.direction = math.radians(self.profile.wind_direction_deg)
        height_factor(0.0, config)  # refuse an inconsistent profile before the first step

    def velocity_at(self, height: float) -> np.ndarray:
        """The wind's current velocity (3,) at ``height`` above the ground (m/s): the profile applied."""
        return self.velocity * height_factor(height, self.config)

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
        position, orientation = p.getBasePositionAndOrientation(body, physicsClientId=self.client)
        return self._force(body, position, orientation)

    def _force(self, body: int, position: Sequence[float], orientation: Sequence[float]) -> np.ndarray:
        linear, _ = p.getBaseVelocity(body, physicsClientId=self.client)
        factor = height_factor(position[2], self.config)
        wind_x = self.speed * math.cos(self.direction) * factor
        wind_y = self.speed * math.sin(self.direction) * factor
        relative = np.array([wind_x - linear[0], wind_y - linear[1], 0.0])
        speed = math.hypot(relative[0], relative[1])
        if speed < 1e-9:
            return np.zeros(3)
        rotation = np.array(p.getMatrixFromQuaternion(orientation)).reshape(3, 3)
        in_object = rotation.T @ (relative / speed)
        area = 0.5 * float(np.abs(self._area_vectors[body] @ in_object).sum())
        return self._drag * area * speed * relative

    def __call__(self, dt: float) -> None:
        """Advance the gusts and push every light object for the coming step (forces last one step)."""
        if self.profile.wind_mean_speed <= 0.0 and self.profile.wind_gust_speed <= 0.0:
            return
        self.advance(dt)
        for body in self.bodies:
            position, orientation = p.getBasePositionAndOrientation(body, physicsClientId=self.client)
            force = self._force(body, position, orientation)
            if force[0] != 0.0 or force[1] != 0.0:
                p.applyExternalForce(body, -1, force.tolist(), position, p.WORLD_FRAME, physicsClientId=self.client)


def wind_for_scene(scene: Scene, config: DisturbanceConfig, rng: np.random.Generator) -> Wind:
    """A :class:`Wind` over a scene's pile objects; register it with ``world.add_physics_callback``."""
    return Wind(scene.client, {body: scene.specs[name] for name, body in scene.objects.items()}, config, rng)
