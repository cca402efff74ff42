"""The navigation executive: move_base's state machine, stepped once per control period.

A re-implementation of ROS move_base (``move_base/src/move_base.cpp``, noetic), written here because
no maintained Python library does it. It never blocks: :meth:`MoveBase.step` runs one cycle of
``executeCycle`` with the current time, pose estimate and measured velocity, and returns the velocity
to command. The global planner is called synchronously inside the cycle that needs a plan (planning
takes wall time, not simulated time), where move_base runs it in its own thread.

States and transitions, as move_base (``planner_frequency`` 0: plan once per goal):

- PLANNING: ask the planner for a path from the pose estimate to the goal. On success the path goes
  to the controller (its ``reset()``, move_base's ``setPlan``) and the state is CONTROLLING. A
  failure is retried (every ``planner_retry_period_s``) until ``planner_patience_s`` has passed since
  PLANNING began; then CLEARING, triggered by planning. A goal off the map aborts at once (no
  recovery can move the map's edge; move_base would spend its recoveries first).
- CONTROLLING: the goal is reached when the controller says so (its goal tolerances): SUCCEEDED.
  Otherwise the controller computes a command. A valid command is sent and marks the last valid
  control. An invalid one stops the robot and goes back to PLANNING (a new plan) while less than
  ``controller_patience_s`` has passed since the last valid control, else CLEARING, triggered by
  control. With ``replan_on_blocked_path`` a path that runs through an obstacle of the local costmap
  (an inscribed cell, or nearer than the robot's inscribed radius less ``blocked_path_tolerance`` to a
  lethal one) within ``blocked_path_lookahead`` metres ahead also means a new plan (Nav2 replans so; move_base
  waits for the controller to fail). With ``oscillation_timeout_s`` > 0, not moving
  ``oscillation_distance`` within that time also means CLEARING. With ``max_controller_replans``, that many
  controller failures replanned within ``controller_patience_s`` mean CLEARING at the next one (ours:
  move_base replans each failure for as long as valid commands come in between).
  A plan with a staged approach (a path with a ``staging_index``, see
  :mod:`~autotrans.skills.navigation.approach`) is followed in two legs, as one plan: to the staging pose
  with the goal's heading, then the straight drive in; a path with an ``end`` pose ends there.
- CLEARING: run the next recovery behaviour, then PLANNING (a new plan). The behaviours are
  move_base's default list: clear the costmap (conservative reset), rotate in place 360 degrees,
  clear the costmap (aggressive reset), rotate again. When none is left, the goal is ABORTED with the
  cause: the last planning error, CONTROLLER_FAILED or OSCILLATING. The recovery index starts again
  at the first behaviour once the step that failed works again (a plan found after a planning
  trigger, a valid command after a control trigger, motion after an oscillation trigger).

With stall settings (ours), a base that is commanded to move but whose measured velocity shows no motion
for the stall timeout is stalled: held by something no sensor sees (a can lying below the lidar, beside the
chassis where the cameras do not look). Following a plan, that starts the recoveries at once (trigger
OSCILLATION) instead of after the 30 s oscillation timeout; a rotation or back-up that stalls ends, and the
next behaviour runs. Nav2's progress checker watches for the same lack of motion.

With back-up settings, a back-up recovery (Nav2's BackUp: straight back a short distance, slowly,
stopping short of an obstacle on the local costmap) follows the first rotation.

Both resets clear the local window but a square around the robot, as move_base's ClearCostmapRecovery:
``conservative_reset_dist`` wide (3 m) for the conservative reset, four circumscribed radii for the
aggressive one. The obstacles beside the robot stay, so the rotation that follows checks against them.
The in-place rotation is RotateRecovery's: speed
``sqrt(2 * a * remaining)`` clipped to the local planner's in-place rotation speeds (RotateRecovery
reads min_in_place_vel_theta, max_vel_theta and acc_lim_theta from it), done when it
has turned past half a turn and come back within ``rotate_yaw_tolerance`` of the start heading;
it stops early when the footprint would touch a cell of the local costmap at the controller's collision
threshold at a heading still to come (unknown cells do not stop it: the lidar does not see behind the robot).

Plans are counted per goal (the paper's navigation metric is 1 / plans), each with the reason it
was needed: INITIAL, CONTROLLER_FAILED, BLOCKED_PATH or AFTER_RECOVERY.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from autotrans.config import MoveBaseConfig
from autotrans.interfaces import Pose2D, wrap_angle
from autotrans.skills.navigation.grid import INSCRIBED_INFLATED_OBSTACLE, LETHAL_OBSTACLE, NO_INFORMATION, Costmap


class NavigationStatus(enum.Enum):
    """Where a navigation goal stands (actionlib's goal states that matter here)."""

    IDLE = "IDLE"
    ACTIVE = "ACTIVE"
    SUCCEEDED = "SUCCEEDED"
    ABORTED = "ABORTED"
    PREEMPTED = "PREEMPTED"

    @property
    def finished(self) -> bool:
        """Whether the goal has ended (reached, given up or cancelled)."""
        return self in (NavigationStatus.SUCCEEDED, NavigationStatus.ABORTED, NavigationStatus.PREEMPTED)


class NavigationError(enum.IntEnum):
    """Why a goal was aborted (0 while it is not)."""

    NONE = 0
    NO_PLAN = 1
    START_OFF_MAP = 2
    GOAL_OFF_MAP = 3
    START_IN_OBSTACLE = 4
    GOAL_IN_OBSTACLE = 5
    CONTROLLER_FAILED = 6
    OSCILLATING = 7


class PlanReason(enum.Enum):
    """Why a plan was made for the goal."""

    INITIAL = "initial"
    CONTROLLER_FAILED = "controller failed"
    BLOCKED_PATH = "blocked path"
    AFTER_RECOVERY = "after recovery"


class PlanFailure(Exception):
    """Raised by a :class:`Planner` that finds no path: a code of :class:`NavigationError` and a message."""

    def __init__(self, code: NavigationError, message: str) -> None:
        super().__init__(message)
        self.code = code
        self.message = message


# --------------------------------------------------------------------------------------------------
# What the executive drives (the global planner, the local planner, the local costmap)
# --------------------------------------------------------------------------------------------------


class PlannedPath(Protocol):
    """A global path: (N, 2) world points, start first, goal last, and its length."""

    @property
    def points(self) -> np.ndarray:
        """(N, 2) world points."""
        ...

    @property
    def length(self) -> float:
        """Length in metres."""
        ...


class Planner(Protocol):
    """Plans a path from the robot's pose to the goal; raises :class:`PlanFailure` when there is none."""

    def __call__(self, start: Pose2D, goal: Pose2D) -> PlannedPath:
        """The path from ``start`` to ``goal``."""
        ...


class ControllerCommand(Protocol):
    """What the local planner returns: a velocity and whether a valid trajectory gave it."""

    @property
    def linear(self) -> float:
        """Forward speed (m/s)."""
        ...

    @property
    def angular(self) -> float:
        """Turn rate (rad/s)."""
        ...

    @property
    def valid(self) -> bool:
        """Whether a valid trajectory was found."""
        ...

    @property
    def reason(self) -> str:
        """Why not, when it is not valid."""
        ...


class Controller(Protocol):
    """The local planner (base_local_planner's interface as move_base uses it)."""

    def compute_velocity(
        self,
        pose: Pose2D,
        velocity: tuple[float, float],
        path: np.ndarray,
        costmap: Costmap,
        goal_yaw: float | None = None,
    ) -> ControllerCommand:
        """The command that follows ``path`` from ``pose`` on ``costmap`` and ends facing ``goal_yaw``.

        A path of points carries no heading (a ROS plan's last pose does), so the goal's is passed along.
        """
        ...

    def goal_reached(self, pose: Pose2D, velocity: tuple[float, float], goal: Pose2D) -> bool:
        """Whether the robot is at the goal within the controller's tolerances."""
        ...

    def reset(self) -> None:
        """Forget the state kept for the last path (a new plan begins)."""
        ...


class ClearableCostmap(Protocol):
    """The local costmap as the executive sees it: read, and clear in a recovery."""

    def costmap(self) -> Costmap:
        """The current window."""
        ...

    def clear(self, keep: tuple[float, float, float] | None = None) -> None:
        """Forget the obstacles seen, but those inside the square ``keep`` = (x, y, width) (None: all)."""
        ...


# --------------------------------------------------------------------------------------------------
# The state machine
# --------------------------------------------------------------------------------------------------


class _State(enum.Enum):
    PLANNING = "planning"
    CONTROLLING = "controlling"
    CLEARING = "clearing"


class _Trigger(enum.Enum):
    PLANNING = "planning"
    CONTROLLING = "controlling"
    OSCILLATION = "oscillation"


class Recovery(enum.Enum):
    """move_base's default recovery behaviours."""

    CONSERVATIVE_RESET = "conservative reset"
    ROTATE = "rotate"
    AGGRESSIVE_RESET = "aggressive reset"
    BACK_UP = "back up"


#: move_base's loadDefaultRecoveryBehaviors, in order; the rotations only when clearing_rotation_allowed.
DEFAULT_RECOVERIES = (Recovery.CONSERVATIVE_RESET, Recovery.ROTATE, Recovery.AGGRESSIVE_RESET, Recovery.ROTATE)


@dataclass(frozen=True)
class BackUpSettings:
    """Nav2's BackUp behaviour: drive straight back ``distance`` at ``speed``, stopping short of an obstacle.

    Attributes:
        distance: how far to back up (m).
        speed: the backing speed (m/s, positive).
        timeout_s: simulated seconds after which it stops, however far it got.
        check_step: spacing of the footprint checks along the way back (m).
    """

    distance: float
    speed: float
    timeout_s: float
    check_step: float


@dataclass(frozen=True)
class StallSettings:
    """When a base commanded to move counts as stalled (held by something no sensor sees).

    Attributes:
        timeout_s: how long (simulated s) the base must fail to move before it is stalled.
        command_linear: a command faster than this forward speed (m/s) asks the base to move.
        command_angular: a command faster than this turn rate (rad/s) asks the base to move.
        fraction: the base does not move while its measured speed and turn rate are both below this fraction
            of the command's (at least of the two thresholds above).
    """

    timeout_s: float
    command_linear: float
    command_angular: float
    fraction: float


@dataclass(frozen=True)
class Command:
    """One cycle's output: the velocity to send and the goal's status after the cycle."""

    linear: float
    angular: float
    status: NavigationStatus


@dataclass(frozen=True)
class PlanRecord:
    """One plan made for the goal: why, when (simulated s), and its length (m)."""

    reason: PlanReason
    time: float
    length: float


@dataclass
class _BackingUp:
    """A back-up recovery in progress."""

    start: Pose2D
    started: float


@dataclass
class _Rotation:
    """A RotateRecovery in progress."""

    start_yaw: float
    last_yaw: float
    started: float
    turned: float = 0.0
    past_half: bool = False


class MoveBase:
    """move_base: plan, follow, replan when the controller fails, recover, abort (see the module docstring).

    Args:
        planner: the global planner.
        controller: the local planner.
        local_costmap: the local costmap (read by the blocked-path and rotation checks, cleared by recoveries).
        config: the executive's parameters.
        footprint: (K, 2) the robot's footprint polygon in the base frame (checked while rotating in place).
        max_rotation_speed: fastest in-place rotation (rad/s), the local planner's max_vel_theta.
        rotation_acceleration: angular acceleration limit (rad/s^2), the local planner's acc_lim_theta.
        min_rotation_speed: slowest in-place rotation (rad/s), the local planner's min_in_place_vel_theta.
        collision_cost: the footprint over a cell of this cost or more collides (the local planner's
            lethal_cost_threshold), in the rotate recovery's check.
        path_clearance: a path point nearer than this to a lethal cell of the local costmap blocks the path
            (m): the robot's inscribed radius less ``blocked_path_tolerance``; 0 checks the costs only.
        max_controller_replans: controller failures replanned within ``controller_patience_s`` before the
            recoveries start (ours); None: no bound, as move_base.
        back_up: when given, a back-up recovery (Nav2's BackUp) follows the first rotation: a base whose
            corners would sweep into what lies ahead (a pile it worked at) can neither turn nor drive on.
        last_resort: when given, called (pose, goal) once the recoveries are spent, before the goal is aborted; True
            when it opened a way out (see :mod:`~autotrans.skills.navigation.escape`): then one more plan, once
            per goal.
        stall: when given, a base that does not move while commanded to (held by something no sensor sees)
            starts the recoveries at once, and a rotation or back-up that does not move ends (ours).
    """

    def __init__(
        self,
        planner: Planner,
        controller: Controller,
        local_costmap: ClearableCostmap,
        config: MoveBaseConfig,
        footprint: np.ndarray,
        max_rotation_speed: float,
        rotation_acceleration: float,
        min_rotation_speed: float = 0.0,
        collision_cost: int = LETHAL_OBSTACLE,
        path_clearance: float = 0.0,
        max_controller_replans: int | None = None,
        back_up: BackUpSettings | None = None,
        stall: StallSettings | None = None,
        last_resort: Callable[[Pose2D, Pose2D], bool] | None = None,
    ) -> None:
        self.planner = planner
        self.last_resort = last_resort
        self.controller = controller
        self.local_costmap = local_costmap
        self.config = config
        self.footprint = np.asarray(footprint, dtype=float).reshape(-1, 2)
        if len(self.footprint) < 3:
            raise ValueError("the footprint needs at least three corners")
        self._circumscribed_radius = float(np.hypot(self.footprint[:, 0], self.footprint[:, 1]).max())
        self._outlines: dict[float, np.ndarray] = {}
        self.max_rotation_speed = max_rotation_speed
        self.rotation_acceleration = rotation_acceleration
        self.min_rotation_speed = min(min_rotation_speed, max_rotation_speed)
        self.collision_cost = collision_cost
        self.path_clearance = max(path_clearance, 0.0)
        self.max_controller_replans = max_controller_replans
        recoveries = list(DEFAULT_RECOVERIES)
        if back_up is not None:
            recoveries.insert(recoveries.index(Recovery.ROTATE) + 1, Recovery.BACK_UP)
        self.back_up = back_up
        self.stall = stall
        self._last_command = (0.0, 0.0)
        self._unmoved_since: float | None = None  # since when the base has not moved although commanded to
        self.recoveries: tuple[Recovery, ...] = tuple(
            r for r in recoveries if config.clearing_rotation_allowed or r != Recovery.ROTATE
        )
        self._backing_up: _BackingUp | None = None
        self._status = NavigationStatus.IDLE
        self._goal: Pose2D | None = None
        self._path: PlannedPath | None = None
        self._plans: list[PlanRecord] = []
        self._error = NavigationError.NONE
        self._message = ""
        self._rotation: _Rotation | None = None
        self._reset_goal_state(0.0, None)

    # -- the goal ----------------------------------------------------------------------------------

    @property
    def status(self) -> NavigationStatus:
        """The current goal's status (IDLE before the first goal)."""
        return self._status

    @property
    def goal(self) -> Pose2D | None:
        """The current (or last) goal."""
        return self._goal

    @property
    def error(self) -> NavigationError:
        """Why the goal was aborted; NONE otherwise."""
        return self._error

    @property
    def message(self) -> str:
        """What happened last, in words (why it aborted, or what it does now)."""
        return self._message

    @property
    def path(self) -> PlannedPath | None:
        """The plan being followed."""
        return self._path

    @property
    def plans(self) -> tuple[PlanRecord, ...]:
        """Every plan made for the current goal, in order."""
        return tuple(self._plans)

    @property
    def plan_reasons(self) -> tuple[PlanReason, ...]:
        """Why each plan for the current goal was made."""
        return tuple(record.reason for record in self._plans)

    def start(self, goal: Pose2D, now: float, pose: Pose2D | None = None) -> None:
        """Take a new goal (replacing any goal in progress, as move_base's preemption by a new goal).

        Args:
            goal: where to go, map frame.
            now: the current time (simulated s).
            pose: the current pose estimate, where the oscillation check starts from.
        """
        self._goal = goal
        self._status = NavigationStatus.ACTIVE
        self._path = None
        self._plans = []
        self._error = NavigationError.NONE
        self._message = "planning"
        self._reset_goal_state(now, pose)
        self.controller.reset()

    def cancel(self) -> None:
        """Give up the goal in progress (PREEMPTED); the caller stops the base."""
        if self._status == NavigationStatus.ACTIVE:
            self._status = NavigationStatus.PREEMPTED
            self._message = "cancelled"
            self._rotation = None
            self._backing_up = None

    def _reset_goal_state(self, now: float, pose: Pose2D | None) -> None:
        self._state = _State.PLANNING
        self._reason = PlanReason.INITIAL
        self._trigger = _Trigger.PLANNING
        self._recovery_index = 0
        self._rotation = None
        self._backing_up = None
        self._last_command = (0.0, 0.0)
        self._unmoved_since = None
        self._last_valid_plan = now  # when PLANNING began (planner patience)
        self._last_valid_control = now  # controller patience
        self._next_planning_attempt = now
        self._last_planning_error = NavigationError.NO_PLAN
        self._last_oscillation_reset = now
        self._oscillation_pose = pose
        self._progress = 0  # index of the leg's point nearest the robot
        self._legs: list[tuple[np.ndarray, Pose2D]] = []
        self._leg = 0
        self._failure_replans: list[float] = []  # when the controller's failures were replanned
        self._end_replanned: list[Pose2D] = []  # plan ends whose footprint was found blocked
        self._checked: Costmap | None = None  # the local costmap the path was last checked against
        self._last_resort_used = False

    # -- one cycle ---------------------------------------------------------------------------------

    def step(self, now: float, pose: Pose2D, velocity: tuple[float, float]) -> Command:
        """Run one control cycle: returns the velocity to command and the goal's status.

        Args:
            now: the current time (simulated s).
            pose: the pose estimate (map frame).
            velocity: the measured forward speed and turn rate.
        """
        if self._status != NavigationStatus.ACTIVE or self._goal is None:
            return self._stop()
        self._watch_stall(now, velocity)
        command = self._cycle(now, pose, velocity)
        self._last_command = (command.linear, command.angular)
        return command

    def _cycle(self, now: float, pose: Pose2D, velocity: tuple[float, float]) -> Command:
        self._check_oscillation_progress(now, pose)
        if self._state == _State.CLEARING:
            return self._clear(now, pose)
        if self._state == _State.PLANNING:
            if not self._plan(now, pose):
                return self._stop()
        return self._control(now, pose, velocity)

    def _watch_stall(self, now: float, velocity: tuple[float, float]) -> None:
        """Note since when the base has not moved although the last command asked it to."""
        settings = self.stall
        if settings is None:
            return
        linear, angular = self._last_command
        asked = abs(linear) > settings.command_linear or abs(angular) > settings.command_angular
        moving = abs(velocity[0]) > settings.fraction * max(abs(linear), settings.command_linear) or abs(
            velocity[1]
        ) > settings.fraction * max(abs(angular), settings.command_angular)
        if asked and not moving:
            if self._unmoved_since is None:
                self._unmoved_since = now
        else:
            self._unmoved_since = None

    def _stalled(self, now: float) -> bool:
        """Whether the base has not moved for the stall timeout although commanded to (then the watch restarts)."""
        if self.stall is None or self._unmoved_since is None or now - self._unmoved_since < self.stall.timeout_s:
            return False
        self._unmoved_since = None
        return True

    def _stop(self) -> Command:
        return Command(0.0, 0.0, self._status)

    def _check_oscillation_progress(self, now: float, pose: Pose2D) -> None:
        if self._oscillation_pose is None:
            self._oscillation_pose = pose
        if pose.distance_to(self._oscillation_pose) >= self.config.oscillation_distance:
            self._last_oscillation_reset = now
            self._oscillation_pose = pose
            if self._trigger == _Trigger.OSCILLATION:
                self._recovery_index = 0

    def _enter_planning(self, now: float, reason: PlanReason) -> None:
        self._state = _State.PLANNING
        self._reason = reason
        self._last_valid_plan = now
        self._next_planning_attempt = now

    def _enter_clearing(self, trigger: _Trigger) -> None:
        self._state = _State.CLEARING
        self._trigger = trigger

    def _plan(self, now: float, pose: Pose2D) -> bool:
        """Try for a plan; True when there is one to follow now."""
        assert self._goal is not None
        if now + 1e-9 < self._next_planning_attempt:
            return False
        self._next_planning_attempt = now + self.config.planner_retry_period_s
        try:
            path = self.planner(pose, self._goal)
        except PlanFailure as failure:
            self._last_planning_error = failure.code
            self._message = failure.message
            if failure.code == NavigationError.GOAL_OFF_MAP:
                self._abort(failure.code, failure.message)
            elif now > self._last_valid_plan + self.config.planner_patience_s:
                self._enter_clearing(_Trigger.PLANNING)
            return False
        self._plans.append(PlanRecord(self._reason, now, float(path.length)))
        self._path = path
        self._legs = path_legs(path, self._goal)
        self._leg = 0
        self._progress = 0
        self._checked = None
        self.controller.reset()
        self._state = _State.CONTROLLING
        staged = ", staged approach" if len(self._legs) > 1 else ""
        self._message = f"following plan {len(self._plans)} ({self._reason.value}, {path.length:.1f} m{staged})"
        if self._trigger == _Trigger.PLANNING:
            self._recovery_index = 0
        return True

    def _control(self, now: float, pose: Pose2D, velocity: tuple[float, float]) -> Command:
        assert self._goal is not None and self._path is not None
        points, target = self._legs[self._leg]
        if self.controller.goal_reached(pose, velocity, target):
            if self._leg + 1 < len(self._legs):
                # At the staging pose, facing the goal: the straight drive in, the same plan's last leg.
                self._leg += 1
                self._progress = 0
                self._checked = None
                self.controller.reset()
                points, target = self._legs[self._leg]
                self._message = f"at the staging pose; driving in along plan {len(self._plans)}"
            else:
                self._status = NavigationStatus.SUCCEEDED
                self._message = f"goal reached with {len(self._plans)} plan(s)"
                return self._stop()
        if self._stalled(now):
            self._enter_clearing(_Trigger.OSCILLATION)
            assert self.stall is not None
            self._message = f"stalled: the base did not move for {self.stall.timeout_s:g} s while commanded to"
            return self._stop()
        timeout = self.config.oscillation_timeout_s
        if timeout > 0.0 and now > self._last_oscillation_reset + timeout:
            self._enter_clearing(_Trigger.OSCILLATION)
            self._message = f"oscillating: moved less than {self.config.oscillation_distance:g} m in {timeout:g} s"
            return self._stop()
        costmap = self.local_costmap.costmap()
        # The costmap changes only when its sensors update it: check each new one (a new plan resets the check).
        if self.config.replan_on_blocked_path and costmap is not self._checked:
            if self._path_blocked(pose, costmap, points):
                self._message = "the path ahead is blocked; replanning"
                self._enter_planning(now, PlanReason.BLOCKED_PATH)
                return self._stop()
            if self._end_blocked(pose, costmap):
                self._message = "an obstacle lies under the footprint at the plan's end or its last turn; replanning"
                self._end_replanned.append(self._legs[-1][1])
                self._enter_planning(now, PlanReason.BLOCKED_PATH)
                return self._stop()
        command = self.controller.compute_velocity(pose, velocity, points, costmap, target.yaw)
        patience = self.config.controller_patience_s
        # Controller failures replanned within the patience: a plan that fails again and again, with valid
        # commands in between, would otherwise be replanned without end (the campaign's 606 plans).
        self._failure_replans = [t for t in self._failure_replans if t > now - patience]
        if command.valid:
            self._last_valid_control = now
            # The recoveries start again from the first once the controller has stopped failing.
            if self._trigger == _Trigger.CONTROLLING and not self._failure_replans:
                self._recovery_index = 0
            return Command(float(command.linear), float(command.angular), self._status)
        if now > self._last_valid_control + patience:
            self._enter_clearing(_Trigger.CONTROLLING)
            self._message = f"no valid control for {patience:g} s: {command.reason}"
        elif self.max_controller_replans is not None and len(self._failure_replans) >= self.max_controller_replans:
            self._enter_clearing(_Trigger.CONTROLLING)
            self._message = (
                f"the controller failed {len(self._failure_replans) + 1} times in {patience:g} s: {command.reason}"
            )
        else:
            self._failure_replans.append(now)
            self._enter_planning(now, PlanReason.CONTROLLER_FAILED)
            self._message = f"the controller failed ({command.reason}); replanning"
        return self._stop()

    def _path_blocked(self, pose: Pose2D, costmap: Costmap, leg: np.ndarray) -> bool:
        """Whether the leg within the lookahead, from the point nearest the robot on, crosses an obstacle."""
        points = np.asarray(leg, dtype=float).reshape(-1, 2)
        if len(points) == 0:
            return False
        # Progress only moves forward, so a path that loops back near the robot is not cut short.
        ahead = points[self._progress :]
        nearest = int(np.argmin(np.hypot(ahead[:, 0] - pose.x, ahead[:, 1] - pose.y)))
        self._progress += nearest
        ahead = points[self._progress :]
        along = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(ahead, axis=0).T))])
        self._checked = costmap
        window = densify(ahead[along <= self.config.blocked_path_lookahead], costmap.geometry.resolution)
        costs = costmap.cost_at(window)
        if np.any((costs >= INSCRIBED_INFLATED_OBSTACLE) & (costs != NO_INFORMATION)):
            return True
        return self._passes_too_near(window, costmap)

    def _end_blocked(self, pose: Pose2D, costmap: Costmap) -> bool:
        """Whether the plan's end, within the lookahead, is blocked by an obstacle seen now.

        Blocked: the footprint at the end pose covers an obstacle, or the turn in place there, from the
        heading the path arrives with to the goal's, sweeps a corner into one. A pile object under the
        goal's front edge is no nearer the path than the base's half-length, so the path check misses it,
        and the robot would stop short of a goal it cannot reach, or turn at it for ever (the first plan,
        made before the cameras saw the pile, arrives beside it at another heading); a new plan moves the
        goal clear or stages a straight approach (:mod:`~autotrans.skills.navigation.approach`). Once per end
        pose: a plan that ends at the same pose again had nowhere clearer to go.
        """
        points, end = self._legs[-1]
        if pose.distance_to(end) > self.config.blocked_path_lookahead or any(
            end.distance_to(seen) < 1e-6 and abs(wrap_angle(end.yaw - seen.yaw)) < 1e-6 for seen in self._end_replanned
        ):
            return False
        outline = self._outline(costmap.geometry.resolution)
        return not footprint_clear(costmap, end, outline, self._end_turn(points, end), self.collision_cost)

    def _end_turn(self, points: np.ndarray, end: Pose2D) -> np.ndarray:
        """The headings of the turn in place at the leg's end: from its last segment's to the end pose's."""
        points = np.asarray(points, dtype=float).reshape(-1, 2)
        steps = np.hypot(*np.diff(points, axis=0).T) if len(points) > 1 else np.zeros(0)
        moving = np.nonzero(steps > 1e-9)[0]
        if len(moving) == 0:
            return np.array([end.yaw])
        last = moving[-1]
        arrival = math.atan2(*(points[last + 1] - points[last])[::-1])
        turn = wrap_angle(end.yaw - arrival)
        count = int(math.ceil(abs(turn) / self.config.rotate_check_step)) + 1
        return arrival + np.linspace(0.0, turn, count)

    def _passes_too_near(self, points: np.ndarray, costmap: Costmap) -> bool:
        """Whether a path point lies nearer than ``path_clearance`` to a lethal cell of ``costmap``.

        The local costmap's inscribed band (its 0.5 m inflation) is narrower than the robot's inscribed
        radius, so a path can clear the band and still take the footprint into an obstacle the prior map
        lacks, which the global costmap with an obstacle layer (as move_base's) would have made impassable.
        """
        if self.path_clearance <= 0.0 or len(points) == 0:
            return False
        # Here, not at the top: the tree registry imports this module (for its enums), and startup stays light.
        from scipy.spatial import cKDTree

        rows, cols = np.nonzero(costmap.costs == LETHAL_OBSTACLE)
        if rows.size == 0:
            return False
        obstacles = costmap.geometry.cell_to_world(rows, cols)
        distances, _ = cKDTree(obstacles).query(points, distance_upper_bound=self.path_clearance)
        return bool(np.isfinite(distances).any())

    def _clear(self, now: float, pose: Pose2D) -> Command:
        spent = not self.config.recovery_behavior_enabled or self._recovery_index >= len(self.recoveries)
        if spent and not self._last_resort_used and self.last_resort is not None and self._goal is not None:
            self._last_resort_used = True
            if self.last_resort(pose, self._goal):
                self._last_oscillation_reset = now
                self._enter_planning(now, PlanReason.AFTER_RECOVERY)
                self._message = f"recoveries spent ({self._message}); a way out opened, replanning"
                return self._stop()
        if spent:
            code = {
                _Trigger.PLANNING: self._last_planning_error,
                _Trigger.CONTROLLING: NavigationError.CONTROLLER_FAILED,
                _Trigger.OSCILLATION: NavigationError.OSCILLATING,
            }[self._trigger]
            what = {
                _Trigger.PLANNING: "find a valid plan",
                _Trigger.CONTROLLING: "find a valid control",
                _Trigger.OSCILLATION: "stop oscillating",
            }[self._trigger]
            self._abort(
                code, f"failed to {what}, even after {self._recovery_index} recovery behaviour(s): {self._message}"
            )
            return self._stop()
        recovery = self.recoveries[self._recovery_index]
        if recovery in (Recovery.ROTATE, Recovery.BACK_UP):
            command = self._rotate(now, pose) if recovery == Recovery.ROTATE else self._step_back(now, pose)
            if command is not None:
                return command
        else:
            # ClearCostmapRecovery keeps what lies near the robot: forgetting an obstacle beside it would let
            # the rotation that follows turn a corner into it (one the lidar does not see, only the cameras).
            width = (
                self.config.conservative_reset_dist
                if recovery == Recovery.CONSERVATIVE_RESET
                else 4.0 * self._circumscribed_radius
            )
            self.local_costmap.clear(keep=(pose.x, pose.y, width))
        self._recovery_index += 1
        self._last_oscillation_reset = now  # give the robot time after the behaviour, as move_base does
        self._enter_planning(now, PlanReason.AFTER_RECOVERY)
        self._message = f"recovery {recovery.value} done; replanning"
        return self._stop()

    def _rotate(self, now: float, pose: Pose2D) -> Command | None:
        """One cycle of RotateRecovery: the command, or None when the rotation is over."""
        if self._rotation is None:
            self._rotation = _Rotation(pose.yaw, pose.yaw, now)
        rotation = self._rotation
        rotation.turned += abs(wrap_angle(pose.yaw - rotation.last_yaw))
        rotation.last_yaw = pose.yaw
        back = abs(wrap_angle(pose.yaw - rotation.start_yaw))
        tolerance = self.config.rotate_yaw_tolerance
        if back > math.pi - tolerance:
            rotation.past_half = True
        remaining = (2.0 * math.pi - back) if not rotation.past_half else back
        done = rotation.past_half and back < tolerance
        timed_out = now - rotation.started >= self.config.rotate_timeout_s or self._stalled(now)
        if done or timed_out or not self._can_rotate(pose, remaining, costmap=self.local_costmap.costmap()):
            self._rotation = None
            return None
        speed = math.sqrt(2.0 * self.rotation_acceleration * remaining)
        speed = min(max(speed, self.min_rotation_speed), self.max_rotation_speed)
        self._message = f"recovery: rotating in place ({math.degrees(rotation.turned):.0f} deg turned)"
        return Command(0.0, speed, self._status)

    def _step_back(self, now: float, pose: Pose2D) -> Command | None:
        """One cycle of the back-up recovery: the command, or None when it is over."""
        settings = self.back_up
        assert settings is not None
        if self._backing_up is None:
            self._backing_up = _BackingUp(pose, now)
        backing = self._backing_up
        remaining = settings.distance - pose.distance_to(backing.start)
        timed_out = now - backing.started >= settings.timeout_s or self._stalled(now)
        if remaining <= 0.0 or timed_out or not self._can_back_up(pose, self.local_costmap.costmap()):
            self._backing_up = None
            return None
        self._message = f"recovery: backing up ({settings.distance - remaining:.2f} m)"
        return Command(-settings.speed, 0.0, self._status)

    def _can_back_up(self, pose: Pose2D, costmap: Costmap) -> bool:
        """Whether the footprint stays clear one check step straight back (it stops short of an obstacle)."""
        assert self.back_up is not None
        outline = self._outline(costmap.geometry.resolution)
        step = self.back_up.check_step
        behind = Pose2D(pose.x - step * math.cos(pose.yaw), pose.y - step * math.sin(pose.yaw), pose.yaw)
        return footprint_clear(costmap, behind, outline, [pose.yaw], self.collision_cost)

    def _can_rotate(self, pose: Pose2D, remaining: float, costmap: Costmap) -> bool:
        """Whether the footprint stays clear at every heading still to come (counter-clockwise)."""
        steps = np.arange(0.0, max(remaining, 0.0) + 1e-9, self.config.rotate_check_step)
        outline = self._outline(costmap.geometry.resolution)
        return footprint_clear(costmap, pose, outline, pose.yaw + steps, self.collision_cost)

    def _outline(self, resolution: float) -> np.ndarray:
        """The footprint's outline with points at most ``resolution`` apart (made once per resolution)."""
        if resolution not in self._outlines:
            self._outlines[resolution] = densify(np.vstack([self.footprint, self.footprint[:1]]), resolution)
        return self._outlines[resolution]

    def _abort(self, code: NavigationError, message: str) -> None:
        self._status = NavigationStatus.ABORTED
        self._error = code
        self._message = message
        self._rotation = None
        self._backing_up = None


def path_legs(path: PlannedPath, goal: Pose2D) -> list[tuple[np.ndarray, Pose2D]]:
    """The legs the controller follows in turn, each (points, the pose it ends at).

    A path with a ``staging_index`` (a staged approach) has two: to the staging point, arriving with the
    goal's heading, then the straight drive in. A path with an ``end`` ends there instead of at ``goal``
    (the goal moved clear of an obstacle). Other paths are one leg to ``goal``.
    """
    points = np.asarray(path.points, dtype=float).reshape(-1, 2)
    end = getattr(path, "end", None)
    target = end if isinstance(end, Pose2D) else goal
    staging = getattr(path, "staging_index", None)
    if isinstance(staging, int) and 0 < staging < len(points) - 1:
        at = Pose2D(float(points[staging, 0]), float(points[staging, 1]), target.yaw)
        return [(points[: staging + 1], at), (points[staging:], target)]
    return [(points, target)]


def densify(points: np.ndarray, spacing: float) -> np.ndarray:
    """A polyline with points added so that neighbours are at most ``spacing`` apart (ends kept)."""
    points = np.asarray(points, dtype=float).reshape(-1, 2)
    if len(points) < 2:
        return points
    pieces = [points[:1]]
    for start, end in zip(points[:-1], points[1:], strict=True):
        count = max(1, math.ceil(float(np.hypot(*(end - start))) / spacing))
        fractions = np.arange(1, count + 1)[:, None] / count
        pieces.append(start + fractions * (end - start))
    return np.vstack(pieces)


def footprint_clear(
    costmap: Costmap,
    pose: Pose2D,
    outline: np.ndarray,
    headings: Sequence[float] | np.ndarray,
    collision_cost: int = LETHAL_OBSTACLE,
) -> bool:
    """Whether the outline (base frame points) at ``pose``'s position and each heading touches no obstacle.

    An outline cell costing ``collision_cost`` or more is a collision (LETHAL by default, as Nav2 DWB's
    footprint check; INSCRIBED as costmap_2d's footprintCost); unknown cells are not.
    """
    return not bool(footprint_hits(costmap, outline, pose.x, pose.y, headings, collision_cost).any())


def footprint_hits(
    costmap: Costmap,
    points: np.ndarray,
    x: float | np.ndarray,
    y: float | np.ndarray,
    yaw: float | Sequence[float] | np.ndarray,
    collision_cost: int = LETHAL_OBSTACLE,
) -> np.ndarray:
    """(P,) whether ``points`` (base frame) at each pose (x, y, yaw; broadcast) touch an obstacle.

    A cell costing ``collision_cost`` or more is an obstacle; unknown cells are not.
    """
    x, y, yaw = (np.asarray(v, dtype=float).reshape(-1, 1) for v in (x, y, yaw))
    c, s = np.cos(yaw), np.sin(yaw)
    xs = x + c * points[:, 0] - s * points[:, 1]
    ys = y + s * points[:, 0] + c * points[:, 1]
    costs = costmap.cost_at(np.column_stack([xs.ravel(), ys.ravel()])).reshape(xs.shape)
    return np.asarray(((costs >= collision_cost) & (costs != NO_INFORMATION)).any(axis=1))
