"""The 2F-85-like parallel gripper on PyBullet; implements ``autotrans.interfaces.Gripper``.

Each pad rides a prismatic joint whose velocity motor moves it at half the closing speed,
force-limited at the commanded grip force. Once the fingers stop (on an object or at the limit: each
finger slower than ``sim.gripper_stopped_speed`` for ``sim.gripper_stopped_time``, or the opening
changing no faster than that over the same time, since fingers pressed on a tilted can jitter)
the motor is released and the commanded force is applied as a joint force every step: measured
here, a velocity motor blocked by contact squeezes with only about 30 N whatever its limit (the
solver does not converge to the limit at a slow target speed), while a joint force gives the
commanded normal force to within 1 %. The fingers keep that force, so an object slipping out lets
them close further, as a real gripper's do. A gear constraint with ratio
-1 keeps both pads at the same distance from the centre line: PyBullet ignores URDF <mimic>, and
without the gear the two opposing motors let the fingers wander together (bullet3 #2101).
Whether an object is held is then a matter of friction and force alone. From a close until the next
open the world's solver runs ``sim.grip_solver_iterations`` per step: at PyBullet's 50 the contacts of
a 10-15 g object squeezed at 100 N do not converge, and the residual kicks it out of the hand. An open
to a width moves the fingers (out or in) and holds them once the opening reaches it.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import pybullet as p

from autotrans.config import GripperConfig, SimConfig

if TYPE_CHECKING:
    from autotrans.sim.simulated_robot import SimRobot


class SimGripper:
    """Open, close with a force, read the width."""

    def __init__(self, robot: SimRobot, gripper: GripperConfig, sim: SimConfig) -> None:
        self._robot = robot
        self._config = gripper
        self._sim = sim
        self._world = robot.world
        self._client = robot.world.client
        self._body = robot.body_id
        self._joints = list(robot.finger_joints)
        left, right = self._joints
        self._gear = p.createConstraint(
            self._body,
            left,
            self._body,
            right,
            p.JOINT_GEAR,
            [0, 1, 0],
            [0, 0, 0],
            [0, 0, 0],
            physicsClientId=self._client,
        )
        p.changeConstraint(
            self._gear, gearRatio=-1.0, erp=sim.gear_erp, maxForce=sim.gear_max_force, physicsClientId=self._client
        )
        self._since_command = 0.0
        self._stopped_for = 0.0
        self._window_for = 0.0
        self._window_width = 0.0
        self._open_to: float | None = None
        self._open_direction = 1.0
        self._done = True
        self._force = 0.0
        self._squeezing = False
        self._drive(+1.0, sim.gripper_open_force)

    def open(self, width: float | None = None) -> None:
        """Open fully, or move the fingers to ``width`` (m) apart, at the finger speed."""
        self._force = 0.0
        self._world.set_solver_iterations(self._sim.solver_iterations)
        if width is None:
            self._drive(+1.0, self._sim.gripper_open_force)
            return
        target = min(max(float(width), 0.0), self._config.max_width)
        direction = +1.0 if self.width() < target else -1.0
        self._drive(direction, self._sim.gripper_open_force)
        self._open_to, self._open_direction = target, direction

    def close(self, force: float) -> None:
        """Close with at most ``force`` newtons per pad, clamped to the gripper's 20-235 N range."""
        self._force = min(max(float(force), self._config.min_force), self._config.max_force)
        # From here until the next open a light object may lie between the pads (sim.grip_solver_iterations).
        self._world.set_solver_iterations(self._sim.grip_solver_iterations)
        self._drive(-1.0, self._force)

    @property
    def force(self) -> float:
        """The grip force of the last close (0 after an open)."""
        return self._force

    def width(self) -> float:
        """Current opening between the pads' inner faces, metres."""
        states = p.getJointStates(self._body, self._joints, physicsClientId=self._client)
        # Joint limits are soft in Bullet by a fraction of a millimetre; report the physical range.
        return min(max(float(states[0][0] + states[1][0]), 0.0), self._config.max_width)

    def is_done(self) -> bool:
        """Whether the fingers have stopped since the last open or close (on contact or at a limit)."""
        return self._done

    def physics_step(self, dt: float) -> None:
        """Track whether the fingers have stopped; once a close has, squeeze with the grip force."""
        if self._squeezing:
            p.setJointMotorControlArray(
                self._body, self._joints, p.TORQUE_CONTROL, forces=[-self._force] * 2, physicsClientId=self._client
            )
        if self._done:
            return
        states = p.getJointStates(self._body, self._joints, physicsClientId=self._client)
        if self._open_to is not None and self._open_direction * (states[0][0] + states[1][0] - self._open_to) >= 0.0:
            # Wide enough: hold the fingers where they are.
            self._drive(0.0, self._sim.gripper_open_force)
            self._done = True
            return
        speed = max(abs(states[0][1]), abs(states[1][1]))
        self._since_command += dt
        self._stopped_for = self._stopped_for + dt if speed < self._sim.gripper_stopped_speed else 0.0
        # Fingers pressed on an object jitter (a few mm/s each way) without closing any further: the
        # opening's mean speed over the stopped time says they have stopped as well.
        width = float(states[0][0] + states[1][0])
        self._window_for += dt
        settled = False
        if self._window_for >= self._sim.gripper_stopped_time - 1e-9:
            settled = abs(width - self._window_width) <= self._sim.gripper_stopped_speed * self._window_for
            self._window_width, self._window_for = width, 0.0
        # A few steps in, the motors have had the chance to start moving; a finger still then has stopped.
        started = self._since_command > self._sim.gripper_start_steps * dt
        if started and (self._stopped_for >= self._sim.gripper_stopped_time or settled):
            self._done = True
            if self._force > 0.0:
                # Release the velocity motor; from the next step on the grip force acts as a joint force.
                p.setJointMotorControlArray(
                    self._body,
                    self._joints,
                    p.VELOCITY_CONTROL,
                    targetVelocities=[0.0, 0.0],
                    forces=[0.0, 0.0],
                    physicsClientId=self._client,
                )
                self._squeezing = True

    def _drive(self, direction: float, force: float) -> None:
        speed = direction * self._config.finger_speed / 2.0
        p.setJointMotorControlArray(
            self._body,
            self._joints,
            p.VELOCITY_CONTROL,
            targetVelocities=[speed, speed],
            forces=[force, force],
            physicsClientId=self._client,
        )
        self._since_command = 0.0
        self._stopped_for = 0.0
        self._window_for = 0.0
        self._window_width = self.width()
        self._open_to = None
        self._done = False
        self._squeezing = False
