"""The long-running-leaf base with a fake operation: start, poll, cancel, timeout, error codes on ports and trace."""

from __future__ import annotations

import enum
import io
import json
from dataclasses import dataclass

import pytest
from py_trees.common import Status

from autotrans.behaviours.base import Action
from autotrans.behaviours.long_running import Abort, LongRunningAction, ReportsErrors, error_ports, long_running_ports
from autotrans.behaviours.ports import input_port
from autotrans.config import Config
from autotrans.engine.loader import load
from autotrans.engine.registry import BUILTIN_MODULES, Registry, node_classes
from autotrans.engine.runner import PlainClock, Runner, Trace
from autotrans.errors import InputError
from autotrans.testing import F, FakeClock, R, S, make_node, read_blackboard, seed_blackboard, tick


@dataclass
class FakeOperation:
    """What the fake action drives: finishes after ``steps`` polls, or fails; counts starts and cancels."""

    steps: int = 3
    refuse_start: bool = False
    fail_at: int | None = None
    starts: int = 0
    polls: int = 0
    cancels: int = 0

    def start(self) -> bool:
        self.starts += 1
        self.polls = 0
        return not self.refuse_start

    def poll(self) -> str:
        self.polls += 1
        if self.fail_at is not None and self.polls >= self.fail_at:
            return "blocked"
        return "done" if self.polls >= self.steps else "moving"


OPERATION = FakeOperation()


class MoveError(enum.IntEnum):
    NONE = 0
    INVALID_INPUT = 901
    TIMEOUT = 902
    REFUSED = 903
    BLOCKED = 904


class FakeMove(LongRunningAction):
    """Drive the fake operation to a goal."""

    NODE_ID = "FakeMove"
    PORTS = (input_port("goal", int, required=True, description="where to"), *long_running_ports())
    ERROR_CODES = MoveError

    def start(self) -> None:
        self.goal = self.get_input("goal")
        if not OPERATION.start():
            raise Abort(MoveError.REFUSED, f"goal {self.goal} refused")

    def poll(self) -> Status:
        state = OPERATION.poll()
        if state == "blocked":
            raise Abort(MoveError.BLOCKED, "the way is blocked")
        return Status.SUCCESS if state == "done" else Status.RUNNING

    def cancel(self) -> None:
        OPERATION.cancels += 1

    def summary_of_success(self) -> str:
        return f"reached goal {self.goal}"


def registry() -> Registry:
    reg = Registry()
    for cls in node_classes(BUILTIN_MODULES):
        reg.register(cls, builtin=True)
    reg.register(FakeMove)
    return reg


@pytest.fixture(autouse=True)
def _fresh_operation():
    global OPERATION
    OPERATION = FakeOperation()
    yield


def make_move(clock: FakeClock, **ports: str):
    bound = {"goal": "7", "error_code": "{code}", "error_msg": "{msg}", **ports}
    return make_node("FakeMove", ports=bound, resources={"clock": clock}, registry=registry())


def test_starts_once_polls_each_tick_and_reports_success_on_its_ports():
    move = make_move(FakeClock())
    assert [tick(move) for _ in range(3)] == [R, R, S]
    assert OPERATION.starts == 1 and OPERATION.polls == 3 and OPERATION.cancels == 0
    assert read_blackboard("code") == 0 and read_blackboard("msg") == ""
    assert move.summary() == "reached goal 7"
    assert move.trace_fields() == {"error_code": 0, "error_name": "NONE", "error_msg": ""}


def test_a_failure_while_polling_cancels_and_writes_the_code_and_message():
    OPERATION.fail_at = 2
    move = make_move(FakeClock())
    assert [tick(move) for _ in range(2)] == [R, F]
    assert OPERATION.cancels == 1
    assert read_blackboard("code") == MoveError.BLOCKED == 904 and read_blackboard("msg") == "the way is blocked"
    assert move.feedback_message == "the way is blocked" and move.summary() == ""


def test_a_refused_start_fails_on_the_first_tick_without_polling():
    OPERATION.refuse_start = True
    move = make_move(FakeClock())
    assert tick(move) == F
    assert OPERATION.polls == 0 and read_blackboard("code") == MoveError.REFUSED
    assert read_blackboard("msg") == "goal 7 refused"


def test_halting_a_running_action_cancels_it_once_and_a_finished_one_not_at_all():
    move = make_move(FakeClock())
    assert tick(move) == R
    move.stop(Status.INVALID)
    assert OPERATION.cancels == 1
    OPERATION.steps = 1
    assert tick(move) == S and OPERATION.starts == 2  # a new run after the halt starts afresh
    move.stop(Status.INVALID)
    assert OPERATION.cancels == 1


def test_the_timeout_counts_the_simulated_clock_then_cancels_with_TIMEOUT():
    OPERATION.steps = 1000
    clock = FakeClock()
    move = make_move(clock, timeout_msec="250")
    for _ in range(2):
        assert tick(move) == R
        clock.advance(0.1)
    assert tick(move) == R  # 0.2 s
    clock.advance(0.05)
    assert tick(move) == F  # 0.25 s: out of time
    assert OPERATION.cancels == 1 and read_blackboard("code") == MoveError.TIMEOUT
    assert "timed out after 250 ms" in read_blackboard("msg")


def test_an_unreadable_input_fails_with_INVALID_INPUT():
    move = make_move(FakeClock(), goal="{goal}")
    assert tick(move) == F
    assert read_blackboard("code") == MoveError.INVALID_INPUT and "nothing has written" in read_blackboard("msg")
    seed_blackboard({"goal": "seven"})
    assert tick(move) == F and read_blackboard("code") == MoveError.INVALID_INPUT


def test_error_codes_reach_the_trace_and_the_run_result(tmp_path):
    OPERATION.fail_at = 3
    tree = tmp_path / "move.xml"
    tree.write_text(
        '<root BTCPP_format="4"><BehaviorTree ID="T"><Sequence>'
        '<FakeMove name="go" goal="3" error_code="{code}"/><AlwaysSuccess/></Sequence></BehaviorTree></root>'
    )
    loaded = load(tree, registry=registry())
    config = Config()
    clock = PlainClock(config.engine.tick_rate_hz)
    stream = io.StringIO()
    result = Runner(loaded, config, clock, clock.step, trace=Trace(stream)).run()
    assert result.status == "FAILURE"
    assert result.errors == (
        {"node": "Sequence/go", "error_code": 904, "error_name": "BLOCKED", "error_msg": "the way is blocked"},
    )
    records = [json.loads(line) for line in stream.getvalue().splitlines()]
    failed = [r for r in records if r["type"] == "status" and r["node"] == "Sequence/go" and r["to"] == "FAILURE"]
    assert failed[0]["error_code"] == 904 and failed[0]["error_name"] == "BLOCKED"
    assert failed[0]["error_msg"] == "the way is blocked"
    assert [r["value"] for r in records if r["type"] == "blackboard" and r["key"] == "code"] == [904]


def test_a_negative_timeout_in_a_tree_file_is_refused_at_load(tmp_path):
    tree = tmp_path / "move.xml"
    tree.write_text(
        '<root BTCPP_format="4"><BehaviorTree ID="T"><FakeMove goal="1" timeout_msec="-5"/></BehaviorTree></root>'
    )
    with pytest.raises(InputError, match="timeout_msec=-5"):
        load(tree, registry=registry())


def test_the_registry_refuses_malformed_error_codes_and_unknown_resources():
    class NoTimeout(enum.IntEnum):
        NONE = 0
        INVALID_INPUT = 1

    class NotZero(enum.IntEnum):
        NONE = 5
        INVALID_INPUT = 1

    class Codes(enum.IntEnum):
        NONE = 0
        INVALID_INPUT = 1

    class LacksTimeout(FakeMove):
        NODE_ID = "LacksTimeout"
        ERROR_CODES = NoTimeout

    class NoneIsNotZero(ReportsErrors, Action):
        NODE_ID = "NoneIsNotZero"
        PORTS = error_ports()
        ERROR_CODES = NotZero

    class NoPorts(ReportsErrors, Action):
        NODE_ID = "NoPorts"
        ERROR_CODES = Codes

    class WantsMap(Action):
        NODE_ID = "WantsMap"
        REQUIRES = ("map",)

    for cls, message in (
        (LacksTimeout, "lacks TIMEOUT"),
        (NoneIsNotZero, "NONE must be 0"),
        (NoPorts, "declare the error ports"),
        (WantsMap, "map, which are no run resources"),
    ):
        with pytest.raises(ValueError, match=message):
            Registry().register(cls)
