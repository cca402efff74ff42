"""`autotrans run --watch` (live tree, redrawn in place on a terminal, unpaced lines otherwise) and `autotrans view`."""

from __future__ import annotations

import io
import json
import re

from autotrans.cli import main
from autotrans.experiments import TrialSpec, run_trial
from autotrans.experiments import rerun_log as rerun_module
from autotrans.experiments.watch import Watch


def test_watch_into_a_pipe_writes_a_line_per_change_and_the_final_tree_without_pacing(capsys, tmp_path):
    code = main(["run", "timing_demo", "--watch", "--speed", "1", "--out", str(tmp_path / "r")])
    out = capsys.readouterr().out
    assert code == 0
    result = json.loads((tmp_path / "r" / "result.json").read_text())
    # 1.55 simulated seconds paced at speed 1 would take 1.55 s of wall time; into a pipe nothing is paced.
    assert result["wall_time_s"] < 1.0
    lines = out.splitlines()
    assert "\x1b[" not in out
    assert lines[0].startswith("t =    0.000 s  tick 1  Sleep 'Sleep'")
    [end] = [i for i, line in enumerate(lines) if re.match(r"t = +1\.550 s  tick 63  Sequence: SUCCESS", line)]
    # Then the tree with its final statuses (the root's; finished children were reset), once.
    assert lines[end + 1].startswith("Sequence") and "SUCCESS" in lines[end + 1]
    assert sum("after_delay" in line for line in lines) == 1
    changes = [line for line in lines if line.startswith("t = ")]
    assert len(changes) < 20  # one per change of what runs, not one per tick (63)


def test_watch_on_a_terminal_redraws_in_place(tmp_path):
    screen = io.StringIO()
    watch = Watch(speed=0.0, redraw_hz=1e6, out=screen, terminal=True)
    result = run_trial(TrialSpec("timing_demo", out=tmp_path / "r"), on_tick=watch)
    assert result.succeeded and watch.draws == result.run.ticks
    drawn = screen.getvalue()
    pictures = drawn.split("\x1b[")
    assert pictures[0].startswith("t =    0.000 s  tick 1")
    height = len(pictures[0].splitlines())
    # Each redraw goes back up over the last picture (same height: the tree's shape does not change).
    assert all(piece.startswith(f"{height}F") for piece in pictures[1::2])
    assert "Sequence: SUCCESS" in pictures[-1]


def test_watch_on_a_terminal_redraws_at_most_at_its_rate(tmp_path):
    screen = io.StringIO()
    watch = Watch(speed=0.0, redraw_hz=0.1, out=screen, terminal=True)
    run_trial(TrialSpec("timing_demo", out=tmp_path / "r"), on_tick=watch)
    assert watch.draws == 2  # the first tick, and the last (always drawn)


def test_view_without_a_log_or_without_rerun_is_one_line_exit_2(capsys, tmp_path, monkeypatch):
    assert main(["view", str(tmp_path / "nowhere")]) == 2
    err = capsys.readouterr().err
    assert "no such run folder or file" in err and len(err.strip().splitlines()) == 1
    monkeypatch.setattr(rerun_module, "rerun_missing", lambda: "rerun-sdk is not installed; pip install 'x'")
    (tmp_path / "run.rrd").write_bytes(b"")
    assert main(["view", str(tmp_path / "run.rrd")]) == 2
    assert "rerun-sdk is not installed" in capsys.readouterr().err
