"""The paper's base readjust: after a goal, bring the objects (or the bin) into the arm's workspace.

The two fixed front cameras' clouds become laser scans; ``mu_left`` and ``mu_right`` are their mean
ranges. The paper's rule, in order:

1. If either mean is infinite (that camera sees nothing) or ``mu_left + mu_right`` is below the
   forward threshold (1.75 m), no forward adjustment; otherwise drive forward until that holds.
2. Then, if ``|mu_left - mu_right|`` is below the turn threshold (0.3 m), no turn; otherwise, when
   ``mu_left > mu_right`` (the objects are closer on the right) turn clockwise until it holds, and
   counter-clockwise in the opposite case. A camera that sees nothing counts as infinitely far, so the
   base turns toward the camera that does see something; when neither sees anything it does not turn.

:func:`readjust_step` is the rule as a pure function; :class:`BaseReadjuster` applies it over time
(forward phase, then turn phase, as the paper orders them) from successive means and odometry, and
stops when the rule holds or a time, distance or angle bound is reached, saying which.

Two things the paper leaves to the robot, ours:

- A phase whose odometry shows (almost) none of the commanded motion is blocked: something at the bumper
  (a tool's handle, a bag) holds the base, and pressing on would only wait out the time bound. A blocked
  forward phase ends there (the base is as near as it gets) and the turn phase follows; a blocked turn ends
  the readjust.
- The readjust is a best-effort correction before the picks: one stopped by a bound or a block still ends
  as WITHIN_REACH when its forward creep was held at the bumper (what it crept toward is at the front,
  under the arm, and no readjust brings it nearer), or when both cameras see the objects,
  ``mu_left + mu_right`` is at most ``within_reach_sum`` and ``|mu_left - mu_right|`` at most
  ``within_reach_difference`` (the pile lies inside the arm's floor reach), so the picks can try;
  otherwise it ends with the bound that stopped it.

Written for autotrans from the paper's description; no library implements it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum

import numpy as np

from autotrans.config import ReadjustConfig
from autotrans.interfaces import LaserScan, Pose2D, wrap_angle


class ReadjustAction(Enum):
    """What the rule asks the base to do next."""

    FORWARD = "forward"
    TURN_CLOCKWISE = "turn_clockwise"
    TURN_COUNTERCLOCKWISE = "turn_counterclockwise"
    DONE = "done"


class ReadjustOutcome(Enum):
    """Why a readjust ended.

    SATISFIED (the rule holds) and WITHIN_REACH (stopped short of it, the objects within the arm's reach) are
    successes; BLOCKED (a turn held by something) and the bounds are not.
    """

    SATISFIED = "satisfied"
    WITHIN_REACH = "within_reach"
    BLOCKED = "blocked"
    TIME_LIMIT = "time_limit"
    DISTANCE_LIMIT = "distance_limit"
    ANGLE_LIMIT = "angle_limit"


def _check_mean(name: str, value: float) -> None:
    if math.isnan(value) or value < 0.0:
        raise ValueError(f"{name} must be a distance >= 0 or inf, not {value}")


def needs_forward(mu_left: float, mu_right: float, config: ReadjustConfig) -> bool:
    """Step 1 of the rule: drive forward when both cameras see something and the sum is not yet small."""
    _check_mean("mu_left", mu_left)
    _check_mean("mu_right", mu_right)
    if math.isinf(mu_left) or math.isinf(mu_right):
        return False
    return mu_left + mu_right >= config.forward_sum_threshold


def turn_action(mu_left: float, mu_right: float, config: ReadjustConfig) -> ReadjustAction:
    """Step 2 of the rule: the turn toward the nearer side, or DONE when the means are balanced."""
    _check_mean("mu_left", mu_left)
    _check_mean("mu_right", mu_right)
    if math.isinf(mu_left) and math.isinf(mu_right):
        return ReadjustAction.DONE  # neither camera sees anything: no side to turn toward
    if abs(mu_left - mu_right) < config.turn_difference_threshold:
        return ReadjustAction.DONE
    return ReadjustAction.TURN_CLOCKWISE if mu_left > mu_right else ReadjustAction.TURN_COUNTERCLOCKWISE


def within_reach(mu_left: float, mu_right: float, config: ReadjustConfig) -> bool:
    """Whether both cameras see the objects and their means put them within the arm's floor reach.

    Raises:
        ValueError: a mean is NaN or negative.
    """
    _check_mean("mu_left", mu_left)
    _check_mean("mu_right", mu_right)
    if math.isinf(mu_left) or math.isinf(mu_right):
        return False
    return mu_left + mu_right <= config.within_reach_sum and abs(mu_left - mu_right) <= config.within_reach_difference


def readjust_step(mu_left: float, mu_right: float, config: ReadjustConfig) -> ReadjustAction:
    """The paper's rule on one pair of means: forward first, then the turn, else DONE.

    Args:
        mu_left: mean range of the left camera's scan (m), ``inf`` when it sees nothing.
        mu_right: the same for the right camera.
        config: the thresholds.

    Raises:
        ValueError: a mean is NaN or negative.
    """
    if needs_forward(mu_left, mu_right, config):
        return ReadjustAction.FORWARD
    return turn_action(mu_left, mu_right, config)


def mean_scan_distance(scan: LaserScan, origin: tuple[float, float] = (0.0, 0.0)) -> float:
    """Mean distance from ``origin`` of the beams with a return inside [range_min, range_max]; ``inf`` when none.

    Args:
        scan: the scan.
        origin: where the distances are measured from, in the scan's frame: the camera that saw the points
            (a camera's scan is expressed in the base frame, whose origin lies far behind the cameras at the
            front, so objects right under a camera would still be about a metre away from it).
    """
    ranges = np.asarray(scan.ranges, dtype=float)
    valid = np.isfinite(ranges) & (ranges >= scan.range_min) & (ranges <= scan.range_max)
    if not valid.any():
        return math.inf
    angles = scan.angles[valid]
    x = ranges[valid] * np.cos(angles) - origin[0]
    y = ranges[valid] * np.sin(angles) - origin[1]
    return float(np.hypot(x, y).mean())


@dataclass(frozen=True)
class ReadjustCommand:
    """One control period of a readjust.

    Attributes:
        linear: forward speed to command (m/s).
        angular: turn rate to command (rad/s), positive counter-clockwise.
        action: what the rule asked for in this period.
        outcome: None while the readjust runs; why it ended once it has (the command is then zero).
    """

    linear: float
    angular: float
    action: ReadjustAction
    outcome: ReadjustOutcome | None = None

    @property
    def finished(self) -> bool:
        """Whether the readjust has ended."""
        return self.outcome is not None


class BaseReadjuster:
    """Applies the rule over successive scans: forward phase, then turn phase, within the bounds.

    The forward phase runs while :func:`needs_forward` holds and the base is not blocked; after it the
    readjuster only turns (the paper's "then"), so a turn that changes the sum does not start the forward
    phase again. Odometry gives the distance driven and the angle turned since :meth:`start`, and the
    progress of the current phase: over each ``stall_time_s`` it must show at least ``min_progress_fraction`` of
    the commanded motion, or the phase is blocked.
    """

    def __init__(self, config: ReadjustConfig) -> None:
        self._config = config
        self._start_time: float | None = None
        self._start_pose = Pose2D(0.0, 0.0, 0.0)
        self._previous_yaw = 0.0
        self._turned = 0.0
        self._forward_done = False
        self._outcome: ReadjustOutcome | None = None
        self._forward_blocked = False
        # The stall check's window: the action it watches, when and where (distance, turned) it began.
        self._window_action = ReadjustAction.DONE
        self._window_start = (0.0, 0.0, 0.0)

    @property
    def outcome(self) -> ReadjustOutcome | None:
        """Why the readjust ended, or None while it runs (or before it started)."""
        return self._outcome

    @property
    def forward_blocked(self) -> bool:
        """Whether the forward phase ended because something held the base (rather than by the rule)."""
        return self._forward_blocked

    def start(self, now: float, odom_pose: Pose2D) -> None:
        """Begin a readjust at simulated time ``now`` from the odometry pose ``odom_pose``."""
        self._start_time = now
        self._start_pose = odom_pose
        self._previous_yaw = odom_pose.yaw
        self._turned = 0.0
        self._forward_done = False
        self._outcome = None
        self._forward_blocked = False
        self._window_action = ReadjustAction.DONE
        self._window_start = (now, 0.0, 0.0)

    def update(self, now: float, mu_left: float, mu_right: float, odom_pose: Pose2D) -> ReadjustCommand:
        """One control period: the command for the current means and pose.

        Raises:
            RuntimeError: called before :meth:`start`.
            ValueError: a mean is NaN or negative.
        """
        if self._start_time is None:
            raise RuntimeError("BaseReadjuster.update called before start")
        self._turned += abs(wrap_angle(odom_pose.yaw - self._previous_yaw))
        self._previous_yaw = odom_pose.yaw
        if self._outcome is not None:
            return ReadjustCommand(0.0, 0.0, ReadjustAction.DONE, self._outcome)

        if not self._forward_done and needs_forward(mu_left, mu_right, self._config):
            action = ReadjustAction.FORWARD
            if self._stalled(now, odom_pose, action):
                self._forward_blocked = True  # something at the bumper: the base is as near as it gets
                action = ReadjustAction.DONE
        else:
            action = ReadjustAction.DONE
        if action is ReadjustAction.DONE:
            self._forward_done = True
            action = turn_action(mu_left, mu_right, self._config)
            if action is not ReadjustAction.DONE and self._stalled(now, odom_pose, action):
                return self._stop(ReadjustOutcome.BLOCKED, action, mu_left, mu_right)

        if action is ReadjustAction.DONE:
            return self._finish(ReadjustOutcome.SATISFIED)
        bound = self._bound_reached(now, odom_pose, action)
        if bound is not None:
            return self._stop(bound, action, mu_left, mu_right)
        if action is ReadjustAction.FORWARD:
            return ReadjustCommand(self._config.readjust_speed, 0.0, action)
        rate = self._config.readjust_turn_rate
        return ReadjustCommand(0.0, -rate if action is ReadjustAction.TURN_CLOCKWISE else rate, action)

    def _stalled(self, now: float, odom_pose: Pose2D, action: ReadjustAction) -> bool:
        """Whether ``action`` has shown under ``min_progress_fraction`` of its commanded motion over ``stall_time_s``.

        The window restarts whenever the action changes and after each window that did show progress.
        """
        driven = self._start_pose.distance_to(odom_pose)
        if action is not self._window_action:
            self._window_action = action
            self._window_start = (now, driven, self._turned)
            return False
        began, driven_then, turned_then = self._window_start
        elapsed = now - began
        if elapsed < self._config.stall_time_s:
            return False
        if action is ReadjustAction.FORWARD:
            progress, expected = driven - driven_then, self._config.readjust_speed * elapsed
        else:
            progress, expected = self._turned - turned_then, self._config.readjust_turn_rate * elapsed
        if progress < self._config.min_progress_fraction * expected:
            return True
        self._window_start = (now, driven, self._turned)
        return False

    def _stop(
        self, outcome: ReadjustOutcome, action: ReadjustAction, mu_left: float, mu_right: float
    ) -> ReadjustCommand:
        """End short of the rule: WITHIN_REACH when the objects are within the arm's reach, else ``outcome``.

        A base held at its bumper on the forward creep has what it creeps toward at its front, under the arm,
        so that also counts as within reach: no readjust can bring it nearer, and the picks judge what they reach.
        """
        if self._forward_blocked:
            return self._finish(ReadjustOutcome.WITHIN_REACH, action)
        return self._finish(
            ReadjustOutcome.WITHIN_REACH if within_reach(mu_left, mu_right, self._config) else outcome, action
        )

    def _bound_reached(self, now: float, odom_pose: Pose2D, action: ReadjustAction) -> ReadjustOutcome | None:
        assert self._start_time is not None
        if now - self._start_time >= self._config.readjust_time_limit_s:
            return ReadjustOutcome.TIME_LIMIT
        if action is ReadjustAction.FORWARD and (
            self._start_pose.distance_to(odom_pose) >= self._config.readjust_distance_limit
        ):
            return ReadjustOutcome.DISTANCE_LIMIT
        if action is not ReadjustAction.FORWARD and self._turned >= self._config.readjust_angle_limit:
            return ReadjustOutcome.ANGLE_LIMIT
        return None

    def _finish(self, outcome: ReadjustOutcome, action: ReadjustAction = ReadjustAction.DONE) -> ReadjustCommand:
        self._outcome = outcome
        return ReadjustCommand(0.0, 0.0, action, outcome)
