"""BT.CPP v4's control nodes, with BT.CPP's semantics where py_trees' composites differ.

Each class documents its meaning tick by tick; docs/trees.md collects them in one place. The
logic follows BehaviorTree.CPP 4.x (src/controls/*.cpp); "reset" means BT.CPP's haltChild: a
running child is halted (``terminate(INVALID)``), a finished one is marked idle.
"""

from __future__ import annotations

import typing

import py_trees
from py_trees.common import Status

from autotrans.behaviours.base import Control, TreeError, describe_node, reset
from autotrans.behaviours.ports import input_port

TickGenerator = typing.Generator[py_trees.behaviour.Behaviour, None, Status]


def _children(count: int) -> str:
    return f"{count} child" if count == 1 else f"{count} children"


class _InOrder(Control):
    """Children in order, resuming a running one; CONTINUE moves on, the other finished status ends it."""

    CONTINUE: typing.ClassVar[Status]

    def __init__(self, *args: typing.Any, **kwargs: typing.Any):
        super().__init__(*args, **kwargs)
        self.index = 0

    #: BT.CPP's wake-up after a synchronous child (SequenceWithMemory; Sequence and Fallback only when asynch).
    YIELDS_BETWEEN_CHILDREN: typing.ClassVar[bool] = False

    def decide(self) -> TickGenerator:
        while self.index < len(self.children):
            child = self.children[self.index]
            was_idle = child.status == Status.INVALID
            status = yield from self.tick_child(child)
            if status == Status.RUNNING:
                return Status.RUNNING
            if status != self.CONTINUE:
                return self.finish_early(status)
            self.index += 1
            if self.YIELDS_BETWEEN_CHILDREN and was_idle and self.index < len(self.children):
                # A child that finished on its first tick: give the tick back, and ask to be re-ticked at once.
                self.emit_wake_up_signal()
                return Status.RUNNING
        self.reset_children()
        self.index = 0
        return self.CONTINUE

    def finish_early(self, status: Status) -> Status:
        self.reset_children()
        self.index = 0
        return status

    def on_halt(self) -> None:
        self.index = 0


class Sequence(_InOrder):
    """Tick children in order while they succeed; resume a RUNNING child; any FAILURE restarts from the first.

    SUCCESS when every child has succeeded, FAILURE as soon as one fails (all children reset, the
    next tick starts again at child 0), RUNNING while the current child runs (the next tick resumes
    it without re-ticking the earlier ones). Children that finish at once are all ticked within
    one tick (BT.CPP's Sequence is not asynch). Halting restarts it at child 0.
    """

    NODE_ID = "Sequence"
    CONTINUE = Status.SUCCESS


class SequenceWithMemory(_InOrder):
    """A Sequence that remembers its place across FAILURE and halts: it resumes at the child that failed.

    Like Sequence, except that a failing child does not send it back to child 0: the children from
    the failed one on are reset, and the next tick re-ticks the failed child. Halting keeps the
    index too. The index returns to 0 only when all children have succeeded. A child that
    succeeds on its first tick is followed by RUNNING and a wake-up request (the runner re-ticks
    at once, within the same control period), as BT.CPP's sequence_with_memory_node.cpp does.
    """

    NODE_ID = "SequenceWithMemory"
    CONTINUE = Status.SUCCESS
    YIELDS_BETWEEN_CHILDREN = True

    def finish_early(self, status: Status) -> Status:
        for child in self.children[self.index :]:
            reset(child)
        return status

    def on_halt(self) -> None:
        # BT.CPP keeps the index on halt: that is what the memory is for.
        return None


class Fallback(_InOrder):
    """Try children in order until one succeeds; resume a RUNNING child without re-trying earlier ones.

    SUCCESS as soon as a child succeeds (all reset, the next tick starts at child 0), FAILURE when
    every child has failed, RUNNING while the current child runs. Halting restarts it at child 0.
    """

    NODE_ID = "Fallback"
    CONTINUE = Status.FAILURE


class _Reactive(Control):
    """Every child from the first on each tick; CONTINUE moves on; RUNNING resets all other children."""

    CONTINUE: typing.ClassVar[Status]

    def decide(self) -> TickGenerator:
        for index, child in enumerate(self.children):
            status = yield from self.tick_child(child)
            if status == Status.RUNNING:
                for other_index, other in enumerate(self.children):
                    if other_index != index:
                        reset(other)
                return Status.RUNNING
            if status != self.CONTINUE:
                self.reset_children()
                return status
        self.reset_children()
        return self.CONTINUE


class ReactiveSequence(_Reactive):
    """Re-tick every child from the first on each tick; any FAILURE fails it; a RUNNING child halts the others.

    Use it to guard a running action with conditions that are re-checked every tick: when an
    earlier child fails, the running later child is halted and the sequence FAILS.
    """

    NODE_ID = "ReactiveSequence"
    CONTINUE = Status.SUCCESS


class ReactiveFallback(_Reactive):
    """Re-tick every child from the first on each tick; the first SUCCESS wins; a RUNNING child halts the others.

    A higher-priority child that starts succeeding or running pre-empts a lower one that was
    running: the lower one is halted.
    """

    NODE_ID = "ReactiveFallback"
    CONTINUE = Status.FAILURE


class Parallel(Control):
    """Tick unfinished children every tick; ``success_count`` successes succeed, ``failure_count`` failures fail.

    Negative counts count from the number of children, Python style: -1 means all of them (the
    default for success_count), and counts below -(n+1) mean 0. The counts are checked after each
    child is ticked, so a count of 0 is met right after the first child. A child that has finished
    is not ticked again until the Parallel finishes. It fails early once enough successes have
    become impossible. On finishing, the running children are halted. A count above the number of
    children is refused when the file is loaded, and is a TreeError when read from the blackboard
    (BT.CPP's parallel_node.cpp throws in both cases).
    """

    NODE_ID = "Parallel"
    PORTS = (
        input_port("success_count", int, default=-1, description="successes needed to succeed; -1 = all children"),
        input_port("failure_count", int, default=1, description="failures that make it fail; -1 = all children"),
    )

    def __init__(self, *args: typing.Any, **kwargs: typing.Any):
        super().__init__(*args, **kwargs)
        self.completed: set[int] = set()
        self.successes = 0
        self.failures = 0

    @classmethod
    def check(cls, literals: typing.Mapping[str, typing.Any], children: int) -> list[str]:
        problems = []
        for port in ("success_count", "failure_count"):
            count = literals.get(port)
            # BT.CPP throws only when the threshold exceeds the child count (negative counts map to >= 0).
            if count is not None and cls.threshold(count, children) > children:
                problems.append(f"{port}={count} can never be reached with {_children(children)}")
        return problems

    @staticmethod
    def threshold(count: int, children: int) -> int:
        """BT.CPP's successThreshold/failureThreshold: a negative count counts from the child count, floored at 0."""
        return max(children + count + 1, 0) if count < 0 else count

    def decide(self) -> TickGenerator:
        children = len(self.children)
        thresholds = {}
        for port in ("success_count", "failure_count"):
            count = self.get_input(port)
            thresholds[port] = self.threshold(count, children)
            if thresholds[port] > children:
                raise TreeError(
                    f"{describe_node(self)}: {port} is {count}, more than its {_children(children)}, so it can "
                    f"never be reached (BT.CPP refuses this too); bind {port} to a smaller number"
                )
        success_needed, failure_limit = thresholds["success_count"], thresholds["failure_count"]
        for index, child in enumerate(self.children):
            if index not in self.completed:
                status = yield from self.tick_child(child)
                if status == Status.SUCCESS:
                    self.completed.add(index)
                    self.successes += 1
                elif status == Status.FAILURE:
                    self.completed.add(index)
                    self.failures += 1
            # Checked after every child, as BT.CPP does: a threshold of 0 is met after the first child.
            if self.successes >= success_needed:
                self._finish()
                return Status.SUCCESS
            if children - self.failures < success_needed or self.failures == failure_limit:
                self._finish()
                return Status.FAILURE
        return Status.RUNNING

    def _finish(self) -> None:
        self.on_halt()
        self.reset_children()

    def on_halt(self) -> None:
        self.completed.clear()
        self.successes = 0
        self.failures = 0


class IfThenElse(Control):
    """Two or three children: if the first succeeds, run the second, else the third (or FAIL when there is none).

    The condition (first child) is ticked once per activation; a running branch keeps running
    without re-checking it. A failing THEN branch makes the node FAIL: it never falls through to
    ELSE (which a Fallback over a Sequence would do). With two children a failing condition makes
    it FAIL at once, leaving the children as they are (BT.CPP's if_then_else_node.cpp).
    """

    NODE_ID = "IfThenElse"
    CHILDREN = (2, 3)

    def __init__(self, *args: typing.Any, **kwargs: typing.Any):
        super().__init__(*args, **kwargs)
        self.branch = 0

    def decide(self) -> TickGenerator:
        if self.branch == 0:
            condition = yield from self.tick_child(self.children[0])
            if condition == Status.RUNNING:
                return Status.RUNNING
            if condition == Status.SUCCESS:
                self.branch = 1
            elif len(self.children) == 3:
                self.branch = 2
            else:
                # BT.CPP returns the condition's FAILURE as it is, without resetting the children.
                return Status.FAILURE
        status = yield from self.tick_child(self.children[self.branch])
        if status == Status.RUNNING:
            return Status.RUNNING
        self.reset_children()
        self.branch = 0
        return status

    def on_halt(self) -> None:
        self.branch = 0


class WhileDoElse(Control):
    """Two or three children, reactive: every tick re-checks the first; SUCCESS runs the second, FAILURE the third.

    When the condition's answer changes, the branch that was running is halted and the other one
    runs, within the same tick. With two children a failing condition makes the node FAIL and
    halts the running DO branch. A RUNNING condition makes it RUNNING without touching the
    branches (BT.CPP's while_do_else_node.cpp).
    """

    NODE_ID = "WhileDoElse"
    CHILDREN = (2, 3)

    def decide(self) -> TickGenerator:
        condition = yield from self.tick_child(self.children[0])
        if condition == Status.RUNNING:
            return Status.RUNNING
        if condition == Status.SUCCESS:
            if len(self.children) == 3:
                reset(self.children[2])
            status = yield from self.tick_child(self.children[1])
        elif len(self.children) == 3:
            reset(self.children[1])
            status = yield from self.tick_child(self.children[2])
        else:
            status = Status.FAILURE
        if status == Status.RUNNING:
            return Status.RUNNING
        self.reset_children()
        return status


NODES = (Sequence, SequenceWithMemory, ReactiveSequence, Fallback, ReactiveFallback, Parallel, IfThenElse, WhileDoElse)
