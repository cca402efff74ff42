"""Every decorator and built-in action against its BT.CPP v4 meaning, tick by tick."""

from __future__ import annotations

import pytest
from py_trees.common import Status

from autotrans.behaviours.base import take_wake_up_signal
from autotrans.testing import (
    F,
    FakeClock,
    R,
    S,
    Scripted,
    make_node,
    read_blackboard,
    seed_blackboard,
    tick,
    tick_exactly_once,
)

I = Status.INVALID  # noqa: E741


@pytest.mark.parametrize(
    ("node_id", "child", "expected"),
    [
        ("Inverter", S, F),
        ("Inverter", F, S),
        ("Inverter", R, R),
        ("ForceSuccess", F, S),
        ("ForceSuccess", S, S),
        ("ForceSuccess", R, R),
        ("ForceFailure", S, F),
        ("ForceFailure", F, F),
        ("ForceFailure", R, R),
    ],
)
def test_status_mapping_decorators(node_id, child, expected):
    leaf = Scripted("leaf", [child])
    node = make_node(node_id, children=[leaf])
    assert tick(node) == expected
    assert leaf.status == (R if child == R else I)


def test_repeat_yields_and_asks_to_be_woken_after_each_synchronous_cycle():
    # gtest_decorator's RepeatTest with a synchronous child, one tickExactlyOnce at a time.
    leaf = Scripted("leaf", [S])
    node = make_node("Repeat", ports={"num_cycles": "3"}, children=[leaf])
    statuses, wake_ups = [], []
    for _ in range(3):
        statuses.append(tick_exactly_once(node))
        wake_ups.append(take_wake_up_signal(node))
    assert statuses == [R, R, S]
    assert wake_ups == [True, True, False]  # no wake-up after the last cycle
    assert leaf.ticks == 3 and leaf.status == I


def test_repeat_runs_all_synchronous_cycles_within_one_runner_period():
    leaf = Scripted("leaf", [S])
    node = make_node("Repeat", ports={"num_cycles": "3"}, children=[leaf])
    assert tick(node) == S  # the period re-ticks at once while Repeat asks to be woken
    assert leaf.ticks == 3
    assert tick(node) == S  # a new run counts from zero
    assert leaf.ticks == 6


def test_repeat_restarts_within_the_tick_after_an_asynchronous_child_completes():
    leaf = Scripted("leaf", [R, S, S])
    node = make_node("Repeat", ports={"num_cycles": "2"}, children=[leaf])
    assert tick_exactly_once(node) == R
    assert tick_exactly_once(node) == S  # the running child finished (cycle 1), cycle 2 ran within the same tick
    assert leaf.ticks == 3
    assert not take_wake_up_signal(node)  # the cycle after an asynchronous child needs no wake-up


def test_repeat_failure_fails_and_resets_count():
    leaf = Scripted("leaf", [S, F, S])
    node = make_node("Repeat", ports={"num_cycles": "3"}, children=[leaf])
    assert [tick_exactly_once(node) for _ in range(2)] == [R, F]
    assert [tick_exactly_once(node) for _ in range(3)] == [R, R, S]


def test_repeat_minus_one_is_forever_bounded_by_the_loops_per_period():
    leaf = Scripted("leaf", [S])
    node = make_node("Repeat", ports={"num_cycles": "-1"}, children=[leaf])
    assert all(tick(node, max_loops=7) == R for _ in range(5))
    assert leaf.ticks == 35  # 7 ticks per period, then time may move on


def test_retry_until_successful_gives_up_after_num_attempts():
    leaf = Scripted("leaf", [F])
    node = make_node("RetryUntilSuccessful", ports={"num_attempts": "3"}, children=[leaf])
    assert [tick_exactly_once(node) for _ in range(3)] == [R, R, F]
    assert leaf.ticks == 3
    assert tick(node) == F and leaf.ticks == 6  # one period runs all three attempts


def test_retry_until_successful_succeeds_on_first_success():
    leaf = Scripted("leaf", [F, S])
    node = make_node("RetryUntilSuccessful", ports={"num_attempts": "5"}, children=[leaf])
    assert [tick_exactly_once(node) for _ in range(2)] == [R, S]


def test_retry_minus_one_is_forever_unlike_py_trees():
    leaf = Scripted("leaf", [F])
    node = make_node("RetryUntilSuccessful", ports={"num_attempts": "-1"}, children=[leaf])
    assert all(tick(node, max_loops=3) == R for _ in range(100))
    assert leaf.ticks == 300


def test_retry_halt_halts_child_and_resets_attempts():
    leaf = Scripted("leaf", [F, R, F, F, F])
    node = make_node("RetryUntilSuccessful", ports={"num_attempts": "2"}, children=[leaf])
    assert tick_exactly_once(node) == R  # attempt 1 failed
    assert tick_exactly_once(node) == R  # attempt 2 running
    node.stop(Status.INVALID)
    assert leaf.halts == 1
    assert tick_exactly_once(node) == R  # counting starts again: attempt 1 of 2 fails
    assert tick_exactly_once(node) == F


def test_retry_reads_num_attempts_again_after_each_failure():
    # retry_node.cpp calls getInput(num_attempts) after every failure.
    leaf = Scripted("leaf", [F])
    node = make_node("RetryUntilSuccessful", ports={"num_attempts": "{attempts}"}, children=[leaf])
    seed_blackboard({"attempts": "5"})
    assert tick_exactly_once(node) == R
    seed_blackboard({"attempts": "2"})
    assert tick_exactly_once(node) == F  # the second failure meets the new limit
    assert leaf.ticks == 2


def test_retry_halts_a_running_child_when_it_gives_up():
    leaf = Scripted("leaf", [F, R])
    node = make_node("RetryUntilSuccessful", ports={"num_attempts": "{attempts}"}, children=[leaf])
    seed_blackboard({"attempts": "3"})
    assert tick_exactly_once(node) == R  # attempt 1 failed
    assert tick_exactly_once(node) == R and leaf.status == R  # attempt 2 running
    seed_blackboard({"attempts": "1"})
    assert tick_exactly_once(node) == F  # no attempt is left: give up
    assert leaf.halts == 1 and leaf.status == I


def test_keep_running_until_failure():
    leaf = Scripted("leaf", [S, R, S, F])
    node = make_node("KeepRunningUntilFailure", children=[leaf])
    assert [tick(node) for _ in range(4)] == [R, R, R, F]
    assert leaf.starts == 3  # restarted after each success


def test_timeout_counts_simulated_time_and_halts_child():
    clock = FakeClock()
    leaf = Scripted("leaf", [R])
    node = make_node("Timeout", ports={"msec": "100"}, children=[leaf], resources={"clock": clock})
    assert tick(node) == R
    clock.advance(0.099)
    assert tick(node) == R
    clock.advance(0.001)
    assert tick(node) == F
    assert leaf.halts == 1
    assert "timed out" in node.feedback_message


def test_timeout_passes_a_quick_child_through_and_restarts_its_timer():
    clock = FakeClock()
    leaf = Scripted("leaf", [R, S, R])
    node = make_node("Timeout", ports={"msec": "100"}, children=[leaf], resources={"clock": clock})
    tick(node)
    clock.advance(0.05)
    assert tick(node) == S
    clock.advance(0.08)
    assert tick(node) == R  # a fresh timer: 80 ms since the last run is not 130 ms
    clock.advance(0.08)
    assert tick(node) == R


def test_delay_waits_then_returns_the_childs_status():
    clock = FakeClock()
    leaf = Scripted("leaf", [F])
    node = make_node("Delay", ports={"delay_msec": "50"}, children=[leaf], resources={"clock": clock})
    assert tick(node) == R
    clock.advance(0.025)
    assert tick(node) == R
    assert leaf.ticks == 0
    clock.advance(0.025)
    assert tick(node) == F
    assert leaf.ticks == 1


def test_sleep_takes_its_simulated_time():
    clock = FakeClock()
    node = make_node("Sleep", ports={"msec": "{wait}"}, resources={"clock": clock})
    seed_blackboard({"wait": "75"})  # strings from the blackboard convert on read, as in BT.CPP
    assert tick(node) == R
    clock.advance(0.05)
    assert tick(node) == R
    clock.advance(0.025)
    assert tick(node) == S


def test_timed_nodes_refuse_to_run_without_a_clock():
    with pytest.raises(RuntimeError, match="needs clock"):
        make_node("Sleep", ports={"msec": "10"})


def test_always_success_and_failure():
    assert tick(make_node("AlwaysSuccess")) == S
    assert tick(make_node("AlwaysFailure")) == F


def test_set_blackboard_stores_literal_text_and_copies_entries():
    tick(make_node("SetBlackboard", ports={"value": "1;2;0.5", "output_key": "goal"}))
    assert read_blackboard("goal") == "1;2;0.5"
    seed_blackboard({"source": 42})
    tick(make_node("SetBlackboard", ports={"value": "{source}", "output_key": "copy"}))
    assert read_blackboard("copy") == 42


def test_set_blackboard_output_key_reference_names_the_entry_by_its_value():
    # set_blackboard_node.h: output_key is an inout port; {k} reads k, whose value is the entry to write.
    seed_blackboard({"target": "chosen"})
    node = make_node("SetBlackboard", ports={"value": "7", "output_key": "{target}"})
    assert tick(node) == S
    assert read_blackboard("chosen") == "7"
    assert read_blackboard("target") == "chosen"  # the entry holding the name is left alone


def test_set_blackboard_fails_with_its_reason_when_the_name_entry_is_missing():
    node = make_node("SetBlackboard", ports={"value": "7", "output_key": "{target}"})
    assert tick(node) == F
    assert "input 'output_key' reads {target}, which nothing has written yet" in node.feedback_message


def test_a_negative_wait_read_from_the_blackboard_fails_with_its_reason():
    # BT.CPP's msec ports are unsigned: a negative value does not convert.
    sleep = make_node("Sleep", ports={"msec": "{wait}"}, resources={"clock": FakeClock()})
    seed_blackboard({"wait": -5})
    assert tick(sleep) == F
    assert sleep.feedback_message == "input 'msec' reads {wait} = -5 is below 0; msec cannot be negative"
