"""Seeing a run: recordings (GIF, MP4, chase and top views) and the rerun log, frame and entry counts checked."""

from __future__ import annotations

import collections
import dataclasses
import importlib.util
import json
from pathlib import Path

import pytest
from PIL import Image

from autotrans.config import Config, RunConfig
from autotrans.errors import InputError
from autotrans.experiments import TrialSpec, run_trial
from autotrans.experiments import recording as recording_module
from autotrans.experiments import rerun_log as rerun_module
from autotrans.experiments.recording import check_recording
from autotrans.experiments.rerun_log import check_rerun_log, find_rerun_log

HAS_FFMPEG = importlib.util.find_spec("imageio_ffmpeg") is not None
HAS_RERUN = importlib.util.find_spec("rerun") is not None

# Ten simulated seconds of driving toward a goal far down the street; the Timeout halts Navigate.
DRIVE = """<root BTCPP_format="4"><BehaviorTree ID="Drive">
  <ForceSuccess><Timeout msec="10000"><Navigate goal="30;8;0"/></Timeout></ForceSuccess>
</BehaviorTree></root>"""


def small_frames(fps: float) -> Config:
    return dataclasses.replace(Config(), run=RunConfig(record_fps=fps, record_size=(160, 90)))


def gif_frames(path: Path) -> int:
    with Image.open(path) as picture:
        return picture.n_frames


def test_a_recording_needs_a_known_suffix_and_view_and_names_the_missing_extra(tmp_path, monkeypatch):
    with pytest.raises(InputError, match=r"name the file \*.gif or \*.mp4"):
        check_recording(tmp_path / "run.avi", "chase")
    with pytest.raises(InputError, match="choose one of chase, top"):
        check_recording(tmp_path / "run.gif", "side")
    with pytest.raises(InputError, match=r"name the file \*.rrd"):
        check_rerun_log(tmp_path / "run.log")
    real = importlib.util.find_spec

    def without(*names: str):
        return lambda name, *rest: None if name in names else real(name, *rest)

    monkeypatch.setattr(recording_module.importlib.util, "find_spec", without("imageio_ffmpeg", "rerun"))
    with pytest.raises(InputError, match=r"pip install 'autotrans\[video\]'"):
        check_recording(tmp_path / "run.mp4", "chase")
    with pytest.raises(InputError, match=r"pip install 'autotrans\[viewer\]'"):
        check_rerun_log(tmp_path / "run.rrd")
    assert not list(tmp_path.iterdir())


def test_view_finds_the_log_a_run_folder_names(tmp_path):
    log = tmp_path / "elsewhere.rrd"
    log.write_bytes(b"")
    (tmp_path / "run").mkdir()
    (tmp_path / "run" / "result.json").write_text(json.dumps({"log": str(log)}))
    assert find_rerun_log(tmp_path / "run") == log
    assert find_rerun_log(tmp_path) == log  # no result.json: the folder's only .rrd
    assert find_rerun_log(log) == log
    (tmp_path / "empty").mkdir()
    with pytest.raises(InputError, match="no rerun log"):
        find_rerun_log(tmp_path / "empty")


@pytest.mark.slow
def test_a_ten_second_drive_has_a_frame_per_period_plus_the_first_and_last(tmp_path):
    tree = tmp_path / "drive.xml"
    tree.write_text(DRIVE)
    gif = tmp_path / "drive.gif"
    spec = TrialSpec(str(tree), config=small_frames(2.0), out=tmp_path / "run", record=gif)
    result = run_trial(spec)
    assert result.succeeded and result.run.sim_time == pytest.approx(10.0)
    assert result.recording == gif
    # t = 0 before the first tick, t = 0.5, 1.0, ..., 10.0 as the clock passes them, and the end.
    assert gif_frames(gif) == 1 + 20 + 1
    moved = json.loads((tmp_path / "run" / "result.json").read_text())["world"]["robot_pose"]
    assert moved != "Pose2D(x=6.000, y=8.000, yaw=0.000)"


@pytest.mark.slow
@pytest.mark.skipif(not HAS_FFMPEG, reason="imageio-ffmpeg is not installed (pip install 'autotrans[video]')")
def test_an_mp4_from_above_of_a_run_in_the_world(tmp_path):
    import imageio_ffmpeg

    video = tmp_path / "run.mp4"
    spec = TrialSpec("timing_demo", objects="fruits", config=small_frames(10.0), out=tmp_path / "r", record=video)
    spec = dataclasses.replace(spec, record_view="top")
    result = run_trial(spec)
    assert result.succeeded and result.recording == video
    frames = imageio_ffmpeg.read_frames(str(video))
    meta = next(frames)
    assert meta["size"] == (160, 90)
    # 1.55 simulated seconds: t = 0, 0.1, ..., 1.5 and the end.
    assert sum(1 for _ in frames) == 1 + 15 + 1
    assert [path.name for path in tmp_path.iterdir() if path.name.startswith(".")] == []  # no temporary left


@pytest.mark.slow
@pytest.mark.skipif(not HAS_RERUN, reason="rerun-sdk is not installed (pip install 'autotrans[viewer]')")
def test_a_rerun_log_holds_the_robot_and_the_tree_over_simulated_time(tmp_path, capsys, monkeypatch):
    from rerun.chunk import RrdReader

    log = tmp_path / "run.rrd"
    result = run_trial(TrialSpec("timing_demo", objects="fruits", out=tmp_path / "r", log=log))
    assert result.succeeded and result.log == log
    assert json.loads((tmp_path / "r" / "result.json").read_text())["log"] == str(log)
    rows: collections.Counter[str] = collections.Counter()
    timelines = set()
    for chunk in RrdReader(log).stream():
        rows[chunk.entity_path] += chunk.num_rows
        timelines.update(chunk.timeline_names)
    assert "sim_time" in timelines
    # 10 a simulated second over 1.55 s: t = 0, 0.1, ..., 1.5, and the end.
    assert rows["/world/robot"] == 17
    assert rows["/world/robot/base"] == 1 and rows["/tree/active"] >= 2
    monkeypatch.setattr(rerun_module, "has_display", lambda: False)
    assert rerun_module.open_viewer(find_rerun_log(tmp_path / "r")) == 0
    assert f"no display here: copy {log} to a machine with one" in capsys.readouterr().out
