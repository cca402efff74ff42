"""The UR10's trajectory controller on PyBullet; implements ``autotrans.interfaces.Arm``.

A trajectory is followed by interpolating its waypoints linearly, one reference per physics step.
Each step the joints' velocity motors (torque-limited by ArmConfig's efforts) get the reference
speed plus a gain times the position error, clipped to the joint speed limits: PyBullet's own
position control overshoots the speed limits while it catches up after a fast start (measured
15 % over), this does not. Segments that would need more than a joint's speed limit are
stretched in time. Between trajectories the arm holds still under PyBullet's position control.

A trajectory is done when its reference has ended and the arm has settled there: every joint within
``SimConfig.arm_goal_tolerance`` of the last waypoint and slower than ``arm_settle_velocity``; or
when ``arm_settle_time`` has passed since the reference ended (the arm blocked by contact, say).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import pybullet as p

from autotrans.config import ArmConfig, SimConfig
from autotrans.interfaces import JointState, JointTrajectory

if TYPE_CHECKING:
    from autotrans.sim.simulated_robot import SimRobot


class SimArm:
    """Joint-trajectory following within the velocity limits."""

    def __init__(self, robot: SimRobot, arm: ArmConfig, sim: SimConfig) -> None:
        self._robot = robot
        self._sim = sim
        self._client = robot.world.client
        self._joints = list(robot.arm_joints)
        self._max_velocity = np.asarray(arm.max_velocity, dtype=float)
        self._lower = np.asarray(arm.joint_min, dtype=float)
        self._upper = np.asarray(arm.joint_max, dtype=float)
        self._forces = list(arm.max_effort)
        self._times = np.zeros(1)
        self._positions = self.joint_state().positions.reshape(1, -1)
        self._done = True
        self._hold(self._positions[0])

    def joint_state(self) -> JointState:
        """Current joint positions (rad) and velocities (rad/s)."""
        states = p.getJointStates(self._robot.body_id, self._joints, physicsClientId=self._client)
        return JointState(np.array([s[0] for s in states]), np.array([s[1] for s in states]))

    def follow(self, trajectory: JointTrajectory) -> None:
        """Start following ``trajectory`` from where the arm is now; replaces any trajectory in progress.

        The waypoints' times count from now. Positions are clipped to the joint limits, and each
        segment is stretched where it would be faster than a joint's speed limit.
        """
        positions = np.clip(np.asarray(trajectory.positions, dtype=float), self._lower, self._upper)
        if positions.shape[1] != len(self._joints):
            raise ValueError(f"trajectory has {positions.shape[1]} joints, the arm has {len(self._joints)}")
        start = self.joint_state().positions
        waypoints = np.vstack([start, positions])
        asked = np.diff(np.concatenate([[0.0], trajectory.times]))
        needed = np.max(np.abs(np.diff(waypoints, axis=0)) / self._max_velocity, axis=1)
        durations = np.maximum(asked, needed)
        # A waypoint at t = 0 that equals the start adds nothing; keep times strictly increasing anyway.
        durations = np.maximum(durations, 1e-6)
        now = self._robot.world.clock.now()
        self._times = now + np.concatenate([[0.0], np.cumsum(durations)])
        self._positions = waypoints
        self._done = False

    def is_done(self) -> bool:
        """Whether the last trajectory's reference has ended and the arm has settled (or the settle time ran out)."""
        return self._done

    def cancel(self) -> None:
        """Stop where the arm is and hold there."""
        here = self.joint_state().positions
        self._times = np.array([self._robot.world.clock.now()])
        self._positions = here.reshape(1, -1)
        self._done = True
        self._hold(here)

    @property
    def end_time(self) -> float:
        """Simulated time at which the current trajectory's reference reaches its last waypoint."""
        return float(self._times[-1])

    def reference(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """The reference joint positions and velocities at simulated time ``t``."""
        times, positions = self._times, self._positions
        if t >= times[-1] or len(times) == 1:
            return positions[-1].copy(), np.zeros(positions.shape[1])
        if t <= times[0]:
            return positions[0].copy(), np.zeros(positions.shape[1])
        i = int(np.searchsorted(times, t, side="right")) - 1
        span = times[i + 1] - times[i]
        fraction = (t - times[i]) / span
        velocity = (positions[i + 1] - positions[i]) / span
        return positions[i] + fraction * (positions[i + 1] - positions[i]), velocity

    def physics_step(self, dt: float) -> None:
        """Send this step's velocity command to the joint motors, or finish the trajectory."""
        if self._done:
            return  # the hold set when it finished stays in force
        now = self._robot.world.clock.now()
        state = self.joint_state()
        if now >= self._times[-1]:
            error = np.max(np.abs(state.positions - self._positions[-1]))
            speed = np.max(np.abs(state.velocities))
            settled = error < self._sim.arm_goal_tolerance and speed < self._sim.arm_settle_velocity
            if settled or now >= self._times[-1] + self._sim.arm_settle_time:
                self._done = True
                self._hold(self._positions[-1])
                return
        position, velocity = self.reference(now)
        command = velocity + self._sim.arm_tracking_gain * (position - state.positions)
        command = np.clip(command, -self._max_velocity, self._max_velocity)
        p.setJointMotorControlArray(
            self._robot.body_id,
            self._joints,
            p.VELOCITY_CONTROL,
            targetVelocities=list(command),
            forces=self._forces,
            physicsClientId=self._client,
        )

    def _hold(self, position: np.ndarray) -> None:
        count = len(self._joints)
        p.setJointMotorControlArray(
            self._robot.body_id,
            self._joints,
            p.POSITION_CONTROL,
            targetPositions=list(position),
            targetVelocities=[0.0] * count,
            forces=self._forces,
            positionGains=[self._sim.arm_hold_gain] * count,
            velocityGains=[self._sim.arm_hold_velocity_gain] * count,
            physicsClientId=self._client,
        )
