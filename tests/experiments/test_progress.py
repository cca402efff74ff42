"""The progress line (a line per stage change into a pipe, redrawn in place on a terminal) and the summary."""

from __future__ import annotations

import io
from types import SimpleNamespace

from py_trees.common import Status

from autotrans.experiments.metrics import run_metrics
from autotrans.experiments.progress import Progress, summary_lines
from autotrans.testing import FakeClock, make_node
from tests.experiments.test_metrics import TRACE, result


class Truth:
    def __init__(self) -> None:
        self.basket: tuple[str, ...] = ()

    def object_names(self) -> tuple[str, ...]:
        return ("a", "b", "c")

    def in_basket(self) -> tuple[str, ...]:
        return self.basket

    def in_bin(self) -> tuple[str, ...]:
        return ()


def fake_runner():
    """A runner as Progress sees it: a root Sequence of two Sleeps, a clock and a ground truth."""
    clock = FakeClock()
    first = make_node("Sleep", ports={"msec": "1000"}, name="first", resources={"clock": clock})
    second = make_node("Sleep", ports={"msec": "1000"}, name="second", resources={"clock": clock})
    root = make_node("Sequence", children=[first, second])
    return (
        SimpleNamespace(root=root, clock=clock, resources=SimpleNamespace(ground_truth=Truth(), robot=object())),
        first,
        second,
    )


def test_into_a_pipe_progress_writes_one_line_per_stage_change():
    runner, first, second = fake_runner()
    stream = io.StringIO()
    progress = Progress(stream, 4.0, in_place=False)
    runner.root.status, first.status = Status.RUNNING, Status.RUNNING
    progress(runner)
    progress(runner)  # same stage: no line
    runner.clock.advance(1.0)
    runner.resources.ground_truth.basket = ("a",)
    first.status, second.status = Status.SUCCESS, Status.RUNNING
    progress(runner)
    runner.root.status = Status.SUCCESS
    progress(runner)
    progress.close()
    lines = stream.getvalue().splitlines()
    assert len(lines) == 3
    assert "Sleep" in lines[0] and "in basket 0, in bin 0 of 3" in lines[0] and "0.0 s simulated" in lines[0]
    assert "1.0 s simulated" in lines[1] and "in basket 1" in lines[1]
    assert "done" in lines[2]


def test_on_a_terminal_progress_redraws_one_line_in_place():
    runner, first, _ = fake_runner()
    stream = io.StringIO()
    progress = Progress(stream, 1000.0, in_place=True)
    runner.root.status, first.status = Status.RUNNING, Status.RUNNING
    for _ in range(3):
        progress(runner)
    progress.close()
    text = stream.getvalue()
    assert text.count("\r") >= 1 and text.count("\n") == 1 and text.endswith("\n")


def test_the_summary_names_objects_attempts_goals_and_stage_times():
    lines = summary_lines(run_metrics(result(), TRACE), "the tree returned SUCCESS")
    text = "\n".join(lines)
    assert lines[0].startswith("task: SUCCESS") and "2 of 2 objects in the bin" in lines[0]
    assert "what ended the run: the tree returned SUCCESS" in text
    assert "from the floor 2 (1 into the basket)" in text and "no_grip 1, success 2" in text
    assert "goal to the drop point (48.60, 5.60, -0.10): reached, 2 plan(s) (initial;blocked path), 100.0 s" in text
    assert "time at the pick point (simulated): register 3.5 s (1x)" in text


def test_a_run_without_a_world_shows_no_progress():
    runner, first, _ = fake_runner()
    runner.resources.robot = None
    stream = io.StringIO()
    progress = Progress(stream, 4.0, in_place=False)
    runner.root.status, first.status = Status.RUNNING, Status.RUNNING
    progress(runner)
    progress.close()
    assert stream.getvalue() == ""
