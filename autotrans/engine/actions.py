"""BT.CPP v4's built-in actions: AlwaysSuccess, AlwaysFailure, Sleep, SetBlackboard."""

from __future__ import annotations

import typing

from py_trees.common import Status

from autotrans.behaviours.base import Action, InputUnavailable
from autotrans.behaviours.ports import Direction, Port, input_port
from autotrans.interfaces import Clock


class AlwaysSuccess(Action):
    """Return SUCCESS."""

    NODE_ID = "AlwaysSuccess"

    def update(self) -> Status:
        return Status.SUCCESS


class AlwaysFailure(Action):
    """Return FAILURE."""

    NODE_ID = "AlwaysFailure"

    def update(self) -> Status:
        return Status.FAILURE


class Sleep(Action):
    """RUNNING for ``msec`` simulated milliseconds, then SUCCESS."""

    NODE_ID = "Sleep"
    PORTS = (input_port("msec", int, required=True, minimum=0, description="simulated milliseconds to wait"),)
    REQUIRES = ("clock",)

    def __init__(self, *args: typing.Any, **kwargs: typing.Any):
        super().__init__(*args, **kwargs)
        self.started_at = 0.0

    def initialise(self) -> None:
        self.started_at = typing.cast(Clock, self.resources.clock).now()

    def update(self) -> Status:
        msec = self.get_input("msec")
        elapsed_ms = (typing.cast(Clock, self.resources.clock).now() - self.started_at) * 1000.0
        if elapsed_ms >= msec - 1e-6:
            self.feedback_message = f"slept {msec} ms"
            return Status.SUCCESS
        self.feedback_message = f"{elapsed_ms:.0f} of {msec} ms"
        return Status.RUNNING


class SetBlackboard(Action):
    """Write ``value`` to the entry named by ``output_key``: a literal is stored as text, ``{key}`` copies that entry.

    As BT.CPP's set_blackboard_node.h: ``output_key`` is an inout port whose value is the name of
    the entry to write, looked up in the node's blackboard scope. ``output_key="goal"`` writes the
    entry ``goal``; ``output_key="{k}"`` writes the entry whose name is the value of entry ``k``.
    """

    NODE_ID = "SetBlackboard"
    PORTS = (
        input_port("value", str, required=True, description="text to store, or {key} to copy an entry"),
        Port(
            "output_key",
            Direction.INOUT,
            str,
            required=True,
            description="the name of the entry to write: goal, or {k} for the entry named by k's value",
        ),
    )

    def update(self) -> Status:
        target = self.get_input("output_key")
        if not isinstance(target, str) or not target.strip():
            raise InputUnavailable(f"output_key is {target!r}, which names no blackboard entry; give an entry name")
        self.write_entry(self.scope.resolve(target.strip()), self.get_input("value"))
        return Status.SUCCESS
