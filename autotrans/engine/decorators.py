"""BT.CPP v4's decorators, with BT.CPP's semantics where py_trees' decorators differ.

Timeout and Delay count the run's simulated clock (the ``clock`` given to ``setup()``), never the
wall clock, so a tree takes the same simulated time however fast the machine is.

Repeat and RetryUntilSuccessful follow BehaviorTree.CPP 4.x (src/decorators/repeat_node.cpp,
retry_node.cpp): a child that completes on the tick it started counts one cycle and the decorator
returns RUNNING with a wake-up request, so the runner ticks again within the same control period
(up to ``engine.max_loops_per_tick`` ticks, which keeps a forever loop interruptible); a child
that was already running when it completes is re-started within the same tick.
"""

from __future__ import annotations

import typing

import py_trees
from py_trees.common import Status

from autotrans.behaviours.base import Decorator
from autotrans.behaviours.ports import input_port
from autotrans.interfaces import Clock

TickGenerator = typing.Generator[py_trees.behaviour.Behaviour, None, Status]


class _Mapped(Decorator):
    """RUNNING passes through; a finished child's status is mapped by MAP (and the child reset)."""

    MAP: typing.ClassVar[dict[Status, Status]]

    def decide(self) -> TickGenerator:
        status = yield from self.tick_child()
        if status == Status.RUNNING:
            return Status.RUNNING
        self.reset_child()
        return self.MAP[status]


class Inverter(_Mapped):
    """SUCCESS becomes FAILURE and FAILURE becomes SUCCESS; RUNNING passes through."""

    NODE_ID = "Inverter"
    MAP = {Status.SUCCESS: Status.FAILURE, Status.FAILURE: Status.SUCCESS}


class ForceSuccess(_Mapped):
    """Whatever the child finishes with, SUCCESS; RUNNING passes through."""

    NODE_ID = "ForceSuccess"
    MAP = {Status.SUCCESS: Status.SUCCESS, Status.FAILURE: Status.SUCCESS}


class ForceFailure(_Mapped):
    """Whatever the child finishes with, FAILURE; RUNNING passes through."""

    NODE_ID = "ForceFailure"
    MAP = {Status.SUCCESS: Status.FAILURE, Status.FAILURE: Status.FAILURE}


class _Loop(Decorator):
    """Re-run the child while it returns LOOP_ON, up to the count in port COUNT (-1 = forever).

    BT.CPP's loop (repeat_node.cpp, retry_node.cpp): a child that finishes with LOOP_ON on the tick
    it started is reset, and if another cycle is due the node returns RUNNING and asks to be woken,
    so the runner re-ticks it within the same control period; a child that was already RUNNING
    when it finished is restarted within the same tick. When no cycle is due the node ends,
    halting a child still running (which happens when the count shrank meanwhile).
    """

    LOOP_ON: typing.ClassVar[Status]
    COUNT: typing.ClassVar[str]
    #: whether the count is read again after each cycle (BT.CPP's Retry does, its Repeat does not).
    REREAD_AFTER_CYCLE: typing.ClassVar[bool] = False

    def __init__(self, *args: typing.Any, **kwargs: typing.Any):
        super().__init__(*args, **kwargs)
        self.count = 0

    def decide(self) -> TickGenerator:
        limit = self.get_input(self.COUNT)
        looping = limit == -1 or self.count < limit
        while looping:
            was_idle = self.decorated.status == Status.INVALID
            status = yield from self.tick_child()
            if status == Status.RUNNING:
                return Status.RUNNING
            if status != self.LOOP_ON:
                self.count = 0
                self.reset_child()
                return status
            self.count += 1
            if self.REREAD_AFTER_CYCLE:
                limit = self.get_input(self.COUNT)
            looping = limit == -1 or self.count < limit
            self.reset_child()
            if looping and was_idle:
                self.emit_wake_up_signal()
                return Status.RUNNING
        self.count = 0
        self.reset_child()
        return self.LOOP_ON

    def on_halt(self) -> None:
        self.count = 0


class Repeat(_Loop):
    """Run the child ``num_cycles`` times while it succeeds (-1 = forever); the first FAILURE fails it."""

    NODE_ID = "Repeat"
    PORTS = (
        input_port(
            "num_cycles", int, required=True, description="successful runs of the child needed; -1 repeats forever"
        ),
    )
    LOOP_ON = Status.SUCCESS
    COUNT = "num_cycles"


class RetryUntilSuccessful(_Loop):
    """Re-run a failing child up to ``num_attempts`` times (-1 = forever); the first SUCCESS succeeds.

    ``num_attempts`` is read again after every failure, so a blackboard entry can change the limit
    while it retries; giving up halts a child that is still running.
    """

    NODE_ID = "RetryUntilSuccessful"
    PORTS = (
        input_port("num_attempts", int, required=True, description="attempts before giving up; -1 retries forever"),
    )
    LOOP_ON = Status.FAILURE
    COUNT = "num_attempts"
    REREAD_AFTER_CYCLE = True


class KeepRunningUntilFailure(_Mapped):
    """RUNNING while the child succeeds (it is restarted each time); FAILURE when the child fails."""

    NODE_ID = "KeepRunningUntilFailure"
    MAP = {Status.SUCCESS: Status.RUNNING, Status.FAILURE: Status.FAILURE}


class _Timed(Decorator):
    """A decorator that measures simulated time from the run's clock."""

    REQUIRES = ("clock",)

    @property
    def clock(self) -> Clock:
        return typing.cast(Clock, self.resources.clock)


class Timeout(_Timed):
    """Halt the child and FAIL if it is still running ``msec`` simulated milliseconds after it started."""

    NODE_ID = "Timeout"
    PORTS = (input_port("msec", int, required=True, minimum=0, description="simulated milliseconds the child may run"),)

    def __init__(self, *args: typing.Any, **kwargs: typing.Any):
        super().__init__(*args, **kwargs)
        self.started_at: float | None = None

    def decide(self) -> TickGenerator:
        if self.started_at is None:
            self.started_at = self.clock.now()
        elapsed_ms = (self.clock.now() - self.started_at) * 1000.0
        msec = self.get_input("msec")
        if msec > 0 and elapsed_ms >= msec - 1e-6:
            self.started_at = None
            self.feedback_message = f"timed out after {msec} ms"
            self.reset_child()
            return Status.FAILURE
        status = yield from self.tick_child()
        if status != Status.RUNNING:
            self.started_at = None
            self.reset_child()
        return status

    def on_halt(self) -> None:
        self.started_at = None


class Delay(_Timed):
    """Wait ``delay_msec`` simulated milliseconds (RUNNING), then tick the child and return what it returns."""

    NODE_ID = "Delay"
    PORTS = (
        input_port(
            "delay_msec",
            int,
            required=True,
            minimum=0,
            description="simulated milliseconds to wait before ticking the child",
        ),
    )

    def __init__(self, *args: typing.Any, **kwargs: typing.Any):
        super().__init__(*args, **kwargs)
        self.started_at: float | None = None

    def decide(self) -> TickGenerator:
        if self.started_at is None:
            self.started_at = self.clock.now()
        elapsed_ms = (self.clock.now() - self.started_at) * 1000.0
        if elapsed_ms < self.get_input("delay_msec") - 1e-6:
            return Status.RUNNING
        status = yield from self.tick_child()
        if status != Status.RUNNING:
            self.started_at = None
            self.reset_child()
        return status

    def on_halt(self) -> None:
        self.started_at = None


NODES = (Inverter, ForceSuccess, ForceFailure, Repeat, RetryUntilSuccessful, KeepRunningUntilFailure, Timeout, Delay)
