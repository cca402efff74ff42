"""Every control node against its BT.CPP v4 meaning, tick by tick.

Notation in comments: per tick, the control's status and then its children's.
"""

from __future__ import annotations

import pytest
from py_trees.common import Status

from autotrans.testing import F, R, S, Scripted, make_node, tick

I = Status.INVALID  # noqa: E741


def statuses(*nodes):
    return [n.status for n in nodes]


# --- Sequence --------------------------------------------------------------------------------------


def test_sequence_resumes_running_child_without_reticking_earlier_ones():
    a, b = Scripted("a", [S]), Scripted("b", [R, R, S])
    seq = make_node("Sequence", children=[a, b])
    assert tick(seq) == R  # R: a S, b R
    assert tick(seq) == R
    assert a.ticks == 1  # memory: a is not re-ticked
    assert tick(seq) == S
    assert (a.ticks, b.ticks) == (1, 3)
    assert statuses(a, b) == [I, I]  # reset when the sequence finished


def test_sequence_failure_resets_and_restarts_from_first_child():
    a, b, c = Scripted("a", [S]), Scripted("b", [F, S]), Scripted("c", [S])
    seq = make_node("Sequence", children=[a, b, c])
    assert tick(seq) == F
    assert c.ticks == 0
    assert tick(seq) == S  # starts again at a
    assert (a.ticks, b.ticks, c.ticks) == (2, 2, 1)


def test_sequence_halt_halts_running_child_and_restarts():
    a, b = Scripted("a", [S]), Scripted("b", [R])
    seq = make_node("Sequence", children=[a, b])
    tick(seq)
    seq.stop(Status.INVALID)
    assert b.halts == 1
    tick(seq)
    assert a.ticks == 2


# --- SequenceWithMemory ----------------------------------------------------------------------------


def test_sequence_with_memory_resumes_at_the_failed_child():
    a, b, c = Scripted("a", [S]), Scripted("b", [F, S, F]), Scripted("c", [S])
    seq = make_node("SequenceWithMemory", children=[a, b, c])
    assert tick(seq) == F
    assert tick(seq) == S  # b re-ticked, a is not
    assert (a.ticks, b.ticks, c.ticks) == (1, 2, 1)
    assert tick(seq) == F  # after full success the index is back at 0: a, then b fails again
    assert a.ticks == 2


def test_sequence_with_memory_keeps_index_when_halted():
    a, b = Scripted("a", [S]), Scripted("b", [R, S])
    seq = make_node("SequenceWithMemory", children=[a, b])
    assert tick(seq) == R
    seq.stop(Status.INVALID)
    assert b.halts == 1
    assert tick(seq) == S
    assert a.ticks == 1


# --- ReactiveSequence ------------------------------------------------------------------------------


def test_reactive_sequence_reticks_conditions_and_halts_runner_on_failure():
    guard, action = Scripted("guard", [S, S, F]), Scripted("action", [R])
    seq = make_node("ReactiveSequence", children=[guard, action])
    assert tick(seq) == R
    assert tick(seq) == R
    assert guard.ticks == 2  # re-ticked every tick
    assert tick(seq) == F  # the guard failed: the running action is halted
    assert action.halts == 1
    assert statuses(guard, action) == [I, I]


def test_reactive_sequence_halts_an_earlier_runner_when_a_later_child_runs():
    first, second = Scripted("first", [R, S]), Scripted("second", [R])
    seq = make_node("ReactiveSequence", children=[first, second])
    assert tick(seq) == R
    assert tick(seq) == R  # first succeeds, second runs
    assert first.status == I and second.status == R


# --- Fallback / ReactiveFallback -------------------------------------------------------------------


def test_fallback_tries_in_order_and_resumes_running_child():
    a, b, c = Scripted("a", [F]), Scripted("b", [R, S]), Scripted("c", [S])
    fb = make_node("Fallback", children=[a, b, c])
    assert tick(fb) == R
    assert tick(fb) == S
    assert (a.ticks, b.ticks, c.ticks) == (1, 2, 0)
    assert statuses(a, b, c) == [I, I, I]


def test_fallback_fails_when_all_fail():
    a, b = Scripted("a", [F]), Scripted("b", [F])
    assert tick(make_node("Fallback", children=[a, b])) == F


def test_reactive_fallback_preempts_lower_runner():
    high, low = Scripted("high", [F, F, S]), Scripted("low", [R])
    fb = make_node("ReactiveFallback", children=[high, low])
    assert tick(fb) == R
    assert tick(fb) == R
    assert tick(fb) == S  # high succeeded: low is halted
    assert low.halts == 1
    assert high.ticks == 3


def test_reactive_fallback_halts_lower_when_higher_starts_running():
    high, low = Scripted("high", [F, R]), Scripted("low", [R])
    fb = make_node("ReactiveFallback", children=[high, low])
    tick(fb)
    assert tick(fb) == R
    assert low.halts == 1 and high.status == R


# --- Parallel --------------------------------------------------------------------------------------


def test_parallel_default_needs_all_successes_and_does_not_retick_finished_children():
    a, b = Scripted("a", [S]), Scripted("b", [R, R, S])
    par = make_node("Parallel", children=[a, b])
    assert tick(par) == R
    assert tick(par) == R
    assert tick(par) == S
    assert (a.ticks, b.ticks) == (1, 3)


def test_parallel_default_fails_on_first_failure_and_halts_the_rest():
    a, b = Scripted("a", [F]), Scripted("b", [R])
    par = make_node("Parallel", children=[b, a])
    assert tick(par) == F
    assert b.halts == 1


def test_parallel_success_count_one():
    a, b = Scripted("a", [R, S]), Scripted("b", [R])
    par = make_node("Parallel", ports={"success_count": "1"}, children=[a, b])
    assert tick(par) == R
    assert tick(par) == S
    assert b.halts == 1


def test_parallel_failure_count_two_tolerates_one_failure():
    a, b, c = Scripted("a", [F]), Scripted("b", [R, S]), Scripted("c", [R, S])
    par = make_node("Parallel", ports={"success_count": "2", "failure_count": "2"}, children=[a, b, c])
    assert tick(par) == R
    assert tick(par) == S


def test_parallel_fails_when_failure_count_is_reached_while_success_is_still_possible():
    a, b, c, d = Scripted("a", [F]), Scripted("b", [F]), Scripted("c", [R]), Scripted("d", [R])
    par = make_node("Parallel", ports={"success_count": "1", "failure_count": "2"}, children=[c, d, a, b])
    assert tick(par) == F  # two failures; two running children could still have given the one success
    assert c.halts == 1 and d.halts == 1


def test_parallel_fails_early_when_success_became_impossible():
    a, b, c = Scripted("a", [F]), Scripted("b", [F]), Scripted("c", [R])
    par = make_node("Parallel", ports={"success_count": "2", "failure_count": "3"}, children=[a, b, c])
    assert tick(par) == F  # two failures of three: two successes can no longer happen


# --- IfThenElse / WhileDoElse ----------------------------------------------------------------------


def test_if_then_else_failing_then_does_not_fall_through_to_else():
    cond, then, other = Scripted("cond", [S]), Scripted("then", [F]), Scripted("else", [S])
    node = make_node("IfThenElse", children=[cond, then, other])
    assert tick(node) == F
    assert other.ticks == 0


def test_if_then_else_runs_else_on_failed_condition_and_keeps_branch_while_running():
    cond, then, other = Scripted("cond", [F, S]), Scripted("then", [S]), Scripted("else", [R, R, S])
    node = make_node("IfThenElse", children=[cond, then, other])
    assert tick(node) == R
    assert tick(node) == R
    assert cond.ticks == 1  # not re-checked while the branch runs
    assert tick(node) == S
    assert then.ticks == 0


def test_if_then_without_else_fails_on_false_condition():
    node = make_node("IfThenElse", children=[Scripted("c", [F]), Scripted("t", [S])])
    assert tick(node) == F


def test_while_do_else_rechecks_and_switches_branches():
    cond, do, other = Scripted("cond", [S, S, F]), Scripted("do", [R]), Scripted("else", [R])
    node = make_node("WhileDoElse", children=[cond, do, other])
    assert tick(node) == R
    assert tick(node) == R
    assert tick(node) == R  # condition false: do halted, else runs
    assert do.halts == 1 and other.status == R
    assert cond.ticks == 3


def test_while_do_else_two_children_fails_on_false_condition():
    cond, do = Scripted("cond", [S, F]), Scripted("do", [R])
    node = make_node("WhileDoElse", children=[cond, do])
    assert tick(node) == R
    assert tick(node) == F
    assert do.halts == 1


@pytest.mark.parametrize(
    "node_id", ["Sequence", "SequenceWithMemory", "ReactiveSequence", "Fallback", "ReactiveFallback", "Parallel"]
)
def test_running_child_is_halted_when_the_control_is_halted(node_id):
    runner = Scripted("runner", [R])
    control = make_node(node_id, children=[runner])
    assert tick(control) == R
    control.stop(Status.INVALID)
    assert runner.halts == 1 and runner.status == I
