"""Navigation end to end in the dock world (issue 8's "done when"): trials of real trees through run_trial and the CLI.

The in-world tests are slow (a simulated robot driving tens of metres); one fast test pins the
Navigate summary that the three-goal trial exposed.
"""

from __future__ import annotations

import dataclasses
import json
import math
import re
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from autotrans.behaviours.navigation import Navigate
from autotrans.cli import main
from autotrans.config import Config
from autotrans.experiments import TrialSpec, run_trial
from autotrans.interfaces import Pose2D, wrap_angle
from autotrans.package_data import assets_dir
from autotrans.skills.navigation.executive import NavigationStatus, PlanReason
from autotrans.testing import FakeClock, S, make_node, seed_blackboard, tick

TREES = Path(__file__).resolve().parents[1] / "data" / "trees"
THREE_GOALS = TREES / "three_goals.xml"
NAVIGATE = TREES / "navigate.xml"

# Each leg through the dock world's streets: from the start (6, 8) east to the van's end, along the main
# street, and north into the loading dock yard (clear of the pile at the pick point, 34, 17.5).
GOALS = (("goal_1", "16;9;0"), ("goal_2", "30;8;0"), ("goal_3", "37;15;1.5708"))

# The goal is reached when amcl's estimate is within base_local_planner's tolerances; the true pose is off by
# the estimate's error on top. Along these streets the estimate stays within a few centimetres (measured:
# under 0.08 m and 0.03 rad); 0.15 m and 0.05 rad leave room for other seeds without hiding a missed goal.
LOCALISATION_XY = 0.15
LOCALISATION_YAW = 0.05


def parse_pose(text: str) -> Pose2D:
    x, y, yaw = (float(part) for part in text.split(";"))
    return Pose2D(x, y, yaw)


class SteppedNavigation:
    """A navigation resource whose goal succeeds when told, and whose next start() forgets the last goal's plans."""

    def __init__(self) -> None:
        self.state = NavigationStatus.IDLE
        self.reasons: tuple[PlanReason, ...] = ()

    def start(self, goal: Pose2D, target: str | None = None) -> None:
        self.state = NavigationStatus.ACTIVE
        self.reasons = ()

    def status(self) -> NavigationStatus:
        return self.state

    def cancel(self) -> None:
        self.state = NavigationStatus.PREEMPTED

    def pose(self) -> Pose2D:
        return Pose2D(1.0, 1.0, 0.0)

    def plans(self) -> int:
        return len(self.reasons)

    def plan_reasons(self) -> tuple[PlanReason, ...]:
        return self.reasons

    def error(self) -> tuple[object, str]:
        return None, ""


def test_navigate_summary_keeps_the_plans_of_its_own_goal_after_the_stack_takes_the_next_one():
    # In a Sequence of Navigates the summary is taken after the tick, when the next Navigate has already
    # started the stack on its goal (plans back to 0): the summary must say what this node's goal needed.
    navigation = SteppedNavigation()
    clock = FakeClock()
    node = make_node("Navigate", ports={"goal": "{goal}"}, resources={"clock": clock, "navigation": navigation})
    assert isinstance(node, Navigate)
    seed_blackboard({"goal": "3;1;0"})
    tick(node)
    navigation.reasons = (PlanReason.INITIAL, PlanReason.BLOCKED_PATH)
    navigation.state = NavigationStatus.SUCCEEDED
    clock.advance(4.0)
    assert tick(node) == S
    navigation.start(Pose2D(9.0, 9.0, 0.0))  # the next node's goal
    clock.advance(1.0)
    assert "with 2 plan(s) (initial;blocked path) in 4.0 s" in node.summary()


@pytest.mark.slow
def test_three_goals_through_the_streets_each_with_one_plan(tmp_path):
    result = run_trial(TrialSpec(str(THREE_GOALS), blackboard=GOALS, time_budget_s=180.0, out=tmp_path / "run"))
    assert result.succeeded, result.run.reason
    saved = json.loads((result.folder / "result.json").read_text())
    for leg in (1, 2, 3):
        assert saved["blackboard"][f"plans_{leg}"] == 1, saved["blackboard"]
        assert saved["blackboard"][f"reasons_{leg}"] == "initial"
    summaries = {entry["node"]: entry["summary"] for entry in saved["summaries"]}
    for name, (_, goal) in zip(("to_street", "along_street", "into_yard"), GOALS, strict=True):
        assert f"reached {goal} with 1 plan(s) (initial)" in summaries[f"Sequence/{name}"]
    config = Config().local_planner
    final, goal = parse_pose(saved["world"]["robot_pose"]), parse_pose(GOALS[-1][1])
    assert final.distance_to(goal) <= config.xy_goal_tolerance + LOCALISATION_XY
    assert abs(wrap_angle(final.yaw - goal.yaw)) <= config.yaw_goal_tolerance + LOCALISATION_YAW
    assert saved["world"]["robot_collisions"] == 0


def world_with_box(tmp_path: Path, name: str, centre: tuple[float, float], size: tuple[float, float, float]) -> Path:
    """The dock world with one box the prior map (assets/maps/dock.yaml) does not have."""
    world = json.loads((assets_dir() / "worlds" / "dock.json").read_text())
    world["boxes"].append({"name": name, "kind": "crate", "center": list(centre), "size": list(size)})
    del world["route"]  # the survey route of the map builder; it would run through the new box
    path = tmp_path / f"{name}.json"
    path.write_text(json.dumps(world))
    return path


def reason_runs(text: str) -> list[str]:
    """The reasons of a plan_reasons text, one per run (``blocked path x3`` is one ``blocked path``)."""
    return [re.sub(r" x\d+$", "", part) for part in text.split(";")]


def footprint_clearance(pose: Pose2D, box_centre: tuple[float, float], box_half: tuple[float, float]) -> float:
    """Distance between the robot's footprint (its base rectangle) and an axis-aligned box (0 when they touch)."""
    length, width, _ = Config().robot.base_size
    corners = np.array([[1, 1], [1, -1], [-1, -1], [-1, 1]]) * (length / 2, width / 2)
    c, s = math.cos(pose.yaw), math.sin(pose.yaw)
    world = corners @ np.array([[c, s], [-s, c]]) + (pose.x, pose.y)
    edges = [np.linspace(world[i], world[(i + 1) % 4], 40) for i in range(4)]
    points = np.vstack(edges) - box_centre
    outside = np.maximum(np.abs(points) - box_half, 0.0)
    inside_box = bool(np.all(np.abs(points) <= box_half, axis=1).any())
    return 0.0 if inside_box else float(np.hypot(outside[:, 0], outside[:, 1]).min())


def run_past_box(
    tmp_path: Path, height: float, budget: float = 90.0, config: Config | None = None
) -> tuple[Any, list[float]]:
    """Navigate from the start (6, 8) to (20, 8) with a box across the main street at x = 16, 10 m ahead.

    At the start the box is beyond the range the local costmap marks obstacles within; the planning costmap
    sees it then only if its obstacle layer reaches 10 m (``global_costmap.obstacle_range``). Returns the
    trial and the true footprint's clearance to the box every period.
    """
    centre, size = (16.0, 8.0), (0.6, 3.0, height)
    world = world_with_box(tmp_path, "barrier", centre, size)
    clearances: list[float] = []

    def record(runner: Any) -> None:
        clearances.append(footprint_clearance(runner.resources.robot.base_pose(), centre, (size[0] / 2, size[1] / 2)))

    spec = TrialSpec(
        str(NAVIGATE),
        config=config or Config(),
        world=str(world),
        blackboard=(("goal", "20;8;0"),),
        time_budget_s=budget,
        out=tmp_path / "run",
    )
    return run_trial(spec, on_tick=record), clearances


def local_obstacles_only() -> Config:
    """The planning costmap's obstacle layer no farther than the local costmap's (a box 10 m ahead unseen)."""
    config = Config()
    reach = config.local_costmap.obstacle_range
    return dataclasses.replace(config, global_costmap=dataclasses.replace(config.global_costmap, obstacle_range=reach))


@pytest.mark.slow
def test_an_unmapped_box_across_the_street_is_seen_and_driven_around(tmp_path):
    # Taller than the lidar's mount: the lidar sees it, but the first plan is made before it is in range.
    result, clearances = run_past_box(tmp_path, 1.0, config=local_obstacles_only())
    board = result.blackboard
    reasons = reason_runs(board["plan_reasons"])
    assert reasons[:2] == ["initial", "blocked path"], reasons  # the local costmap saw it across the path
    assert result.succeeded, result.run.reason
    # The first plan ran through the box; the second, made when the local costmap showed the box across it,
    # goes around it and is followed to the goal.
    assert board["plans"] == 2, reasons
    assert result.world is not None and result.world["robot_collisions"] == 0
    assert min(clearances) > 0.0
    final = parse_pose(result.world["robot_pose"])
    assert final.distance_to(Pose2D(20.0, 8.0, 0.0)) <= Config().local_planner.xy_goal_tolerance + LOCALISATION_XY


@pytest.mark.slow
def test_an_unmapped_box_the_lidar_sees_from_the_start_is_planned_around_at_once(tmp_path):
    result, clearances = run_past_box(tmp_path, 1.0)  # the default obstacle layer reaches 20 m
    assert result.succeeded, result.run.reason
    assert result.blackboard["plans"] == 1, result.blackboard["plan_reasons"]
    assert result.world is not None and result.world["robot_collisions"] == 0
    assert min(clearances) > 0.0


@pytest.mark.slow
def test_a_box_below_the_lidar_seen_only_by_the_cameras_is_never_driven_into(tmp_path):
    # 0.25 m tall, under the lidar's 0.40 m mount: only the fixed cameras' scans put it into the local costmap.
    result, clearances = run_past_box(tmp_path, 0.25, budget=30.0)
    board = result.blackboard
    assert reason_runs(board["plan_reasons"])[:2] == ["initial", "blocked path"], board["plan_reasons"]
    assert result.world is not None and result.world["robot_collisions"] == 0
    assert min(clearances) > 0.0
    final = parse_pose(result.world["robot_pose"])
    if result.succeeded:  # around it
        assert board["plans"] >= 2
        assert final.distance_to(Pose2D(20.0, 8.0, 0.0)) <= Config().local_planner.xy_goal_tolerance + LOCALISATION_XY
    else:  # or stopped in front of it (aborted), or still on the way when the budget ran out: never over it
        length = Config().robot.base_size[0]
        assert final.x + length / 2 < 16.0 - 0.3 or final.x - length / 2 > 16.0 + 0.3, final


@pytest.mark.slow
def test_autotrans_run_goto_reaches_the_goal_and_saves_the_plan_count(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["run", "GoTo", "--bb", "goal=14;8;0", "--out", str(out)]) == 0
    saved = json.loads((out / "result.json").read_text())
    assert saved["status"] == "SUCCESS"
    final = parse_pose(saved["world"]["robot_pose"])
    assert final.distance_to(Pose2D(14.0, 8.0, 0.0)) < 1.0  # the readjust may creep on after the goal
    assert saved["blackboard"]["plans"] == 1
    assert any(entry["node"].endswith("Navigate") and "1 plan(s)" in entry["summary"] for entry in saved["summaries"])
