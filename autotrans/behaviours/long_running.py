"""Machine-readable outcomes for leaves, and the base of long-running actions (Nav2's BtActionNode).

**Error codes.** A leaf that fails for reasons the experiments classify mixes in :class:`ReportsErrors`
and sets ``ERROR_CODES`` to its own :class:`enum.IntEnum`. Every such enum has ``NONE = 0`` (success,
as Nav2's ``NONE``) and ``INVALID_INPUT`` (an input port could not be read); numbers are unique per
node family (Nav2 gives each action server its own range), so a code alone says where it came from.
When the node finishes, its code (the enum's number, as Nav2 writes ``error_code_id``) and message go
to the output ports ``error_code`` and ``error_msg`` when the tree binds them, and always to the
node's trace record (``error_code``, ``error_name``, ``error_msg``).

**Long-running actions.** :class:`LongRunningAction` does the py_trees lifecycle once for every
action that drives something over many ticks (navigation, arm motion): the subclass starts its
operation in :meth:`~LongRunningAction.start` (called from ``initialise``), reports progress from
:meth:`~LongRunningAction.poll` (called from ``update``, never blocking) and stops it in
:meth:`~LongRunningAction.cancel` (called when the node is halted, ``terminate(INVALID)``, and when it
times out). The optional ``timeout_msec`` port bounds the operation on the run's simulated clock;
running out cancels the operation and fails with the node's ``TIMEOUT`` code. Any step fails with a
code by raising :class:`Abort`.
"""

from __future__ import annotations

import abc
import enum
from collections.abc import Mapping
from typing import Any, ClassVar

from py_trees.common import Status

from autotrans.behaviours.base import Action, PortedNode
from autotrans.behaviours.ports import Port, input_port, output_port

#: Members every error-code enum must have, and those a long-running action's enum must have too.
REQUIRED_CODES = ("NONE", "INVALID_INPUT")
LONG_RUNNING_CODES = ("TIMEOUT",)


def error_ports() -> tuple[Port, ...]:
    """The output ports through which a node reports its outcome (add them to the node's PORTS)."""
    return (
        output_port("error_code", int, description="0 on success, else the node's error code (see its docs)"),
        output_port("error_msg", str, description="why the node failed; empty on success"),
    )


def check_error_codes(cls: type[PortedNode]) -> None:
    """Refuse a node class whose error codes are malformed (the registry calls this for every class).

    Raises:
        ValueError: when ``ERROR_CODES`` lacks a required member, ``NONE`` is not 0, or the error ports are
            not declared.
    """
    if not issubclass(cls, ReportsErrors):
        return
    codes = cls.ERROR_CODES
    needed = REQUIRED_CODES + (LONG_RUNNING_CODES if issubclass(cls, LongRunningAction) else ())
    absent = [name for name in needed if name not in codes.__members__]
    if absent:
        raise ValueError(f"{cls.NODE_ID}: ERROR_CODES {codes.__name__} lacks {', '.join(absent)}")
    if codes["NONE"] != 0:
        raise ValueError(f"{cls.NODE_ID}: {codes.__name__}.NONE must be 0")
    declared = {port.name for port in cls.PORTS}
    if not {"error_code", "error_msg"} <= declared:
        raise ValueError(f"{cls.NODE_ID}: declare the error ports (PORTS = (..., *error_ports()))")


class Abort(Exception):
    """Raised by a step of a :class:`ReportsErrors` node to fail with ``code`` and ``message``."""

    def __init__(self, code: enum.IntEnum, message: str) -> None:
        super().__init__(message)
        self.code = code
        self.message = message


class ReportsErrors(PortedNode):
    """Mixin for leaves that finish with a machine-readable outcome (an error code and a message)."""

    ERROR_CODES: ClassVar[type[enum.IntEnum]]

    error_code: enum.IntEnum | None = None
    error_msg: str = ""

    def clear_outcome(self) -> None:
        """Forget the last outcome (at the start of a new run of the node)."""
        self.error_code = None
        self.error_msg = ""

    def succeed(self) -> Status:
        """Record success (code NONE) on the ports and return SUCCESS."""
        self._report(self.ERROR_CODES["NONE"], "")
        return Status.SUCCESS

    def fail(self, code: enum.IntEnum, message: str) -> Status:
        """Record ``code`` and ``message`` (also as the feedback) on the ports and return FAILURE."""
        if not isinstance(code, self.ERROR_CODES) or code == 0:
            raise ValueError(f"{self.NODE_ID} fails with a code of {self.ERROR_CODES.__name__} other than NONE")
        self.feedback_message = message
        self._report(code, message)
        return Status.FAILURE

    def input_failed(self, message: str) -> None:
        self._report(self.ERROR_CODES["INVALID_INPUT"], message)

    def trace_fields(self) -> dict[str, Any]:
        if self.error_code is None:
            return {}
        return {"error_code": int(self.error_code), "error_name": self.error_code.name, "error_msg": self.error_msg}

    def _report(self, code: enum.IntEnum, message: str) -> None:
        self.error_code, self.error_msg = code, message
        self.set_output("error_code", int(code))
        self.set_output("error_msg", message)


class LongRunningAction(ReportsErrors, Action):
    """Base of actions that run an operation over many ticks: start, poll, cancel, timeout, error codes.

    Subclasses implement :meth:`start`, :meth:`poll` and :meth:`cancel`, set ``ERROR_CODES`` (with
    ``NONE``, ``INVALID_INPUT`` and ``TIMEOUT``) and declare ``PORTS = (..., *long_running_ports())``.
    """

    REQUIRES: ClassVar[tuple[str, ...]] = ("clock",)

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.started_at = 0.0
        self._start_failure: Abort | None = None

    @classmethod
    def check(cls, literals: Mapping[str, Any], children: int) -> list[str]:
        timeout = literals.get("timeout_msec")
        if timeout is not None and timeout < 0:
            return [f"timeout_msec={timeout} must be 0 (no timeout) or a positive number of milliseconds"]
        return []

    # -- what subclasses implement ----------------------------------------------------------------

    @abc.abstractmethod
    def start(self) -> None:
        """Begin the operation without waiting for it (read inputs here); raise :class:`Abort` to fail at once."""

    @abc.abstractmethod
    def poll(self) -> Status:
        """RUNNING while the operation goes on, SUCCESS when it is done; raise :class:`Abort` to fail."""

    @abc.abstractmethod
    def cancel(self) -> None:
        """Stop the operation (the node was halted, or it timed out); must not block."""

    def summary_of_success(self) -> str:
        """One line on what the operation achieved (override; shown by ``autotrans run``)."""
        return ""

    # -- the lifecycle, done once here ------------------------------------------------------------

    def elapsed(self) -> float:
        """Simulated seconds since the operation started."""
        return self.resources.need_clock().now() - self.started_at

    def initialise(self) -> None:
        self.clear_outcome()
        self._start_failure = None
        self.started_at = self.resources.need_clock().now()
        try:
            self.start()
        except Abort as abort:
            self._start_failure = abort

    def update(self) -> Status:
        if self._start_failure is not None:
            return self.fail(self._start_failure.code, self._start_failure.message)
        try:
            status = self.poll()
        except Abort as abort:
            self.cancel()
            return self.fail(abort.code, abort.message)
        if status == Status.SUCCESS:
            return self.succeed()
        if status == Status.FAILURE:
            raise RuntimeError(f"{self.NODE_ID}.poll() returned FAILURE; raise Abort(code, message) instead")
        timeout_ms = self.get_input("timeout_msec")
        if timeout_ms and self.elapsed() * 1000.0 >= timeout_ms - 1e-6:
            self.cancel()
            return self.fail(
                self.ERROR_CODES["TIMEOUT"], f"timed out after {timeout_ms} ms of simulated time; cancelled"
            )
        return Status.RUNNING

    def terminate(self, new_status: Status) -> None:
        # Halted while the operation was under way: cancel it (BT.CPP's halt(), Nav2's cancelGoal()).
        if new_status == Status.INVALID and self.status == Status.RUNNING:
            self.cancel()

    def summary(self) -> str:
        return self.summary_of_success() if self.error_code == self.ERROR_CODES["NONE"] else ""


def long_running_ports() -> tuple[Port, ...]:
    """The ports every long-running action has: the optional timeout and the error ports."""
    return (
        input_port(
            "timeout_msec",
            int,
            default=0,
            description="simulated milliseconds before the operation is cancelled as TIMEOUT; 0 = no timeout",
        ),
        *error_ports(),
    )
