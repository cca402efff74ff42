"""`autotrans map show` and `autotrans map plan`: the JSON's shape, the picture, and bad ends as one line, exit 2."""

from __future__ import annotations

import json

import numpy as np
import pytest

from autotrans.cli import main
from autotrans.interfaces import Pose2D
from autotrans.skills.navigation.grid import GridGeometry, OccupancyGrid
from autotrans.skills.navigation.map_io import save_map

# A TurtleBot-sized robot: the sandbox's pillars stand too close for the Warthog's 0.69 m inscribed radius.
SMALL_ROBOT = ["--set", "robot.base_size=[0.28, 0.28, 0.2]"]


@pytest.fixture
def corridor_map(tmp_path):
    """A 12 x 6 m room with a wall across its middle and a door in it, as a map_server map."""
    data = np.zeros((60, 120), dtype=np.int8)
    data[0, :] = data[-1, :] = data[:, 0] = data[:, -1] = 100
    data[:40, 60] = 100
    grid = OccupancyGrid(GridGeometry(120, 60, 0.1, Pose2D(-2.0, -1.0, 0.0)), data)
    path = tmp_path / "room.yaml"
    save_map(grid, path)
    return path


def test_map_plan_json_has_the_path_and_its_numbers(capsys, corridor_map, tmp_path):
    out = tmp_path / "path.json"
    assert main(["map", "plan", str(corridor_map), "0,0", "8,0", "--json", "-o", str(out)]) == 0
    printed = json.loads(capsys.readouterr().out)
    assert set(printed) == {"path", "length_m", "cost", "planning_time_s", "start", "goal"}
    assert printed == json.loads(out.read_text())
    points = np.array(printed["path"])
    assert points.shape[1] == 2 and points[0].tolist() == [0.0, 0.0] and points[-1].tolist() == [8.0, 0.0]
    assert np.hypot(*np.diff(points, axis=0).T).max() <= 0.5
    assert printed["length_m"] > 2 * np.hypot(4.0, 3.7)  # round the wall's end, through the door
    assert points[:, 1].max() > 3.0
    assert printed["cost"] > 0 and printed["planning_time_s"] > 0
    assert printed["start"] == [0.0, 0.0] and printed["goal"] == [8.0, 0.0]


def test_map_plan_prints_a_summary(capsys, corridor_map):
    assert main(["map", "plan", str(corridor_map), "0,0", "8,0"]) == 0
    [line] = capsys.readouterr().out.splitlines()
    assert line.startswith("path: ") and " m, cost " in line and " ms" in line


@pytest.mark.parametrize(
    ("start", "goal", "message"),
    [
        ("-5,0", "8,0", "the start (-5, 0) lies off the map (x -2..10, y -1..5 m)"),
        ("0,0", "8,30", "the goal (8, 30) lies off the map"),
        ("4.05,0", "8,0", "the start (4.05, 0) lies in an obstacle"),
        ("0,0", "4.05,1", "the goal (4.05, 1) lies in an obstacle"),
    ],
)
def test_bad_ends_are_one_line_and_exit_2(capsys, corridor_map, start, goal, message):
    assert main(["map", "plan", str(corridor_map), start, goal, "--json"]) == 2
    out, err = capsys.readouterr()
    assert out == ""
    [line] = err.splitlines()
    assert line.startswith(f"autotrans: {corridor_map}: ") and message in line


def test_no_path_is_one_line_and_exit_1(capsys, tmp_path):
    data = np.zeros((40, 40), dtype=np.int8)
    data[:, 20] = 100
    save_map(OccupancyGrid(GridGeometry(40, 40, 0.1), data), tmp_path / "split.yaml")
    assert main(["map", "plan", str(tmp_path / "split.yaml"), "0.2,2", "3.8,2", *SMALL_ROBOT]) == 1
    out, err = capsys.readouterr()
    assert out == "" and len(err.splitlines()) == 1 and "no path to the goal (3.8, 2)" in err


def test_bad_points_and_missing_maps_are_refused(capsys, tmp_path, corridor_map):
    assert main(["map", "plan", str(corridor_map), "0,nan", "8,0"]) == 2
    assert "expected two numbers X,Y" in capsys.readouterr().err
    assert main(["map", "plan", str(tmp_path / "none.yaml"), "0,0", "1,1"]) == 2
    assert "no such map file" in capsys.readouterr().err
    assert main(["map", "show", str(corridor_map), "-o", str(tmp_path / "map.xyz")]) == 2
    assert capsys.readouterr().err.count("\n") == 1
    assert not (tmp_path / "map.xyz").exists()


def test_map_show_draws_a_real_ros_map_with_a_path(capsys, tmp_path, shared_data):
    picture = tmp_path / "sandbox.png"
    sandbox = shared_data / "tb3_sandbox.yaml"
    code = main(
        ["map", "show", str(sandbox), "--plan", "-1.6,-0.5", "1.6,0.5", "--costmap", "global", "-o", str(picture)]
        + SMALL_ROBOT
    )
    out = capsys.readouterr().out
    assert code == 0
    assert "384 x 384 cells of 0.05 m" in out and "path: " in out and f"wrote {picture}" in out
    assert picture.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_map_show_without_a_plan_writes_a_jpeg(capsys, tmp_path, corridor_map):
    picture = tmp_path / "room.jpg"
    assert main(["map", "show", str(corridor_map), "-o", str(picture)]) == 0
    assert picture.read_bytes()[:2] == b"\xff\xd8"
    assert "120 x 60 cells of 0.1 m" in capsys.readouterr().out
