"""`autotrans sim show`: a picture of a built scene, and clear refusals of bad points."""

from __future__ import annotations

import numpy as np
from PIL import Image

from autotrans.cli import main


def test_sim_show_writes_a_picture_of_robot_pile_and_bin(capsys, tmp_path):
    picture = tmp_path / "scene.png"
    assert main(["sim", "show", "--objects", "fruits", "--seed", "2", "-o", str(picture)]) == 0
    out = capsys.readouterr().out
    assert "6 objects piled at (34, 17.5), bin at (50, 5.5)" in out
    image = np.asarray(Image.open(picture))
    assert image.shape == (720, 1280, 3)
    # Both panels show more than empty ground: the robot (yellow) on the left, the bin (green) on the right.
    left, right = image[:, :640], image[:, 640:]
    yellow = (left[..., 0] > 150) & (left[..., 1] > 120) & (left[..., 2] < 80)
    green = (right[..., 1] > right[..., 0] + 30) & (right[..., 1] > right[..., 2] + 30)
    assert yellow.mean() > 0.05 and green.mean() > 0.02


def test_sim_show_saves_the_camera_clouds_that_grasps_reads(capsys, tmp_path):
    assert main(["sim", "show", "--objects", "garbage", "-o", str(tmp_path / "s.png"), "--clouds", str(tmp_path)]) == 0
    capsys.readouterr()
    assert main(["grasps", str(tmp_path / "fixed_cameras.pcd"), "--top", "3"]) == 0
    out = capsys.readouterr().out
    assert "viewpoint [0.72, 0.52, 0.95]" in out  # the left camera, in the robot base frame


def test_sim_show_refuses_a_pick_point_inside_a_wall(capsys, tmp_path):
    assert main(["sim", "show", "--pick", "0.2,0.2", "-o", str(tmp_path / "x.png")]) == 2
    err = capsys.readouterr().err
    assert "pick point (0.2, 0.2) in world 'dock': no room" in err and not (tmp_path / "x.png").exists()
    assert main(["sim", "show", "--pick", "nowhere", "-o", str(tmp_path / "x.png")]) == 2
    assert "expected two numbers X,Y" in capsys.readouterr().err


def test_run_in_a_world_steps_it_records_a_gif_and_reports_ground_truth(capsys, tmp_path):
    import json

    gif = tmp_path / "run.gif"
    code = main(
        [
            "run",
            "timing_demo",
            "--world",
            "dock",
            "--objects",
            "fruits",
            "--seed",
            "1",
            "--record",
            str(gif),
            "--out",
            str(tmp_path / "r"),
        ]
    )
    assert code == 0
    result = json.loads((tmp_path / "r" / "result.json").read_text())
    assert result["sim_time_s"] == 1.55 and result["seed"] == 1
    assert len(result["world"]["on_floor"]) == 6 and result["world"]["robot_collisions"] == 0
    frames = Image.open(gif)
    total_ms = 0
    for index in range(frames.n_frames):  # Pillow merges identical frames, adding up their durations
        frames.seek(index)
        total_ms += frames.info["duration"]
    # 16 frames at 10 per simulated second over 1.55 s (the first at t = 0), and the final state at t = 1.55
    assert total_ms == 1700
    assert main(["run", "timing_demo", "--record", str(tmp_path / "run.avi")]) == 2
    assert "name the file *.gif or *.mp4" in capsys.readouterr().err


def test_plan_grasp_runs_in_the_world_and_chooses_a_reachable_grasp(capsys, tmp_path):
    import json

    assert main(["run", "plan_grasp", "--start", "pick", "--objects", "garbage", "--out", str(tmp_path / "r")]) == 0
    records = [json.loads(line) for line in (tmp_path / "r" / "trace.jsonl").read_text().splitlines()]
    chosen = next(r for r in records if r["type"] == "blackboard" and r["key"] == "grasp")["value"]
    assert chosen["type"] == "FeasibleGrasp" and len(chosen["q_grasp"]) == 6
    assert chosen["rank"] == round(chosen["w"] * chosen["h"] * chosen["v"], 6)
    final = json.loads((tmp_path / "r" / "result.json").read_text())["blackboard"]
    assert final["grasp"] == chosen and final["cloud"]["type"] == "PointCloud"
    capsys.readouterr()


def test_gui_without_a_display_is_refused_instead_of_killing_the_process(capsys, tmp_path, monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    assert main(["sim", "show", "--gui", "-o", str(tmp_path / "g.png")]) == 2
    assert "--gui needs a display" in capsys.readouterr().err
