"""BT.CPP v4's built-in actions: AlwaysSuccess, AlwaysFailure, Sleep, SetBlackboard."""

from __future__ import annotations

import typing

from py_trees.common import Status

from autotrans.behaviours.base import Action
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
    PORTS = (input_port("msec", int, required=True, description="simulated milliseconds to wait"),)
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
    """Write ``value`` to the entry ``output_key``: a literal is stored as text, ``{key}`` copies that entry."""

    NODE_ID = "SetBlackboard"
    PORTS = (
        input_port("value", str, required=True, description="text to store, or {key} to copy an entry"),
        # BT.CPP names the target entry here, written either as a plain key or as {key}.
        Port(
            "output_key",
            Direction.OUTPUT,
            str,
            required=True,
            key_name=True,
            description="the entry to write, e.g. goal or {goal}",
        ),
    )

    def update(self) -> Status:
        self.set_output("output_key", self.get_input("value"))
        return Status.SUCCESS


NODES = (AlwaysSuccess, AlwaysFailure, Sleep, SetBlackboard)
