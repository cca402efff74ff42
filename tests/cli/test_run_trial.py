"""`autotrans run` through autotrans.experiments: bad output paths and values, the main job's report, Ctrl-C."""

from __future__ import annotations

import errno
import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from PIL import Image

from autotrans.cli import main
from autotrans.experiments import trial as trial_module

REPO = Path(__file__).resolve().parents[2]


def run(capsys, *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def wait_tree(tmp_path: Path) -> str:
    path = tmp_path / "wait.xml"
    path.write_text(
        '<root BTCPP_format="4"><BehaviorTree ID="Wait"><Sleep name="pause" msec="{wait}"/></BehaviorTree></root>'
    )
    return str(path)


@pytest.fixture(autouse=True)
def _runs_in_tmp(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)


def bad_inputs(tmp_path: Path) -> list[tuple[list[str], str]]:
    a_file = tmp_path / "a_file"
    a_file.write_text("x")
    full = tmp_path / "full"
    full.mkdir()
    (full / "old.json").write_text("{}")
    folder = tmp_path / "folder.gif"
    folder.mkdir()
    tree = wait_tree(tmp_path)
    out = ["--out", str(tmp_path / "new")]
    return [
        (["timing_demo", "--out", str(a_file)], "is a file, not a folder; give a folder"),
        (["timing_demo", "--out", str(a_file / "run")], "is a file, not a folder"),
        (["timing_demo", "--out", str(full)], "the folder is not empty; give a new folder, or --force"),
        (["timing_demo", "--set", f"run.runs_dir={a_file}"], "runs folder (run.runs_dir)"),
        (["timing_demo", *out, "--record", str(folder)], "is a folder; give a file name"),
        (["timing_demo", *out, "--record", str(a_file / "run.gif")], "is a file, not a folder"),
        (["timing_demo", *out, "--record", str(tmp_path / "run.avi")], "name the file *.gif or *.mp4"),
        (["timing_demo", *out, "--budget", "nan"], "--budget: 'nan' is not a finite number"),
        (["timing_demo", *out, "--budget", "inf"], "--budget: 'inf' is not a finite number"),
        ([tree, *out, "--bb", "my key=100"], "'my key' is not a blackboard name"),
        ([tree, *out, "--bb", "{wait}=100"], "'{wait}' is not a blackboard name"),
        ([tree, *out, "--bb", "wait=soon"], "Sleep 'pause' reads it as msec, and 'soon' is not"),
    ]


def test_each_bad_input_is_one_line_on_stderr_exit_2_and_nothing_written(capsys, tmp_path):
    for argv, expected in bad_inputs(tmp_path):
        code, out, err = run(capsys, "run", *argv)
        assert code == 2, (argv, out, err)
        assert len(err.splitlines()) == 1 and expected in err, (argv, err)
        assert not (tmp_path / "new").exists() and not (tmp_path / "runs").exists(), argv


def test_force_writes_into_a_non_empty_folder(capsys, tmp_path):
    full = tmp_path / "full"
    full.mkdir()
    (full / "notes.txt").write_text("keep")
    code, out, _ = run(capsys, "run", "timing_demo", "--out", str(full), "--force")
    assert code == 0 and (full / "result.json").is_file() and (full / "notes.txt").read_text() == "keep"


def test_a_write_failure_during_the_run_is_one_line_exit_2(capsys, tmp_path, monkeypatch):
    def disk_full(path, data, indent=2):
        raise OSError(errno.ENOSPC, "No space left on device", str(path))

    monkeypatch.setattr(trial_module, "write_json_atomic", disk_full)
    code, _, err = run(capsys, "run", "timing_demo", "--out", str(tmp_path / "run"))
    assert code == 2 and len(err.splitlines()) == 1
    assert f"{tmp_path / 'run' / 'result.json'}: cannot write it (No space left on device)" in err
    assert not (tmp_path / "run").exists()


def test_two_runs_in_one_second_get_their_own_folders(capsys, tmp_path):
    folders = set()
    for _ in range(2):
        code, out, _ = run(capsys, "run", "timing_demo")
        assert code == 0
        folders.add(out.splitlines()[-1].removeprefix("run folder: "))
    assert len(folders) == 2 and all(Path(folder).parent == Path("runs") for folder in folders)


@pytest.mark.slow
def test_the_main_job_prints_what_it_found_and_records_a_tree_that_takes_no_time(capsys, tmp_path):
    gif = tmp_path / "plan.gif"
    code, out, _ = run(
        capsys,
        "run",
        "plan_grasp",
        "--start",
        "pick",
        "--seed",
        "2",
        "--out",
        str(tmp_path / "r"),
        "--record",
        str(gif),
    )
    assert code == 0, out
    lines = out.splitlines()
    assert lines[0].startswith("PlanGrasp: SUCCESS after 0.000 s simulated (1 ticks")
    assert any(line.startswith("  Sequence/RegisterCloud: ") and "points from left, right" in line for line in lines)
    assert any(line.startswith("  Sequence/DetectGrasps: ") and "grasps from" in line for line in lines)
    chosen = [line for line in lines if line.startswith("  Sequence/SelectGrasp: grasp at (")]
    assert len(chosen) == 1 and "mm, R = " in chosen[0] and "of 50 grasps reachable" in chosen[0]
    assert lines[-1] == f"recording: {gif}"
    # The first frame and the last, at the same simulated time; the last one's caption says how the run ended.
    picture = Image.open(gif)
    assert picture.n_frames == 2 and picture.info["duration"] == 100
    result = json.loads((tmp_path / "r" / "result.json").read_text())
    assert [s["node"] for s in result["summaries"]] == [
        "Sequence/RegisterCloud",
        "Sequence/DetectGrasps",
        "Sequence/SelectGrasp",
    ]
    assert result["errors"] == [] and result["recording"] == str(gif)


def test_sigint_during_a_run_writes_INTERRUPTED_closes_the_trace_and_exits_130(interruptible_children, tmp_path):
    out = tmp_path / "run"
    # The output is a pipe, so --watch does not pace the run: a 60 s sleep ends in 0.05 s of wall time, and a
    # signal sent after that lands in the interpreter's shutdown. A sleep of 10^6 simulated seconds runs for
    # many wall minutes, so the run is still ticking when the signal comes.
    command = [sys.executable, "-m", "autotrans", "run", wait_tree(tmp_path), "--bb", "wait=1000000000"]
    process = subprocess.Popen(
        [*command, "--out", str(out), "--watch"],
        cwd=REPO,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        trace = out / "trace.jsonl"
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            if trace.exists() and '"to":"RUNNING"' in trace.read_text():
                break
            time.sleep(0.05)
        else:
            pytest.fail("the run did not start within 60 s")
        process.send_signal(signal.SIGINT)
        stdout, stderr = process.communicate(timeout=60)
    finally:
        if process.poll() is None:
            process.kill()
    assert process.returncode == 130, stderr
    assert "Wait: INTERRUPTED after" in stdout and f"run folder: {out}" in stdout and "Traceback" not in stderr
    result = json.loads((out / "result.json").read_text())
    assert result["status"] == "INTERRUPTED" and result["reason"].startswith("interrupted (Ctrl-C) at tick")
    records = [json.loads(line) for line in trace.read_text().splitlines()]
    assert records[-1]["type"] == "end" and records[-1]["status"] == "INTERRUPTED"
    assert records[-2]["type"] == "status" and records[-2]["node"] == "pause" and records[-2]["to"] == "INVALID"
