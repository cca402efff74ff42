"""BT.CPP's tick model (tickExactlyOnce, emitWakeUpSignal, tickOnce) and the conformance fixes, tick by tick.

Each test follows an upstream gtest (gtest_sequence, gtest_wakeup, gtest_if_then_else,
gtest_while_do_else, gtest_parallel, gtest_decorator) in its own words: per tick, the node's
status and its children's tick counts.
"""

from __future__ import annotations

import pytest
from py_trees.common import Status

from autotrans.behaviours.base import Action, TreeError, take_wake_up_signal
from autotrans.config import Config
from autotrans.config_loading import set_value
from autotrans.engine.loader import load
from autotrans.engine.runner import PlainClock, Runner, tick_period
from autotrans.testing import F, FakeClock, R, S, Scripted, make_node, tick, tick_exactly_once

I = Status.INVALID  # noqa: E741


def doc(body: str) -> str:
    return f'<root BTCPP_format="4">\n{body}\n</root>\n'


def runner_for(text: str, budget: float = 10.0, max_loops: int | None = None) -> Runner:
    config = set_value(Config(), "run.time_budget_s", str(budget), "test")
    if max_loops is not None:
        config = set_value(config, "engine.max_loops_per_tick", str(max_loops), "test")
    clock = PlainClock(config.engine.tick_rate_hz)
    return Runner(load("t.xml", text=text), config, clock, clock.step)


# --- which nodes yield between synchronous children ------------------------------------------------


def test_sequence_with_memory_yields_after_each_synchronous_child_and_asks_to_be_woken():
    a, b, c = Scripted("a", [S]), Scripted("b", [S]), Scripted("c", [S])
    seq = make_node("SequenceWithMemory", children=[a, b, c])
    assert tick_exactly_once(seq) == R and take_wake_up_signal(seq)
    assert (a.ticks, b.ticks, c.ticks) == (1, 0, 0)
    assert tick_exactly_once(seq) == R and take_wake_up_signal(seq)
    assert (a.ticks, b.ticks, c.ticks) == (1, 1, 0)
    assert tick_exactly_once(seq) == S and not take_wake_up_signal(seq)  # no wake-up after the last child
    assert (a.ticks, b.ticks, c.ticks) == (1, 1, 1)


def test_sequence_with_memory_finishes_synchronous_children_within_one_period():
    a, b, c = Scripted("a", [S]), Scripted("b", [S]), Scripted("c", [S])
    seq = make_node("SequenceWithMemory", children=[a, b, c])
    assert tick(seq) == S
    assert (a.ticks, b.ticks, c.ticks) == (1, 1, 1)


def test_sequence_with_memory_after_an_asynchronous_child_goes_on_within_the_tick():
    a, b = Scripted("a", [R, S]), Scripted("b", [S])
    seq = make_node("SequenceWithMemory", children=[a, b])
    assert tick_exactly_once(seq) == R and not take_wake_up_signal(seq)
    assert tick_exactly_once(seq) == S  # a was RUNNING before, so b runs in the same tick
    assert (a.ticks, b.ticks) == (2, 1)


@pytest.mark.parametrize("node_id", ["Sequence", "Fallback", "ReactiveSequence", "ReactiveFallback"])
def test_sequence_fallback_and_reactive_run_synchronous_children_in_one_tick(node_id):
    # sequence_node.cpp / fallback_node.cpp wake up only when asynch (AsyncSequence); the reactive ones never.
    result = S if "Sequence" in node_id else F
    a, b, c = (Scripted(name, [result]) for name in "abc")
    node = make_node(node_id, children=[a, b, c])
    assert tick_exactly_once(node) == result and not take_wake_up_signal(node)
    assert (a.ticks, b.ticks, c.ticks) == (1, 1, 1)


def test_a_wake_up_under_a_parent_reaches_the_top_of_the_tree():
    leaf = Scripted("leaf", [S])
    repeat = make_node("Repeat", ports={"num_cycles": "2"}, children=[leaf])
    root = make_node("Inverter", children=[repeat])
    assert tick_exactly_once(root) == R and take_wake_up_signal(root)
    assert tick(root) == F  # Repeat finishes within the period; the Inverter maps it


def test_tick_period_stops_at_max_loops_and_when_the_root_finishes():
    leaf = Scripted("leaf", [S])
    repeat = make_node("Repeat", ports={"num_cycles": "10"}, children=[leaf])
    assert tick_period(repeat.tick_once, repeat, max_loops=4) == 4 and repeat.status == R
    assert tick_period(repeat.tick_once, repeat, max_loops=100) == 6 and repeat.status == S


def test_the_runner_re_ticks_within_one_control_period():
    text = doc(
        '<BehaviorTree ID="A"><Sequence><RetryUntilSuccessful num_attempts="5"><AlwaysFailure/>'
        "</RetryUntilSuccessful></Sequence></BehaviorTree>"
    )
    result = runner_for(text).run()
    assert result.status == "FAILURE" and result.ticks == 1 and result.sim_time == 0.0


def test_the_runner_bounds_the_re_ticks_and_then_lets_time_move():
    text = doc('<BehaviorTree ID="A"><Repeat num_cycles="-1"><AlwaysSuccess/></Repeat></BehaviorTree>')
    runner = runner_for(text, budget=0.1, max_loops=3)
    result = runner.run()
    assert result.status == "BUDGET" and result.ticks == 5  # periods at 0, 25, 50, 75, 100 ms


# --- INVALID is an error naming the leaf -----------------------------------------------------------


class _ReturnsInvalid(Action):
    NODE_ID = ""

    def update(self) -> Status:
        return Status.INVALID


def test_a_child_returning_invalid_is_a_tree_error_naming_it():
    leaf = _ReturnsInvalid("broken")
    leaf.source = "t.xml:4:5"
    seq = make_node("Sequence", children=[Scripted("a", [S]), leaf])
    with pytest.raises(TreeError, match=r"^t\.xml:4:5: _ReturnsInvalid 'broken' returned INVALID"):
        tick(seq)


def test_a_root_returning_invalid_is_a_tree_error_too():
    with pytest.raises(TreeError, match="'alone' returned INVALID"):
        tick(Scripted("alone", [I]))


def test_the_runner_ends_a_run_whose_leaf_returns_invalid_as_an_error():
    text = doc('<BehaviorTree ID="A"><Sequence><Sleep msec="100"/></Sequence></BehaviorTree>')
    runner = runner_for(text)
    sleep = runner.root.children[0]
    sleep.update = lambda: Status.INVALID  # type: ignore[method-assign]
    result = runner.run()
    assert result.status == "ERROR" and "Sleep returned INVALID" in result.reason and result.ticks == 0


class RecordingTrace:
    """A trace that keeps its records in memory."""

    def __init__(self) -> None:
        self.records: list[dict] = []

    def write(self, record: dict) -> None:
        self.records.append(record)


def test_an_exception_out_of_a_node_ends_the_run_as_an_error_with_its_traceback_in_the_trace():
    text = doc('<BehaviorTree ID="A"><Sequence><Sleep msec="100"/><Sleep msec="100"/></Sequence></BehaviorTree>')
    runner = runner_for(text)
    runner.trace = trace = RecordingTrace()
    sleep = runner.root.children[1]

    def broken() -> Status:
        raise RuntimeError("TOPP-RA could not time a segment")

    sleep.update = broken  # type: ignore[method-assign]
    result = runner.run()
    assert result.status == "ERROR" and "RuntimeError: TOPP-RA could not time a segment" in result.reason
    errors = [r for r in trace.records if r.get("type") == "error"]
    assert len(errors) == 1 and "Traceback" in errors[0]["traceback"] and "broken" in errors[0]["traceback"]
    assert trace.records[-1]["type"] == "end" and trace.records[-1]["status"] == "ERROR"


# --- IfThenElse, WhileDoElse -----------------------------------------------------------------------


def test_if_then_else_with_two_children_fails_without_resetting_them():
    condition, then = Scripted("if", [F]), Scripted("then", [S])
    node = make_node("IfThenElse", children=[condition, then])
    assert tick(node) == F
    assert condition.status == F and then.ticks == 0  # if_then_else_node.cpp returns without resetChildren


def test_if_then_else_runs_the_chosen_branch_without_re_checking():
    condition, then, other = Scripted("if", [S, F]), Scripted("then", [R, R, S]), Scripted("else", [S])
    node = make_node("IfThenElse", children=[condition, then, other])
    assert [tick(node) for _ in range(3)] == [R, R, S]
    assert (condition.ticks, then.ticks, other.ticks) == (1, 3, 0)
    assert [condition.status, then.status] == [I, I]


def test_while_do_else_halts_the_else_branch_when_the_condition_turns_true():
    condition = Scripted("while", [F, F, S])
    do, other = Scripted("do", [S]), Scripted("else", [R])
    node = make_node("WhileDoElse", children=[condition, do, other])
    assert [tick(node) for _ in range(2)] == [R, R]
    assert tick(node) == S  # the condition changed: else is halted and do runs in the same tick
    assert (other.halts, do.ticks) == (1, 1)


def test_while_do_else_halts_the_do_branch_when_the_condition_turns_false():
    condition = Scripted("while", [S, F])
    do, other = Scripted("do", [R]), Scripted("else", [F])
    node = make_node("WhileDoElse", children=[condition, do, other])
    assert tick(node) == R
    assert tick(node) == F  # else ran and failed; do was halted first
    assert (do.halts, other.ticks) == (1, 1)


def test_while_do_else_with_two_children_halts_do_and_fails():
    condition, do = Scripted("while", [S, F]), Scripted("do", [R])
    node = make_node("WhileDoElse", children=[condition, do])
    assert [tick(node), tick(node)] == [R, F]
    assert do.halts == 1 and do.status == I


# --- Parallel thresholds ---------------------------------------------------------------------------


def test_parallel_success_count_zero_succeeds_after_the_first_child():
    a, b = Scripted("a", [R]), Scripted("b", [R])
    node = make_node("Parallel", ports={"success_count": "0"}, children=[a, b])
    assert tick(node) == S
    assert (a.ticks, b.ticks, a.halts) == (1, 0, 1)  # checked after each child; the running one is halted


def test_parallel_counts_below_minus_n_plus_one_mean_zero():
    a, b = Scripted("a", [R]), Scripted("b", [R])
    node = make_node("Parallel", ports={"success_count": "-1", "failure_count": "-9"}, children=[a, b])
    assert tick(node) == F  # a failure threshold of 0 is met at once (as BT.CPP)
    assert (a.ticks, b.ticks) == (1, 0)


def test_parallel_negative_success_counts_count_from_the_children():
    # gtest_parallel's Threshold_neg2: -2 of 3 children means 2.
    a, b, c = Scripted("a", [S]), Scripted("b", [R, S]), Scripted("c", [R])
    node = make_node("Parallel", ports={"success_count": "-2"}, children=[a, b, c])
    assert tick(node) == R
    assert tick(node) == S
    assert c.halts == 1 and (a.ticks, b.ticks, c.ticks) == (1, 2, 1)


def test_parallel_threshold_above_the_children_from_the_blackboard_is_a_tree_error():
    from autotrans.testing import seed_blackboard

    node = make_node("Parallel", ports={"failure_count": "{limit}"}, children=[Scripted("a", [R])])
    seed_blackboard({"limit": "3"})
    with pytest.raises(TreeError, match="failure_count is 3, more than its 1 child"):
        tick(node)


# --- autotrans.testing -----------------------------------------------------------------------------


def test_make_node_keeps_the_resources_of_children_built_before():
    own_clock, other_clock = FakeClock(), FakeClock()
    sleep = make_node("Sleep", ports={"msec": "50"}, resources={"clock": own_clock})
    timeout = make_node("Timeout", ports={"msec": "1000"}, children=[sleep], resources={"clock": other_clock})
    assert sleep.resources.clock is own_clock and timeout.resources.clock is other_clock
    assert tick(timeout) == R
    own_clock.advance(0.05)
    assert tick(timeout) == S


def test_make_node_gives_its_resources_to_children_built_without_theirs():
    clock = FakeClock()
    sleep = make_node("Sleep", ports={"msec": "50"}, setup=False)
    parent = make_node("Inverter", children=[sleep], resources={"clock": clock})
    assert sleep.resources.clock is clock and tick(parent) == R


def test_status_records_carry_the_wall_seconds_each_leaf_computed():
    import time

    text = doc('<BehaviorTree ID="A"><Sequence><Sleep msec="100"/><Sleep msec="100"/></Sequence></BehaviorTree>')
    runner = runner_for(text)
    runner.trace = trace = RecordingTrace()
    slow = runner.root.children[1]
    update = slow.update

    def computing() -> Status:
        time.sleep(0.03)  # wall time spent computing, while simulated time stands still
        return update()

    slow.update = computing  # type: ignore[method-assign]
    assert runner.run().succeeded
    busy = {}
    for record in trace.records:
        if record.get("type") == "status":
            busy[record["node"]] = busy.get(record["node"], 0.0) + record["busy_s"]
    paths = sorted(busy)
    sleeps = [path for path in paths if "Sleep" in path]
    assert len(sleeps) == 2
    first, second = sorted(sleeps, key=lambda path: busy[path])
    assert busy[second] >= 0.03 * 4 * 0.9  # ticked about 4 times (100 ms at the tick rate) while RUNNING
    # The other nodes barely compute (a quarter of it leaves room for a loaded machine's preemptions).
    assert all(busy[path] < busy[second] / 4 for path in paths if path != second)
