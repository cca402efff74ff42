"""Every decorator and built-in action against its BT.CPP v4 meaning, tick by tick."""

from __future__ import annotations

import pytest
from py_trees.common import Status

from autotrans.testing import F, FakeClock, R, S, Scripted, make_node, read_blackboard, seed_blackboard, tick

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


def test_repeat_counts_successes_one_cycle_per_tick_for_synchronous_children():
    leaf = Scripted("leaf", [S])
    node = make_node("Repeat", ports={"num_cycles": "3"}, children=[leaf])
    assert [tick(node) for _ in range(3)] == [R, R, S]
    assert leaf.ticks == 3
    assert tick(node) == R  # a new run starts counting from zero
    assert leaf.ticks == 4


def test_repeat_restarts_within_the_tick_after_an_asynchronous_child_completes():
    leaf = Scripted("leaf", [R, S, S])
    node = make_node("Repeat", ports={"num_cycles": "2"}, children=[leaf])
    assert tick(node) == R
    assert tick(node) == S  # the running child finished (cycle 1), cycle 2 ran within the same tick
    assert leaf.ticks == 3


def test_repeat_failure_fails_and_resets_count():
    leaf = Scripted("leaf", [S, F, S])
    node = make_node("Repeat", ports={"num_cycles": "3"}, children=[leaf])
    assert [tick(node) for _ in range(2)] == [R, F]
    assert [tick(node) for _ in range(3)] == [R, R, S]


def test_repeat_minus_one_is_forever_but_yields_every_tick():
    leaf = Scripted("leaf", [S])
    node = make_node("Repeat", ports={"num_cycles": "-1"}, children=[leaf])
    assert all(tick(node) == R for _ in range(50))
    assert leaf.ticks == 50


def test_retry_until_successful_gives_up_after_num_attempts():
    leaf = Scripted("leaf", [F])
    node = make_node("RetryUntilSuccessful", ports={"num_attempts": "3"}, children=[leaf])
    assert [tick(node) for _ in range(3)] == [R, R, F]
    assert leaf.ticks == 3


def test_retry_until_successful_succeeds_on_first_success():
    leaf = Scripted("leaf", [F, S])
    node = make_node("RetryUntilSuccessful", ports={"num_attempts": "5"}, children=[leaf])
    assert [tick(node) for _ in range(2)] == [R, S]


def test_retry_minus_one_is_forever_unlike_py_trees():
    leaf = Scripted("leaf", [F])
    node = make_node("RetryUntilSuccessful", ports={"num_attempts": "-1"}, children=[leaf])
    assert all(tick(node) == R for _ in range(100))


def test_retry_halt_halts_child_and_resets_attempts():
    leaf = Scripted("leaf", [F, R, F, F, F])
    node = make_node("RetryUntilSuccessful", ports={"num_attempts": "2"}, children=[leaf])
    assert tick(node) == R  # attempt 1 failed
    assert tick(node) == R  # attempt 2 running
    node.stop(Status.INVALID)
    assert leaf.halts == 1
    assert tick(node) == R  # counting starts again: attempt 1 of 2 fails
    assert tick(node) == F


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
    tick(make_node("SetBlackboard", ports={"value": "{source}", "output_key": "{copy}"}))
    assert read_blackboard("copy") == 42
