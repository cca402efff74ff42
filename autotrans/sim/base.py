"""The differential-drive base and its wheel odometry, on PyBullet.

Why planar joints: the base's root hangs on three virtual joints (prismatic x, prismatic y,
revolute yaw) of a fixed-base multibody, each with a strong velocity motor. The base then moves
by physics, not by teleporting (so the arm, the basket's contents and held objects feel its
accelerations), its wheels need no ground contact (nothing to tune about tyre friction), and its
path follows the commanded (v, w) exactly. Because a strong motor would shove anything aside,
the base never relies on contact to stop: before every physics step it looks a little ahead,
and when moving on would bring its chassis closer than ``sim.base_stop_margin`` to any other
body, or its basket, arm or hand that close to a static one (a wall, a kerb, the bin: the arm at
home sticks out past the chassis front), it stops dead and reports the collision instead. A motion
nearly parallel to the body's surface there (within ``base_graze.max_angle_deg``) is a graze, not a
collision: it may go on while it keeps ``base_graze.floor_fraction`` of the margin, so a base stopped
beside a bottle can back away along it. A loose body no heavier than ``base_push.max_mass_kg`` (a cup, a
tool, a bag) never stops the chassis: the contact solver lets the chassis shove it aside, as a 280 kg base
does, instead of the base standing held for good by a 15 g cup at its bumper.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
import pybullet as p

from autotrans.config import BaseConfig, SimConfig
from autotrans.interfaces import Pose2D, wrap_angle

if TYPE_CHECKING:
    from autotrans.sim.simulated_robot import SimRobot

_SNAP = 1e-9


class SimBase:
    """Velocity commands with limits and a caster-like lag; implements ``autotrans.interfaces.Base``."""

    def __init__(self, robot: SimRobot, config: BaseConfig, sim: SimConfig, corner_radius: float) -> None:
        self._robot = robot
        self._corner_radius = corner_radius  # how far the base's corners are from its centre: their speed per rad/s
        self._config = config
        self._sim = sim
        self._margin = sim.base_stop_margin
        graze = robot.world.config.base_graze
        self._graze_ratio = math.sin(math.radians(graze.max_angle_deg))
        self._graze_floor = graze.floor_fraction * self._margin
        self._push_mass = robot.world.config.base_push.max_mass_kg
        self._force = sim.base_motor_force
        self._client = robot.world.client
        self._target = (0.0, 0.0)
        self._v = 0.0
        self._w = 0.0
        self._blocked = False
        self._touching = False
        self._near = False
        self._episode = False  # inside one collision: from the first stop until the base is clear again
        self.collision_count = 0
        """Ground-truth count of collisions: each time the base had to stop because of an obstacle."""
        self._candidates: list[int] = []
        self._candidates_until = -1
        self._radius = corner_radius  # the whole robot's horizontal reach from the base centre, set by _nearby
        self._mass: dict[int, float] = {}
        # Hold still from the start (PyBullet's default joint motors are weak); physics_step only re-sends on change.
        p.setJointMotorControlArray(
            robot.body_id,
            robot.planar_joints,
            p.VELOCITY_CONTROL,
            targetVelocities=[0.0] * 3,
            forces=[self._force] * 3,
            physicsClientId=self._client,
        )

    def command_velocity(self, linear: float, angular: float) -> None:
        """Ask for a forward speed (m/s) and turn rate (rad/s), clamped to the base's limits."""
        cfg = self._config
        self._target = (
            float(np.clip(linear, -cfg.max_linear, cfg.max_linear)),
            float(np.clip(angular, -cfg.max_angular, cfg.max_angular)),
        )

    def in_collision(self) -> bool:
        """Whether the base is stopped against something (or touches something) it must not touch."""
        return self._blocked or self._touching

    @property
    def velocity(self) -> tuple[float, float]:
        """The velocity the base is driven at now: forward m/s, turn rad/s (ground truth)."""
        return self._v, self._w

    def physics_step(self, dt: float) -> None:
        """Advance the velocity toward the command, check for collisions, and drive the planar joints."""
        cfg = self._config
        v, w = self._v, self._w
        target_v, target_w = self._target
        # First-order lag (exact for a constant command over the step), capped by the acceleration limits.
        blend = 1.0 - math.exp(-dt / cfg.caster_lag) if cfg.caster_lag > 0 else 1.0
        v += _clamp((target_v - v) * blend, cfg.linear_acceleration * dt)
        w += _clamp((target_w - w) * blend, cfg.angular_acceleration * dt)
        # The lag approaches the command only asymptotically; snap once the rest is far below anything measurable.
        v = target_v if abs(target_v - v) < _SNAP else v
        w = target_w if abs(target_w - w) < _SNAP else w
        blocked = self._would_collide(v, w, dt) if (v != 0.0 or w != 0.0) else False
        if blocked:
            if not self._episode:
                self.collision_count += 1
            self._episode = True
            v = w = 0.0
        elif self._episode and not self._near:
            self._episode = False
        self._blocked = blocked
        if v == self._v == 0.0 and w == self._w == 0.0:
            return  # standing still: the zero-velocity command already set holds
        self._v, self._w = v, w
        yaw = self._robot.base_pose().yaw
        p.setJointMotorControlArray(
            self._robot.body_id,
            self._robot.planar_joints,
            p.VELOCITY_CONTROL,
            targetVelocities=[v * math.cos(yaw), v * math.sin(yaw), w],
            forces=[self._force] * 3,
            physicsClientId=self._client,
        )

    def _nearby(self, reach: float) -> list[int]:
        """Bodies whose bounding boxes come within ``reach`` of the robot's, refreshed each control period.

        The box is the union of every checked link's (chassis, basket, arm, hand), so obstacles the arm
        could reach are candidates too; it also sets the envelope's radius for the turn look-ahead.
        """
        world = self._robot.world
        if world.clock.steps >= self._candidates_until:
            boxes = np.array(
                [
                    p.getAABB(self._robot.body_id, link, physicsClientId=self._client)
                    for link in self._robot.static_check_links
                ]
            )
            lower, upper = boxes[:, 0].min(axis=0), boxes[:, 1].max(axis=0)
            pose = self._robot.base_pose()
            corners = np.array([[x, y] for x in (lower[0], upper[0]) for y in (lower[1], upper[1])])
            # The arm may stick out past the chassis: the farthest corner of the box bounds every link's turn speed.
            self._radius = max(
                self._corner_radius, float(np.max(np.hypot(corners[:, 0] - pose.x, corners[:, 1] - pose.y)))
            )
            period = world.substeps * world.dt
            grow = reach + (
                (self._config.max_linear + self._config.max_angular * self._radius)
                * period
                * self._sim.base_candidate_periods
            )
            found = p.getOverlappingObjects(lower - grow, upper + grow, physicsClientId=self._client) or []
            ignored = self._robot.ignored_bodies
            self._candidates = sorted({uid for uid, _ in found if uid not in ignored})
            self._candidates_until = world.clock.steps + world.substeps
        return self._candidates

    def _body_mass(self, uid: int) -> float:
        """A body's base mass (kg; 0 for a static body: walls, kerbs, parked obstacles, the bin); cached per body."""
        mass = self._mass.get(uid)
        if mass is None:
            mass = self._mass[uid] = float(p.getDynamicsInfo(uid, -1, physicsClientId=self._client)[0])
        return mass

    def _would_collide(self, v: float, w: float, dt: float) -> bool:
        """Whether moving at (v, w) would bring the robot within the stop margin of another body.

        The chassis is checked against every body but the light loose ones it pushes; the basket, the arm and
        the hand only against static ones, so what the hand holds or the basket carries (dynamic objects) never
        blocks the base.
        """
        lookahead = self._sim.base_lookahead_steps * dt
        # Look as far as the near zone: within it the base counts as still at the obstacle it stopped at.
        near_zone = self._sim.base_near_factor * self._margin
        reach = near_zone + (abs(v) + abs(w) * self._radius) * lookahead
        vertical = self._sim.base_vertical_normal
        nearby = self._nearby(reach)
        if not nearby:
            self._touching = self._near = False
            return False
        pose = self._robot.base_pose()
        heading = np.array([math.cos(pose.yaw), math.sin(pose.yaw), 0.0])
        centre = np.array([pose.x, pose.y, 0.0])
        chassis = self._robot.base_link
        static_links = self._robot.static_check_links
        blocked = False
        touching = False
        near = False
        for uid in nearby:
            mass = self._body_mass(uid)
            if 0.0 < mass <= self._push_mass:
                continue  # pushed aside by contact
            if mass == 0.0:
                # One query for every link; the links that do not count are skipped below.
                points = p.getClosestPoints(self._robot.body_id, uid, reach, physicsClientId=self._client)
            else:
                points = p.getClosestPoints(
                    self._robot.body_id, uid, reach, linkIndexA=chassis, physicsClientId=self._client
                )
            for point in points:
                if point[3] not in static_links:
                    continue
                normal = np.asarray(point[7])  # on B, pointing from B toward the robot
                if abs(normal[2]) > vertical:
                    continue
                distance = point[8]
                touching = touching or distance <= 0.0
                near = near or distance < near_zone
                offset = np.asarray(point[5]) - centre
                velocity = v * heading + w * np.array([-offset[1], offset[0], 0.0])
                closing = -float(velocity @ normal)  # speed toward B
                ahead = distance - closing * lookahead
                if closing > 0.0 and ahead < self._margin:
                    # Driving along a body at the margin (backing off beside it) is not driving into it: the
                    # closest point's normal jitters by a few degrees between steps, and that alone would hold
                    # the base for ever. Such a graze may go on down to the graze floor, never into contact.
                    speed = float(np.linalg.norm(velocity))
                    grazing = closing <= self._graze_ratio * speed and ahead > self._graze_floor
                    blocked = blocked or not grazing
        self._touching = touching
        self._near = near
        return blocked


def _clamp(value: float, limit: float) -> float:
    """``value`` limited to [-limit, limit] (plain floats: this runs every physics step)."""
    return -limit if value < -limit else limit if value > limit else value


class SimOdometry:
    """Wheel odometry that drifts; implements ``autotrans.interfaces.Odometry``.

    The error model (all magnitudes in BaseConfig): a fixed scale error on distance and on turn rate,
    drawn once per world (wheel radius, effective track width), plus random-walk noise whose variance
    grows with the distance driven and the angle turned, so the drift does not depend on the step rate.
    The pose starts at the origin of the ``odom`` frame, where the robot was spawned.
    """

    def __init__(self, robot: SimRobot, config: BaseConfig, rng: np.random.Generator, drift: float = 1.0) -> None:
        self._robot = robot
        self._config = config
        self._rng = rng
        # The disturbance profile scales every error term (0 = exact odometry, the ideal profile).
        self._drift = drift
        self._linear_scale = 1.0 + drift * config.odom_linear_scale_sigma * float(rng.standard_normal())
        self._angular_scale = 1.0 + drift * config.odom_angular_scale_sigma * float(rng.standard_normal())
        self._x = 0.0
        self._y = 0.0
        self._yaw = 0.0
        self._velocity = (0.0, 0.0)

    def pose(self) -> Pose2D:
        """The current odometry estimate, ``odom`` frame."""
        return Pose2D(float(self._x), float(self._y), wrap_angle(float(self._yaw)))

    def velocity(self) -> tuple[float, float]:
        """Measured forward speed (m/s) and turn rate (rad/s), with the scale errors."""
        return self._velocity

    def physics_step(self, dt: float) -> None:
        """Integrate one step of the true base motion, with the error model."""
        cfg = self._config
        v, w = self._robot.measured_velocity()
        distance = v * dt
        turn = w * dt
        noise = self._rng.standard_normal(2)  # always two draws, so the stream stays aligned with time
        distance = (
            distance * self._linear_scale + self._drift * cfg.odom_trans_noise * math.sqrt(abs(distance)) * noise[0]
        )
        turn_sigma = self._drift * math.sqrt(
            cfg.odom_rot_noise_per_trans**2 * abs(v * dt) + cfg.odom_rot_noise_per_rot**2 * abs(turn)
        )
        turn = turn * self._angular_scale + turn_sigma * noise[1]
        heading = self._yaw + turn / 2.0
        self._x += distance * math.cos(heading)
        self._y += distance * math.sin(heading)
        self._yaw += turn
        self._velocity = (v * self._linear_scale, w * self._angular_scale)
