"""Navigation leaves: drive to a pose on the map, and readjust the base in front of the objects or the bin.

Both drive the run's navigation stack (the ``navigation`` resource, stepped by the trial once per
control period) and never block: they start the operation, report RUNNING while it goes on, and
cancel it when halted. Navigate writes every goal it is given into the run's goal log
(``RunResources.goals``: plans, their reasons, reached or not, simulated times).

Their error codes (:mod:`autotrans.behaviours.long_running`):

Navigate (``NavigateError``): 0 NONE; 501 INVALID_INPUT (no goal to read); 502 TIMEOUT (``timeout_msec``
ran out); 503 NO_PLAN (no path to the goal, even after the recoveries); 504 START_OFF_MAP; 505
GOAL_OFF_MAP; 506 START_IN_OBSTACLE; 507 GOAL_IN_OBSTACLE; 508 CONTROLLER_FAILED (no valid command
for the controller's patience, even after the recoveries); 509 OSCILLATING; 510 PREEMPTED (someone else
cancelled or replaced the goal).

ReadjustBase (``ReadjustBaseError``): 0 NONE; 601 INVALID_INPUT; 602 TIMEOUT; 603 BAD_TARGET (``target``
is neither objects nor bin); 604 TIME_LIMIT, 605 DISTANCE_LIMIT, 606 ANGLE_LIMIT (the readjust's
bounds stopped it before the rule held, with the objects out of the arm's reach); 607 CANCELLED (someone
else stopped it); 608 BLOCKED (something held the turn, the objects out of reach).
"""

from __future__ import annotations

import enum
from collections.abc import Mapping
from typing import Any

from py_trees.common import Status

from autotrans.behaviours.long_running import Abort, LongRunningAction, long_running_ports
from autotrans.behaviours.ports import input_port, output_port
from autotrans.interfaces import Pose2D
from autotrans.skills.navigation.executive import NavigationStatus, PlanReason

TARGETS = ("objects", "bin")


def describe_reasons(reasons: tuple[PlanReason, ...]) -> str:
    """The reasons of a goal's plans as one text, in order: ``initial;blocked path``.

    A run of the same reason is written once with its count (``initial;controller failed x12``), so a goal
    that needs many plans does not write a text that grows with every plan into every trace record.
    """
    runs: list[tuple[PlanReason, int]] = []
    for reason in reasons:
        if runs and runs[-1][0] == reason:
            runs[-1] = (reason, runs[-1][1] + 1)
        else:
            runs.append((reason, 1))
    return ";".join(reason.value if count == 1 else f"{reason.value} x{count}" for reason, count in runs)


class NavigateError(enum.IntEnum):
    """Why Navigate failed."""

    NONE = 0
    INVALID_INPUT = 501
    TIMEOUT = 502
    NO_PLAN = 503
    START_OFF_MAP = 504
    GOAL_OFF_MAP = 505
    START_IN_OBSTACLE = 506
    GOAL_IN_OBSTACLE = 507
    CONTROLLER_FAILED = 508
    OSCILLATING = 509
    PREEMPTED = 510


class Navigate(LongRunningAction):
    """Drive to ``goal`` on the map as move_base does: plan, follow, replan, recover; FAILURE when it aborts.

    RUNNING while driving, SUCCESS within the controller's goal tolerances. ``plans`` counts the plans
    the goal needed (the paper's navigation success is 1 / plans) and ``plan_reasons`` says why each
    was made (``initial``, ``controller failed``, ``blocked path``, ``after recovery``), on success and
    on failure alike.
    """

    NODE_ID = "Navigate"
    PORTS = (
        input_port("goal", Pose2D, required=True, description="where to go, map frame: x;y;yaw"),
        input_port(
            "target",
            str,
            default="",
            description="what the goal faces: objects (a pick goal), bin (a drop goal), or empty: nothing known",
        ),
        output_port("plans", int, description="how many plans the goal needed"),
        output_port(
            "plan_reasons",
            str,
            description="why each plan was made, in order, separated by ';' (a run of one reason as 'reason xN')",
        ),
        *long_running_ports(),
    )
    REQUIRES = ("clock", "navigation")
    ERROR_CODES = NavigateError

    @classmethod
    def check(cls, literals: Mapping[str, Any], children: int) -> list[str]:
        problems = super().check(literals, children)
        target = literals.get("target")
        if target is not None and target not in ("", *TARGETS):
            problems.append(f"target={target!r} must be empty or one of {', '.join(TARGETS)}")
        return problems

    def start(self) -> None:
        self.goal: Pose2D = self.get_input("goal")
        target: str = self.get_input("target")
        if target not in ("", *TARGETS):
            raise Abort(NavigateError.INVALID_INPUT, f"target {target!r} is not empty nor one of {', '.join(TARGETS)}")
        self._reported = -1
        self._success: tuple[int, str, Pose2D, float] = (0, "", Pose2D(0.0, 0.0, 0.0), 0.0)
        self.resources.need_navigation().start(self.goal, target or None)
        self.resources.goals.begin(self.goal, self.name, self.resources.need_clock().now())

    def _report_plans(self) -> int:
        navigation = self.resources.need_navigation()
        plans = navigation.plans()
        if plans != self._reported:  # written when it changes, so the trace holds each new plan once
            self._reported = plans
            self.set_output("plans", plans)
            self.set_output("plan_reasons", describe_reasons(navigation.plan_reasons()))
        return plans

    def poll(self) -> Status:
        navigation = self.resources.need_navigation()
        plans = self._report_plans()
        status = navigation.status()
        code, message = navigation.error()
        if status == NavigationStatus.SUCCEEDED:
            # Kept now: the summary is taken after the tick, when a next Navigate may have given the stack a new goal.
            self._success = (plans, describe_reasons(navigation.plan_reasons()), navigation.pose(), self.elapsed())
            return Status.SUCCESS
        if status == NavigationStatus.ABORTED:
            reason = NavigateError.__members__.get(code.name, NavigateError.NO_PLAN) if code else NavigateError.NO_PLAN
            raise Abort(reason, f"{message} ({plans} plan(s))")
        if status == NavigationStatus.PREEMPTED:
            raise Abort(NavigateError.PREEMPTED, f"the goal was cancelled from elsewhere ({plans} plan(s))")
        if status != NavigationStatus.ACTIVE:
            raise Abort(NavigateError.PREEMPTED, f"the navigation stack dropped the goal (status {status.value})")
        self.feedback_message = message
        return Status.RUNNING

    def cancel(self) -> None:
        self.resources.need_navigation().cancel()

    def terminate(self, new_status: Status) -> None:
        super().terminate(new_status)
        if new_status == Status.INVALID and self.status != Status.RUNNING:
            return  # a reset after the goal ended, or a halt before it began: nothing to record
        navigation = self.resources.need_navigation()
        reached = new_status == Status.SUCCESS
        error = "" if reached else (self.error_code.name if self.error_code else "HALTED")
        reasons = tuple(reason.value for reason in navigation.plan_reasons())
        self.resources.goals.end(self.resources.need_clock().now(), reached, navigation.plans(), reasons, error)

    def summary_of_success(self) -> str:
        plans, reasons, pose, elapsed = self._success
        return f"reached {self.goal} with {plans} plan(s) ({reasons}) in {elapsed:.1f} s; estimated pose {pose}"


class ReadjustBaseError(enum.IntEnum):
    """Why ReadjustBase failed."""

    NONE = 0
    INVALID_INPUT = 601
    TIMEOUT = 602
    BAD_TARGET = 603
    TIME_LIMIT = 604
    DISTANCE_LIMIT = 605
    ANGLE_LIMIT = 606
    CANCELLED = 607
    BLOCKED = 608


#: The readjuster's outcomes that end ReadjustBase with SUCCESS (readjust.ReadjustOutcome's names).
SUCCESSFUL_READJUSTS = ("SATISFIED", "WITHIN_REACH")


class ReadjustBase(LongRunningAction):
    """Creep and turn until the objects (or the bin) sit in front of the arm, by the paper's rule on the camera scans.

    The two fixed cameras' clouds become scans; with their mean distances mu_l and mu_r the base
    drives forward until mu_l + mu_r < 1.75 m (unless a camera sees nothing, or something at the bumper
    holds the base), then turns toward the nearer side until |mu_l - mu_r| < 0.3 m. SUCCESS when the rule
    holds, and when a bound or a held turn stopped it with the objects already within the arm's reach
    (the readjust is a best-effort correction before the picks); FAILURE when the readjust's time,
    distance or angle bound, or a held turn, stops it with the objects out of reach.
    """

    NODE_ID = "ReadjustBase"
    PORTS = (
        input_port("target", str, default="objects", description="what the cameras look at: objects or bin"),
        *long_running_ports(),
    )
    REQUIRES = ("clock", "navigation")
    ERROR_CODES = ReadjustBaseError

    @classmethod
    def check(cls, literals: Mapping[str, Any], children: int) -> list[str]:
        problems = super().check(literals, children)
        target = literals.get("target")
        if target is not None and target not in TARGETS:
            problems.append(f"target={target!r} must be one of {', '.join(TARGETS)}")
        return problems

    def start(self) -> None:
        self._done = ""
        self.target: str = self.get_input("target")
        if self.target not in TARGETS:
            raise Abort(ReadjustBaseError.BAD_TARGET, f"target {self.target!r} is not one of {', '.join(TARGETS)}")
        self.resources.need_navigation().start_readjust(self.target)

    def poll(self) -> Status:
        state = self.resources.need_navigation().readjust_state()
        self.feedback_message = state.message
        if state.running:
            return Status.RUNNING
        if state.outcome in SUCCESSFUL_READJUSTS:
            self._done = state.message
            return Status.SUCCESS
        code = ReadjustBaseError.__members__.get(state.outcome, ReadjustBaseError.CANCELLED)
        raise Abort(code, f"readjust toward the {self.target} stopped: {state.message}")

    def cancel(self) -> None:
        self.resources.need_navigation().cancel_readjust()

    def summary_of_success(self) -> str:
        return f"readjusted toward the {self.target} in {self.elapsed():.1f} s: {self._done}"
