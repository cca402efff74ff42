"""The typed resources of a run, handed to every node at ``setup()``.

A node class declares the fields it needs in ``REQUIRES`` (the run is refused before it starts when
one is missing) and the fields it reads when present in ``USES``; both name fields of
:class:`RunResources`. The registry refuses a class that names anything else.

Beside the attempt log (grasp attempts, classified from the ground truth) the resources hold the goal log:
every goal Navigate was given, with its plans, their reasons, whether it was reached and its simulated
times (the robot's own record, kept in every run; the paper's navigation success is 1 / plans per goal).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Protocol

from autotrans.config import Config
from autotrans.interfaces import Clock, GroundTruth, Pose2D, Robot
from autotrans.randomness import RandomStreams
from autotrans.skills.grasping.memory import ChosenGrasps
from autotrans.skills.manipulation.attempts import AttemptLog

if TYPE_CHECKING:
    from autotrans.skills.navigation.executive import NavigationError, NavigationStatus, PlanReason
    from autotrans.skills.navigation.navigation_stack import ReadjustState


class Navigation(Protocol):
    """The navigation stack as nodes drive it (``autotrans.skills.navigation.navigation_stack.NavigationStack``)."""

    def start(self, goal: Pose2D, target: str | None = None) -> None:
        """Drive to ``goal`` (map frame), replacing any goal or readjust in progress; ``target``: what it faces."""
        ...

    def status(self) -> NavigationStatus:
        """The goal's status."""
        ...

    def cancel(self) -> None:
        """Give up the goal in progress and stop the base."""
        ...

    def pose(self) -> Pose2D:
        """The robot's pose estimate (map frame)."""
        ...

    def plans(self) -> int:
        """How many plans the current goal has needed."""
        ...

    def plan_reasons(self) -> tuple[PlanReason, ...]:
        """Why each plan of the current goal was made."""
        ...

    def error(self) -> tuple[NavigationError, str]:
        """Why the goal was aborted (NONE when it was not) and the executive's last message."""
        ...

    def start_readjust(self, target: str) -> None:
        """Readjust the base toward ``target`` ("objects" or "bin") as the fixed cameras see it."""
        ...

    def readjust_state(self) -> ReadjustState:
        """How the readjust stands."""
        ...

    def cancel_readjust(self) -> None:
        """Stop a readjust in progress and the base."""
        ...


@dataclass
class GoalRecord:
    """One goal Navigate was given.

    Attributes:
        index: 0 for the run's first goal, then 1, 2, ...
        goal: the goal (map frame).
        node: the Navigate node's name.
        start_s: simulated time when the goal was given.
        end_s: simulated time when it ended (reached, aborted or cancelled); None while it is open.
        reached: whether the robot reached it; None while it is open.
        plans: how many plans it needed.
        reasons: why each plan was made, in order (``initial``, ``blocked path``, ...).
        error: why it was not reached (Navigate's error name, e.g. NO_PLAN); "" when it was.
    """

    index: int
    goal: Pose2D
    node: str
    start_s: float
    end_s: float | None = None
    reached: bool | None = None
    plans: int = 0
    reasons: tuple[str, ...] = ()
    error: str = ""

    def as_dict(self) -> dict[str, Any]:
        """The record as JSON-ready data."""
        return {
            "index": self.index,
            "goal": [self.goal.x, self.goal.y, self.goal.yaw],
            "node": self.node,
            "start_s": self.start_s,
            "end_s": self.end_s,
            "reached": self.reached,
            "plans": self.plans,
            "reasons": list(self.reasons),
            "error": self.error,
        }


class GoalLog:
    """The navigation goals of one run, in the order they were given (Navigate keeps it)."""

    def __init__(self) -> None:
        self.records: list[GoalRecord] = []

    @property
    def open_goal(self) -> GoalRecord | None:
        """The goal being driven to (given, not yet ended)."""
        last = self.records[-1] if self.records else None
        return last if last is not None and last.end_s is None else None

    def begin(self, goal: Pose2D, node: str, now: float) -> None:
        """A goal was given at simulated time ``now``; an open goal is ended first, as cancelled."""
        self.end(now, False, self.open_goal.plans if self.open_goal else 0, (), "PREEMPTED")
        self.records.append(GoalRecord(len(self.records), goal, node, now))

    def end(self, now: float, reached: bool, plans: int, reasons: Sequence[str], error: str) -> None:
        """The open goal ended at ``now`` (nothing happens when none is open).

        Args:
            now: simulated time.
            reached: whether the robot reached it.
            plans: how many plans it needed.
            reasons: why each plan was made; empty keeps what the record holds.
            error: why it was not reached ("" when it was).
        """
        record = self.open_goal
        if record is None:
            return
        record.end_s, record.reached, record.plans, record.error = now, reached, plans, error
        if reasons:
            record.reasons = tuple(reasons)

    def finish(self, now: float) -> None:
        """The run ended: an open goal ends unreached."""
        record = self.open_goal
        if record is not None:
            self.end(now, False, record.plans, (), "RUN_ENDED")


def _default_streams() -> RandomStreams:
    return RandomStreams(0)


@dataclass(frozen=True)
class RunResources:
    """What a run provides to its nodes.

    Attributes:
        clock: the run's simulated clock (the world's, or a plain one for trees that need no world).
        config: the run's configuration.
        random: named random streams fixed by the run's seed.
        robot: the robot's device ports; None in a run without a world.
        navigation: the navigation stack on the robot's prior map; None unless the tree navigates.
        ground_truth: the world's ground truth, for classifying attempts and metrics only (never for the
            robot's decisions); None unless the tree's nodes declare it, and in a run without a world.
        attempts: the run's grasp attempts, kept by the arm leaves; it records only once the trial
            attaches the ground truth to it (metrics only, as ``ground_truth``).
        goals: the run's navigation goals, kept by Navigate (always recorded: the robot's own account).
        chosen_grasps: the grasps SelectGrasp chose in the run, so a failed one gives way to another object.
    """

    clock: Clock | None = None
    config: Config = field(default_factory=Config)
    random: RandomStreams = field(default_factory=_default_streams)
    robot: Robot | None = None
    navigation: Navigation | None = None
    ground_truth: GroundTruth | None = None
    attempts: AttemptLog = field(default_factory=AttemptLog)
    goals: GoalLog = field(default_factory=GoalLog)
    chosen_grasps: ChosenGrasps = field(default_factory=ChosenGrasps)

    @classmethod
    def names(cls) -> frozenset[str]:
        """Every resource name a node may declare."""
        return frozenset(f.name for f in dataclasses.fields(cls))

    @classmethod
    def from_mapping(cls, values: Mapping[str, Any]) -> RunResources:
        """Resources from a name -> value mapping (unnamed fields keep their defaults; None means default).

        Raises:
            KeyError: for a name that is no resource.
        """
        unknown = set(values) - cls.names()
        if unknown:
            raise KeyError(f"no run resource(s) {sorted(unknown)}; known: {', '.join(sorted(cls.names()))}")
        return cls(**{name: value for name, value in values.items() if value is not None})

    def provided(self) -> frozenset[str]:
        """The names of the resources this run has (not None)."""
        return frozenset(name for name in self.names() if getattr(self, name) is not None)

    def need_clock(self) -> Clock:
        """The clock, for nodes that declared it in REQUIRES (setup() checked it is there)."""
        if self.clock is None:
            raise RuntimeError("this run has no clock; declare 'clock' in the node's REQUIRES")
        return self.clock

    def need_navigation(self) -> Navigation:
        """The navigation stack, for nodes that declared it in REQUIRES (setup() checked it is there)."""
        if self.navigation is None:
            raise RuntimeError("this run has no navigation stack; declare 'navigation' in the node's REQUIRES")
        return self.navigation

    def need_robot(self) -> Robot:
        """The robot, for nodes that declared it in REQUIRES (setup() checked it is there)."""
        if self.robot is None:
            raise RuntimeError("this run has no robot; declare 'robot' in the node's REQUIRES")
        return self.robot

    def need_ground_truth(self) -> GroundTruth:
        """The world's ground truth, for nodes that declared it in REQUIRES (setup() checked it is there)."""
        if self.ground_truth is None:
            raise RuntimeError("this run has no ground truth; declare 'ground_truth' in the node's REQUIRES")
        return self.ground_truth
