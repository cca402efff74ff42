"""A trial can start the robot at an explicit pose, refused with one line where the base does not fit."""

from __future__ import annotations

import json
import math

import pytest

from autotrans.config import Config
from autotrans.errors import InputError
from autotrans.experiments import TrialSpec, run_trial
from autotrans.interfaces import Pose2D
from autotrans.sim.session import base_circumscribed_radius, check_start_pose
from autotrans.sim.worlds import load_world


def parse_pose(text: str) -> Pose2D:
    x, y, yaw = (float(part) for part in text.split(";"))
    return Pose2D(x, y, yaw)


def test_a_start_pose_asks_for_the_world_and_the_robot_starts_there(tmp_path):
    start = Pose2D(14.0, 8.0, 1.2)
    spec = TrialSpec("timing_demo", start=start, out=tmp_path / "run", time_budget_s=0.1)
    assert spec.world_asked() and not TrialSpec("timing_demo").world_asked()
    result = run_trial(spec)
    assert result.world is not None
    pose = parse_pose(result.world["robot_pose"])
    assert pose.distance_to(start) < 0.02 and abs(pose.yaw - start.yaw) < 0.02
    written = json.loads((tmp_path / "run" / "result.json").read_text())
    assert written["trial"]["start"] == [14.0, 8.0, 1.2]


def test_the_base_must_fit_at_any_heading():
    spec = load_world("dock")
    config = Config()
    radius = base_circumscribed_radius(config)
    assert radius == pytest.approx(0.5 * math.hypot(1.52, 1.38))
    check_start_pose(spec, Pose2D(*spec.start), config)
    # Beside the block's west edge: a disc of the circumscribed radius reaches past it.
    x0, y0 = spec.bounds[0], spec.start[1]
    with pytest.raises(InputError, match=r"does not fit there in world 'dock'.*move the start into free street space"):
        check_start_pose(spec, Pose2D(x0 + 0.9 * radius, y0, 0.0), config)
    with pytest.raises(InputError, match="give finite numbers"):
        check_start_pose(spec, Pose2D(float("nan"), 8.0, 0.0), config)


def test_a_start_inside_an_obstacle_is_refused_in_one_line_and_leaves_nothing_behind(tmp_path):
    box = load_world("dock").obstacles[0]
    inside = Pose2D(box.center[0], box.center[1], 0.0)
    with pytest.raises(InputError) as caught:
        run_trial(TrialSpec("timing_demo", start=inside, out=tmp_path / "run"))
    (problem,) = caught.value.problems
    assert problem.startswith(f"robot start {inside}: the base (radius 1.03 m) does not fit")
    assert not (tmp_path / "run").exists()


def test_a_start_on_the_pile_or_the_bin_is_refused_in_one_line_and_leaves_nothing_behind(tmp_path):
    world = load_world("dock")
    for place, what in ((world.pick, "the pile at the pick point"), (world.drop, "the bin")):
        start = Pose2D(float(place[0]), float(place[1]), 0.0)
        with pytest.raises(InputError) as caught:
            run_trial(TrialSpec("timing_demo", start=start, out=tmp_path / "run"))
        (problem,) = caught.value.problems
        assert problem.startswith(f"robot start {start}: the base would overlap"), problem
        assert what in problem and "start the robot clear of them" in problem
        assert not (tmp_path / "run").exists()
