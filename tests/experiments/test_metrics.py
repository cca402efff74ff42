"""metrics.json as a pure function of result.json and the trace: the task, navigation, grasping and stage times."""

from __future__ import annotations

import json

import pytest

from autotrans.experiments.metrics import WALL_CLOCK_FIELDS, goal_stage, node_executions, run_metrics, task_outcome

PICK_GOAL = [32.6, 17.0, 0.3]
DROP_GOAL = [48.6, 5.6, -0.1]


def status(t: float, node: str, kind: str, before: str, after: str) -> dict:
    return {"type": "status", "t_sim": t, "node": node, "id": kind, "from": before, "to": after}


def result(status_: str = "SUCCESS", in_bin: tuple[str, ...] = ("a", "b"), attempts: list | None = None) -> dict:
    objects = ["a", "b"]
    return {
        "tree": "CollectAll",
        "seed": 4,
        "status": status_,
        "sim_time_s": 300.0,
        "wall_time_s": 12.5,
        "trial": {"start": "auto", "pick_goal": PICK_GOAL, "drop_goal": DROP_GOAL},
        "world": {
            "object_set": "fruits",
            "objects": objects,
            "in_bin": list(in_bin),
            "in_basket": [name for name in objects if name not in in_bin][:1],
            "on_floor": [],
            "left_at_pick": [],
            "pick": [34.0, 17.5],
            "drop": [50.0, 5.5],
        },
        "navigation": [
            {"goal": PICK_GOAL, "start_s": 0.0, "end_s": 98.0, "reached": True, "plans": 1, "reasons": ["initial"]},
            {
                "goal": DROP_GOAL,
                "start_s": 150.0,
                "end_s": 250.0,
                "reached": True,
                "plans": 2,
                "reasons": ["initial", "blocked path"],
                "error": "",
            },
        ],
        "attempts": attempts
        if attempts is not None
        else [
            {"class": "no_grip", "source": "floor"},
            {"class": "success", "source": "floor"},
            {"class": "success", "source": "basket"},
        ],
    }


TRACE = [
    status(0.0, "S/to_pick/Sequence/Navigate", "Navigate", "INVALID", "RUNNING"),
    status(98.0, "S/to_pick/Sequence/Navigate", "Navigate", "RUNNING", "SUCCESS"),
    status(98.0, "S/to_pick/Sequence/ReadjustBase", "ReadjustBase", "INVALID", "RUNNING"),
    status(100.0, "S/to_pick/Sequence/ReadjustBase", "ReadjustBase", "RUNNING", "SUCCESS"),
    status(100.0, "S/pick/MoveArm", "MoveArm", "INVALID", "RUNNING"),  # not counted
    status(103.0, "S/pick/MoveArm", "MoveArm", "RUNNING", "SUCCESS"),
    status(103.0, "S/pick/RegisterCloud", "RegisterCloud", "INVALID", "RUNNING"),
    status(106.5, "S/pick/RegisterCloud", "RegisterCloud", "RUNNING", "SUCCESS"),
    status(106.5, "S/pick/DetectGrasps", "DetectGrasps", "INVALID", "SUCCESS"),  # within one tick
    status(106.5, "S/pick/SelectGrasp", "SelectGrasp", "INVALID", "SUCCESS"),
    status(106.5, "S/pick/ExecuteGrasp", "ExecuteGrasp", "INVALID", "RUNNING"),
    status(126.5, "S/pick/ExecuteGrasp", "ExecuteGrasp", "RUNNING", "SUCCESS"),
    status(126.5, "S/pick/CheckHandState", "CheckHandState", "INVALID", "RUNNING"),
    status(130.0, "S/pick/CheckHandState", "CheckHandState", "RUNNING", "FAILURE"),
    status(150.0, "S/to_drop/Sequence/Navigate", "Navigate", "INVALID", "RUNNING"),
    status(250.0, "S/to_drop/Sequence/Navigate", "Navigate", "RUNNING", "SUCCESS"),
    status(250.0, "S/bin/RegisterCloud", "RegisterCloud", "INVALID", "RUNNING"),
    status(280.0, "S/bin/RegisterCloud", "RegisterCloud", "RUNNING", "INVALID"),  # halted
    {"type": "end", "t_sim": 300.0},
]


def test_the_metrics_follow_the_contract_shape_and_count_from_the_logs():
    metrics = run_metrics(result(), TRACE)
    assert (metrics["tree"], metrics["objects"], metrics["seed"], metrics["status"]) == (
        "CollectAll",
        "fruits",
        4,
        "SUCCESS",
    )
    assert metrics["task"] == {
        "objects_total": 2,
        "in_bin": 2,
        "in_basket": 0,
        "left_at_pick": 0,
        "elsewhere": 0,
        "success": True,
    }
    navigation = metrics["navigation"]
    assert navigation["pick"] == {"goals": 1, "reached": 1, "plans": 1}
    assert navigation["drop"] == {"goals": 1, "reached": 1, "plans": 2}
    assert [goal["stage"] for goal in navigation["goals"]] == ["pick", "drop"]
    assert navigation["goals"][1]["reasons"] == ["initial", "blocked path"]
    assert navigation["goals"][1]["sim_time_s"] == 100.0
    assert metrics["grasping"] == {
        "pick": {"attempts": 2, "successes": 1},
        "drop": {"attempts": 1, "successes": 1},
        "classes": {"no_grip": 1, "success": 2},
    }
    times = metrics["stage_times_s"]
    # Navigate + ReadjustBase is one navigate entry; DetectGrasps + SelectGrasp one calculate entry (0 s: one
    # tick); ExecuteGrasp + CheckHandState one execute entry; a halted node ends where it was halted.
    assert times["pick"] == {"register": [3.5], "calculate": [0.0], "execute": [23.5], "navigate": [100.0]}
    assert times["drop"] == {"register": [30.0], "calculate": [], "execute": [], "navigate": [100.0]}
    assert metrics["sim_time_s"] == 300.0 and metrics["wall_time_s"] == 12.5
    json.dumps(metrics)  # JSON-ready


def test_task_success_needs_the_trees_success_and_every_object_in_the_bin():
    assert not run_metrics(result(in_bin=("a",)), TRACE)["task"]["success"]
    assert run_metrics(result(in_bin=("a",)), TRACE)["task"]["in_basket"] == 1
    assert not run_metrics(result(status_="FAILURE"), TRACE)["task"]["success"]
    world = {"objects": ["a", "b", "c", "d"], "in_bin": ["a"], "in_basket": [], "left_at_pick": ["b", "c"]}
    outcome = task_outcome("SUCCESS", world)
    assert (outcome["left_at_pick"], outcome["elsewhere"], outcome["success"]) == (2, 1, False)
    assert not task_outcome("SUCCESS", {"objects": [], "in_bin": [], "in_basket": []})["success"]


def test_a_goal_counts_for_the_stage_of_the_nearest_work_pose():
    data = result()
    assert goal_stage(PICK_GOAL, data) == "pick"
    assert goal_stage([47.0, 6.0, 0.0], data) == "drop"
    del data["trial"]["drop_goal"]
    assert goal_stage([49.0, 5.0, 0.0], data) == "drop"  # the drop point stands in for its pose


def test_nodes_before_the_first_goal_count_for_the_place_the_robot_started_at():
    data = result()
    data["navigation"] = []
    data["trial"]["start"] = "drop"
    times = run_metrics(data, TRACE[4:14])["stage_times_s"]
    assert times["drop"]["register"] == [3.5] and times["pick"]["register"] == []


def test_node_executions_keep_an_open_one_to_the_traces_end():
    records = [status(1.0, "R", "RegisterCloud", "INVALID", "RUNNING"), {"type": "end", "t_sim": 4.0}]
    assert node_executions(records) == [("RegisterCloud", "R", 1.0, 4.0)]


def test_the_metrics_need_a_world_and_a_trace():
    data = result()
    with pytest.raises(ValueError, match="needs its trace"):
        run_metrics(data)
    del data["world"]
    with pytest.raises(ValueError, match="in a world"):
        run_metrics(data, TRACE)


def test_only_the_wall_clock_differs_between_two_runs_of_one_seed():
    first, second = result(), result()
    second["wall_time_s"] = 99.0
    a, b = run_metrics(first, TRACE), run_metrics(second, TRACE)
    assert a != b
    for field in WALL_CLOCK_FIELDS:
        a.pop(field), b.pop(field)
    assert a == b
