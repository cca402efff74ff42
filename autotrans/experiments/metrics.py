"""The metrics of one run in a world (``metrics.json``): P-Nav, P-Grasp, D-Nav, D-Grasp, Task and stage times.

:func:`run_metrics` is a pure function of a run's ``result.json`` content and its trace: the task's
outcome from the world's ground truth at the end, navigation from the goal log (every goal Navigate was
given), grasping from the attempt log, and the stage times from the trace's status changes. The shape
is the contract the campaign's tables read (``docs``: the per-run metrics contract):

- ``task``: objects of the set, where they ended (``in_bin``, ``in_basket``, ``left_at_pick``: on the
  floor within ``task.left_at_pick_radius`` of the pick point, ``elsewhere``), and ``success``: the tree
  ended SUCCESS and every object lies in the bin (the paper: every object went from the pick point to
  the bin without help).
- ``navigation``: per stage (``pick`` = to the pick point, ``drop`` = to the drop point) how many goals,
  how many were reached and how many plans they needed (the paper's P-Nav cell is reached / plans, as its
  20/23); ``goals`` lists each goal with its stage, plans, their reasons, reached and simulated time.
- ``grasping``: attempts and successes per stage (``pick``: from the floor, ``drop``: from the basket), and
  the count of each attempt class.
- ``stage_times_s``: simulated seconds per stage and part, as the paper's Table II groups them: register =
  RegisterCloud, calculate = DetectGrasps + SelectGrasp, execute = ExecuteGrasp + CheckHandState +
  ComputeDropPoint + DropAt, navigate = Navigate + ReadjustBase. One entry per run of consecutive nodes of
  one part (one grasp request's calculation, one attempt's execution, one goal's drive and readjust). A
  node's stage is that of the last goal given before it started (before the first goal: the place the
  robot started at).
- ``stage_compute_s``: the same entries in wall-clock seconds of the nodes' own computation (the trace's
  ``busy_s``). Simulated time stands still while a node computes, so register and calculate take 0 s
  simulated; a real robot waits this long for them.
- ``sim_time_s`` and ``wall_time_s``. The wall-clock fields are :data:`WALL_CLOCK_FIELDS`.
"""

from __future__ import annotations

import json
import math
from collections import Counter
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from autotrans.experiments.trial import TrialResult

STAGES = ("pick", "drop")
PARTS = ("register", "calculate", "execute", "navigate")

#: The part of Table II each node type's executions count toward.
PART_OF_NODE = {
    "RegisterCloud": "register",
    "DetectGrasps": "calculate",
    "SelectGrasp": "calculate",
    "ExecuteGrasp": "execute",
    "CheckHandState": "execute",
    "ComputeDropPoint": "execute",
    "DropAt": "execute",
    "Navigate": "navigate",
    "ReadjustBase": "navigate",
}

#: Where an attempt's source puts it.
STAGE_OF_SOURCE = {"floor": "pick", "basket": "drop"}

#: The fields that hold wall-clock time (they differ between two runs of one seed).
WALL_CLOCK_FIELDS = ("wall_time_s", "stage_compute_s")

_TERMINAL = ("SUCCESS", "FAILURE", "INVALID")


def run_metrics(
    result: TrialResult | Mapping[str, Any], trace: Path | Iterable[Mapping[str, Any]] | None = None
) -> dict[str, Any]:
    """The metrics of one run in a world (the shape of this module's docstring).

    Args:
        result: the trial's result, or the content of its ``result.json``.
        trace: the run's trace: the ``trace.jsonl`` file or its records; default the ``trace.jsonl`` of the
            result's folder (only for a :class:`~autotrans.experiments.trial.TrialResult`).

    Raises:
        ValueError: for a result without a world (the metrics need its ground truth), or a dict given without
            its trace.
    """
    if not isinstance(result, Mapping):
        if trace is None:
            trace = result.folder / "trace.jsonl"
        data: Mapping[str, Any] = result.as_dict()
    else:
        data = result
    if trace is None:
        raise ValueError("run_metrics of a result.json needs its trace (trace.jsonl) for the stage times")
    world = data.get("world")
    if world is None:
        raise ValueError("run_metrics needs a run in a world (result.json has no 'world' ground truth)")
    records = _read_trace(trace) if isinstance(trace, Path) else list(trace)
    goals = [_goal_metrics(goal, data) for goal in data.get("navigation") or []]
    attempts = data.get("attempts") or []
    return {
        "tree": data["tree"],
        "objects": world.get("object_set"),
        "seed": data["seed"],
        "status": data["status"],
        "task": task_outcome(data["status"], world),
        "navigation": {**{stage: _navigation_totals(goals, stage) for stage in STAGES}, "goals": goals},
        "grasping": _grasping(attempts),
        "stage_times_s": stage_times(records, data.get("navigation") or [], goals, _start_stage(data)),
        "stage_compute_s": stage_times(
            records, data.get("navigation") or [], goals, _start_stage(data), clock="compute"
        ),
        "sim_time_s": data["sim_time_s"],
        "wall_time_s": data["wall_time_s"],
    }


def task_outcome(status: str, world: Mapping[str, Any]) -> dict[str, Any]:
    """Where the objects ended and whether the task succeeded (the tree's SUCCESS and every object in the bin)."""
    total = len(world["objects"])
    in_bin, in_basket = len(world["in_bin"]), len(world["in_basket"])
    left = len(world.get("left_at_pick", []))
    return {
        "objects_total": total,
        "in_bin": in_bin,
        "in_basket": in_basket,
        "left_at_pick": left,
        "elsewhere": total - in_bin - in_basket - left,
        "success": status == "SUCCESS" and total > 0 and in_bin == total,
    }


def _read_trace(path: Path) -> list[dict[str, Any]]:
    with open(path, encoding="utf-8") as stream:
        return [json.loads(line) for line in stream if line.strip()]


def _start_stage(data: Mapping[str, Any]) -> str:
    """The stage before the first goal: drop when the robot started at the drop point, else pick."""
    return "drop" if data.get("trial", {}).get("start") == "drop" else "pick"


def goal_stage(goal: Sequence[float], data: Mapping[str, Any]) -> str:
    """A goal's stage: that of the work pose (``pick_goal``, ``drop_goal``) nearest to it, else of the nearer point."""
    trial, world = data.get("trial", {}), data.get("world") or {}
    candidates = {stage: trial.get(f"{stage}_goal") or world.get(stage) for stage in STAGES}
    distances = {
        stage: math.hypot(goal[0] - place[0], goal[1] - place[1])
        for stage, place in candidates.items()
        if place is not None
    }
    return min(distances, key=lambda stage: (distances[stage], stage)) if distances else "pick"


def _goal_metrics(goal: Mapping[str, Any], data: Mapping[str, Any]) -> dict[str, Any]:
    end = goal["end_s"] if goal["end_s"] is not None else goal["start_s"]
    return {
        "stage": goal_stage(goal["goal"], data),
        "goal": list(goal["goal"]),
        "reached": bool(goal["reached"]),
        "plans": int(goal["plans"]),
        "reasons": list(goal["reasons"]),
        "error": goal.get("error", ""),
        "sim_time_s": round(end - goal["start_s"], 6),
    }


def _navigation_totals(goals: Sequence[Mapping[str, Any]], stage: str) -> dict[str, int]:
    mine = [goal for goal in goals if goal["stage"] == stage]
    return {
        "goals": len(mine),
        "reached": sum(1 for goal in mine if goal["reached"]),
        "plans": sum(goal["plans"] for goal in mine),
    }


def _grasping(attempts: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    totals: dict[str, Any] = {}
    for stage in STAGES:
        mine = [a for a in attempts if STAGE_OF_SOURCE.get(a.get("source", "")) == stage]
        totals[stage] = {"attempts": len(mine), "successes": sum(1 for a in mine if a.get("class") == "success")}
    classes = Counter(str(a.get("class")) for a in attempts)
    totals["classes"] = dict(sorted(classes.items()))
    return totals


def node_executions(records: Iterable[Mapping[str, Any]]) -> list[tuple[str, str, float, float]]:
    """Each execution of a node of :data:`PART_OF_NODE` in the trace: (node type, path, start, end), in start order.

    An execution starts when the node leaves INVALID (to RUNNING, or straight to SUCCESS/FAILURE within one
    tick) and ends when it reaches SUCCESS, FAILURE or INVALID (halted). One still open at the trace's end
    ends at the last record's time. Times are simulated seconds.
    """
    return [(node_type, path, start, end) for node_type, path, start, end, _ in _executions(records)]


def _executions(records: Iterable[Mapping[str, Any]]) -> list[tuple[str, str, float, float, float]]:
    """:func:`node_executions` with the wall seconds each execution computed (its records' ``busy_s``)."""
    running: dict[str, tuple[str, float, float]] = {}
    done: list[tuple[str, str, float, float, float]] = []
    last = 0.0
    for record in records:
        last = float(record.get("t_sim", last))
        if record.get("type") != "status" or record.get("id") not in PART_OF_NODE:
            continue
        path, now, busy = str(record["node"]), float(record["t_sim"]), float(record.get("busy_s", 0.0))
        if record["from"] == "INVALID" or path not in running:
            running[path] = (str(record["id"]), now, 0.0)
        node_type, start, computed = running[path]
        running[path] = (node_type, start, computed + busy)
        if record["to"] in _TERMINAL:
            node_type, start, computed = running.pop(path)
            done.append((node_type, path, start, now, computed))
    for path, (node_type, start, computed) in running.items():
        done.append((node_type, path, start, last, computed))
    return sorted(done, key=lambda execution: (execution[2], execution[3]))


def stage_times(
    records: Iterable[Mapping[str, Any]],
    goal_log: Sequence[Mapping[str, Any]],
    goals: Sequence[Mapping[str, Any]],
    start_stage: str = "pick",
    clock: str = "sim",
) -> dict[str, dict[str, list[float]]]:
    """Seconds per stage and part (see the module docstring), from the trace's status changes.

    Args:
        records: the trace's records.
        goal_log: the goal log (``result.json``'s ``navigation``: each goal's ``start_s``).
        goals: the same goals with their stage (:func:`run_metrics`'s ``navigation.goals``), in the same order.
        start_stage: the stage before the first goal.
        clock: ``sim`` for simulated seconds, ``compute`` for the wall seconds the nodes computed (the stages
            are told apart by simulated time either way).
    """
    if clock not in ("sim", "compute"):
        raise ValueError(f"clock={clock!r}: sim or compute")
    starts = [(float(raw["start_s"]), goal["stage"]) for raw, goal in zip(goal_log, goals, strict=True)]
    times: dict[str, dict[str, list[float]]] = {stage: {part: [] for part in PARTS} for stage in STAGES}
    previous: tuple[str, str] | None = None
    for node_type, _path, start, end, computed in _executions(records):
        stage = start_stage
        for goal_start, goal_stage_name in starts:
            if goal_start <= start + 1e-9:
                stage = goal_stage_name
        part = PART_OF_NODE[node_type]
        entries = times[stage][part]
        duration = end - start if clock == "sim" else computed
        if previous == (stage, part) and entries:
            entries[-1] = round(entries[-1] + duration, 6)
        else:
            entries.append(round(duration, 6))
        previous = (stage, part)
    return times
