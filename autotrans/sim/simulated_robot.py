"""The simulated mobile manipulator: the URDF in a World, and every port except the sensors.

``SimRobot`` implements ``autotrans.interfaces.Robot``; its ``lidar`` and ``cameras`` are attached
later with ``attach_sensors`` by the sensor code. Collision groups keep the contact pairs few:
the chassis, the basket, the arm and the hand all collide with the world's dynamic and static
bodies (PyBullet's filter groups 1 and 2), the arm and the hand with the chassis and the basket
but not with each other, and the base's envelope does not touch the ground (it is carried by
planar joints, see ``autotrans.sim.base``).
"""

from __future__ import annotations

import math
import tempfile
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pybullet as p

from autotrans.config import Config
from autotrans.errors import InputError
from autotrans.interfaces import DepthCamera, Lidar, Pose2D, wrap_angle
from autotrans.sim import urdf
from autotrans.sim.arm import SimArm
from autotrans.sim.base import SimBase, SimOdometry
from autotrans.sim.clock import SimClock
from autotrans.sim.frames import pose_to_matrix
from autotrans.sim.gripper import SimGripper

if TYPE_CHECKING:
    from autotrans.sim.world import World

# Collision filter groups (bit masks). PyBullet puts dynamic bodies in group 1 and static (mass 0) bodies in
# group 2, both with a mask that takes every other group; the robot's links use groups above those two.
_ENVIRONMENT = 1 | 2
_BODY = 4
_ARM = 8
_HAND = 16


class SimRobot:
    """The robot in a World.

    Attributes:
        clock: the world's clock.
        base: velocity commands and collision reporting.
        odometry: drifting wheel odometry.
        arm: the UR10's trajectory controller.
        gripper: the parallel gripper.
        lidar: set by ``attach_sensors``.
        cameras: set by ``attach_sensors``; by name ("left", "right", "hand", say).
        body_id: the robot's PyBullet body.
    """

    def __init__(self, world: World, pose: Pose2D) -> None:
        if world.has_robot:
            raise InputError("world: a robot is already spawned; build a new World for another robot")
        world.has_robot = True
        self.world = world
        config = world.config
        client = world.client
        self.body_id: int = self._load(config)
        self._links: dict[str, int] = {p.getBodyInfo(self.body_id, physicsClientId=client)[0].decode(): -1}
        joints: dict[str, int] = {}
        for index in range(p.getNumJoints(self.body_id, physicsClientId=client)):
            info = p.getJointInfo(self.body_id, index, physicsClientId=client)
            joints[info[1].decode()] = index
            self._links[info[12].decode()] = index
        self.planar_joints = [joints[name] for name in urdf.PLANAR_JOINTS]
        self.arm_joints = [joints[name] for name in urdf.ARM_JOINTS]
        self.finger_joints = [joints[name] for name in urdf.FINGER_JOINTS]
        self.base_link = self._links[urdf.BASE_LINK]
        # The links the base's stop check watches against static bodies (the chassis also against dynamic ones).
        self.static_check_links: frozenset[int] = frozenset(
            self._links[name] for name in (*urdf.BODY_LINKS, *urdf.ARM_LINKS, *urdf.HAND_LINKS)
        )
        self.ignored_bodies: set[int] = {self.body_id, world.ground_id}
        self._configure_contacts()

        for index, value in zip(self.planar_joints, (pose.x, pose.y, pose.yaw), strict=True):
            p.resetJointState(self.body_id, index, value, physicsClientId=client)
        for index, value in zip(self.arm_joints, config.arm.home, strict=True):
            p.resetJointState(self.body_id, index, value, physicsClientId=client)
        for index in self.finger_joints:
            p.resetJointState(self.body_id, index, config.gripper.max_width / 2, physicsClientId=client)

        self.clock: SimClock = world.clock
        length, width, _ = config.robot.base_size
        self.base = SimBase(self, config.base, config.sim, corner_radius=math.hypot(length / 2, width / 2))
        self.odometry = SimOdometry(
            self, config.base, world.rng("odometry"), drift=config.disturbances.active().odometry_drift
        )
        self.arm = SimArm(self, config.arm, config.sim)
        self.gripper = SimGripper(self, config.gripper, config.sim)
        self.lidar: Lidar | None = None
        self.cameras: Mapping[str, DepthCamera] = {}
        world.add_physics_callback(self._physics_step)

    def _load(self, config: Config) -> int:
        """Load the committed URDF, or, when the config changes the model, one generated for it."""
        flags = p.URDF_USE_SELF_COLLISION | p.URDF_USE_SELF_COLLISION_EXCLUDE_PARENT | p.URDF_USE_INERTIA_FROM_FILE
        committed = urdf.urdf_path()
        text = urdf.build_urdf(config)
        if committed.is_file() and committed.read_text(encoding="utf-8") == text:
            return p.loadURDF(str(committed), useFixedBase=True, flags=flags, physicsClientId=self.world.client)
        with tempfile.TemporaryDirectory(prefix="autotrans-robot-") as folder:
            path = urdf.write_urdf(config, Path(folder) / urdf.URDF_NAME)
            return p.loadURDF(str(path), useFixedBase=True, flags=flags, physicsClientId=self.world.client)

    def _configure_contacts(self) -> None:
        client = self.world.client
        groups = {name: (_BODY, _ENVIRONMENT | _ARM | _HAND) for name in urdf.BODY_LINKS}
        groups.update({name: (_ARM, _ENVIRONMENT | _BODY) for name in urdf.ARM_LINKS})
        groups.update({name: (_HAND, _ENVIRONMENT | _BODY) for name in urdf.HAND_LINKS})
        for name, (group, mask) in groups.items():
            p.setCollisionFilterGroupMask(self.body_id, self._links[name], group, mask, physicsClientId=client)
        # The shoulder pillar stands on the arm's base disc: touching by construction.
        p.setCollisionFilterPair(
            self.body_id, self.body_id, self._links["arm_base"], self._links["shoulder"], 0, physicsClientId=client
        )
        self.treat_as_ground(self.world.ground_id)
        for name in urdf.FINGER_LINKS:
            p.changeDynamics(
                self.body_id,
                self._links[name],
                lateralFriction=self.world.config.sim.pad_friction,
                frictionAnchor=1,
                physicsClientId=client,
            )
        # No air drag on the robot: its motions are commanded.
        for index in self._links.values():
            p.changeDynamics(self.body_id, index, linearDamping=0.0, angularDamping=0.0, physicsClientId=client)

    def treat_as_ground(self, body_id: int) -> None:
        """Let the base's envelope rest on ``body_id`` (a floor slab, say): no contact, and no collision reports."""
        p.setCollisionFilterPair(body_id, self.body_id, -1, self.base_link, 0, physicsClientId=self.world.client)
        self.ignored_bodies.add(body_id)

    def attach_sensors(self, lidar: Lidar, cameras: Mapping[str, DepthCamera]) -> None:
        """Attach the lidar and the depth cameras (made by the sensor code)."""
        self.lidar = lidar
        self.cameras = dict(cameras)

    # ------------------------------------------------------------------ stepping

    def _physics_step(self, dt: float) -> None:
        self.base.physics_step(dt)
        self.arm.physics_step(dt)
        self.gripper.physics_step(dt)
        self.odometry.physics_step(dt)

    # ------------------------------------------------------------------ ground truth

    @property
    def collision_count(self) -> int:
        """How many times the base had to stop against an obstacle (ground truth)."""
        return self.base.collision_count

    def base_pose(self) -> Pose2D:
        """The base's true pose in the world frame."""
        states = p.getJointStates(self.body_id, self.planar_joints, physicsClientId=self.world.client)
        return Pose2D(float(states[0][0]), float(states[1][0]), wrap_angle(float(states[2][0])))

    def measured_velocity(self) -> tuple[float, float]:
        """The base's true forward speed (m/s) and turn rate (rad/s), from the planar joints."""
        states = p.getJointStates(self.body_id, self.planar_joints, physicsClientId=self.world.client)
        yaw = states[2][0]
        return states[0][1] * math.cos(yaw) + states[1][1] * math.sin(yaw), states[2][1]

    def base_matrix(self) -> np.ndarray:
        """The 4x4 world pose of the base frame (origin on the floor under the base centre)."""
        return self.link_matrix(urdf.BASE_LINK)

    def link_matrix(self, link: str) -> np.ndarray:
        """The 4x4 world pose of the named link's frame, e.g. "base", "tool0", "left_camera".

        Raises:
            KeyError: when there is no link of that name (``link_names()`` lists them).
        """
        if link not in self._links:
            raise KeyError(f"no link {link!r}; links: {', '.join(self._links)}")
        index = self._links[link]
        client = self.world.client
        if index == -1:
            position, quaternion = p.getBasePositionAndOrientation(self.body_id, physicsClientId=client)
        else:
            state = p.getLinkState(self.body_id, index, computeForwardKinematics=True, physicsClientId=client)
            position, quaternion = state[4], state[5]
        return pose_to_matrix(position, quaternion)

    def link_index(self, link: str) -> int:
        """PyBullet's index of the named link (-1 for the root)."""
        return self._links[link]

    def link_names(self) -> list[str]:
        """Every link of the model, root first."""
        return list(self._links)
