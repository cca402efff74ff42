"""Grasp success beside the paper's Tables I and II: one PickOne per seeded scene, from the floor and from the basket.

For each object set (bags, garbage, tools, fruits) and each source, N seeded scenes (--scenes, default 20) in
the default world with the realistic disturbance profile. One scene is one run of the tree ``PickOne``
(trees/pick_place.xml) in a world built for it:

- floor: the set piled at the pick point, the robot at work in front of it; ``source=floor``,
  ``destination=basket``;
- basket: the robot at work at the drop point (the bin in its fixed cameras' view), some objects of the
  set (``BASKET_LOAD``, drawn by the scene's seed) moved from the pile into the basket and left to settle;
  ``source=basket``, ``destination=bin``. A scene where none stayed in the basket is counted apart.

A grasp succeeds only if the object ends in the container (the paper's metric); the attempt's class comes
from the world's ground truth (``autotrans.skills.manipulation.attempts``). A scene with no attempt (nothing
detected, nothing reachable) is a failure named by the node and error code that ended it. Stage times, as
the paper's Table II splits them: register (RegisterCloud), calculate (DetectGrasps and SelectGrasp) and
execute (from ExecuteGrasp's start to DropAt's end: the grasp, the hand-state check, the drop point and the
drop); simulated seconds from the attempt's stage times, wall seconds from the nodes' own ticks (register,
calculate) and the rest of the run (execute, world stepping included). Registration with the fixed cameras
and every computation take no simulated time here; the paper's robot waited for its cameras and CPU.

The basket branch registers with the hand-eye camera from three view poses (RegisterCloud source="auto"
over the basket); the floor branch with the fixed cameras.

Run: python benchmarks/bench_grasp_success.py [--scenes 20] [--seed 0] [--workers 1] [--sets bags,garbage]
[--sources floor,basket] [--budget 180] [--set KEY=VALUE ...] [--name NAME]. Prints a table and writes
benchmarks/results/NAME.json (default bench_grasp_success.json); --set overrides the config to compare variants.
"""

from __future__ import annotations

import argparse
import collections
import concurrent.futures
import contextlib
import math
import statistics
import time
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np
import report  # benchmarks/report.py, beside this script

from autotrans import config_loading
from autotrans.behaviours.grasping import DetectGrasps, SelectGrasp
from autotrans.behaviours.hand import CheckHandState, ComputeDropPoint
from autotrans.behaviours.manipulation import DropAt, ExecuteGrasp, MoveArm
from autotrans.behaviours.perception import RegisterCloud
from autotrans.experiments.trial import TrialSpec, run_in_session
from autotrans.sim.session import open_session
from autotrans.skills.manipulation.attempts import AttemptClass

SETS = ("bags", "garbage", "tools", "fruits")
SOURCES = ("floor", "basket")
DESTINATION = {"floor": "basket", "basket": "bin"}
#: Objects moved into the basket for a basket scene: what fits the 0.51 x 0.605 m basket (ours).
BASKET_LOAD = {"bags": 1, "garbage": 3, "tools": 1, "fruits": 3}
#: Objects are laid this far inside the basket's walls (m) and this far above what is under them (m).
BASKET_MARGIN = 0.02
BASKET_DROP_GAP = 0.01
#: The paper's Table I grasp success, pick (floor) and drop (basket) point.
PAPER_SUCCESS = {
    "bags": ("15/19 (79%)", "15/15 (100%)"),
    "garbage": ("50/56 (89%)", "50/60 (83%)"),
    "tools": ("17/28 (61%)", "18/27 (67%)"),
    "fruits": ("30/33 (91%)", "30/39 (77%)"),
}
#: The paper's Table II stage times (mean, sd in s), pick and drop point.
PAPER_TIMES = {
    "register": ((3.78, 0.21), (33.20, 9.00)),
    "calculate": ((10.14, 5.41), (17.72, 8.05)),
    "execute": ((48.12, 7.09), (50.86, 13.72)),
}
TARGET_SUCCESS = 0.90
REGISTER = ("RegisterCloud",)
CALCULATE = ("DetectGrasps", "SelectGrasp")
TIMED = (RegisterCloud, DetectGrasps, SelectGrasp, ExecuteGrasp, CheckHandState, ComputeDropPoint, DropAt, MoveArm)


@dataclass(frozen=True)
class Scene:
    """One scene: the object set, where the object is picked from, and the seed."""

    object_set: str
    source: str
    seed: int


@contextlib.contextmanager
def node_wall_times() -> Iterator[dict[str, float]]:
    """Wall seconds spent in each node type's initialise and update, by NODE_ID, while the block runs."""
    spent: dict[str, float] = collections.defaultdict(float)
    saved = []
    for cls in TIMED:
        for method in ("initialise", "update"):
            original = cls.__dict__.get(method)
            if original is None:
                original = getattr(cls, method)

            def timed(self: Any, _original: Any = original, _name: str = cls.NODE_ID) -> Any:
                began = time.perf_counter()
                try:
                    return _original(self)
                finally:
                    spent[_name] += time.perf_counter() - began

            saved.append((cls, method, cls.__dict__.get(method)))
            setattr(cls, method, timed)
    try:
        yield spent
    finally:
        for cls, method, original in reversed(saved):
            if original is None:
                delattr(cls, method)
            else:
                setattr(cls, method, original)


def load_basket(session: Any, config: Any, count: int, rng: np.random.Generator) -> list[str]:
    """Lay ``count`` pile objects (drawn by ``rng``) into the basket, one above the other, and let them settle.

    Each keeps its pile orientation, turned by a random heading, and is set down inside the walls (its outline
    within them where it fits, else its centre of mass over the middle and across the rim, as DropAt releases a
    long tool) just above the basket's floor or the object under it: objects in the basket got there by the
    robot's own drops, not by a fall onto its rim.

    Returns:
        The objects in the basket once settled.
    """
    import pybullet as p

    from autotrans.sim.frames import matrix_to_pose

    client = session.world.client
    names = sorted(session.scene.objects)
    chosen = [names[i] for i in rng.choice(len(names), size=min(count, len(names)), replace=False)]
    base = session.robot.base_matrix()
    to_base = np.linalg.inv(base)
    inner = np.array(config.robot.basket_size[:2]) / 2.0 - BASKET_MARGIN
    centre = np.array(config.robot.basket_xy)
    top = config.robot.base_size[2]  # the basket's floor, on the deck
    rim = top + config.robot.basket_size[2]
    for name in chosen:
        body = session.scene.objects[name]
        pose = session.world.body_pose(body)
        yaw = rng.uniform(-math.pi, math.pi)
        turn = np.array([[math.cos(yaw), -math.sin(yaw), 0.0], [math.sin(yaw), math.cos(yaw), 0.0], [0.0, 0.0, 1.0]])
        local = np.eye(4)
        local[:3, :3] = turn @ (to_base[:3, :3] @ pose[:3, :3])
        local[:3, 3] = [centre[0], centre[1], top + 1.0]
        position, orientation = matrix_to_pose(base @ local)
        p.resetBasePositionAndOrientation(body, position, orientation, physicsClientId=client)
        # The object's extent in the base frame, from its bounding box's corners.
        low, high = (np.array(corner) for corner in p.getAABB(body, physicsClientId=client))
        corners = np.array(
            [[x, y, z, 1.0] for x in (low[0], high[0]) for y in (low[1], high[1]) for z in (low[2], high[2])]
        )
        seen = (to_base @ corners.T).T[:, :3]
        half = (seen[:, :2].max(axis=0) - seen[:, :2].min(axis=0)) / 2.0
        middle = (seen[:, :2].max(axis=0) + seen[:, :2].min(axis=0)) / 2.0 - local[:2, 3]
        slack = np.clip(inner - half, 0.0, None)
        fits = bool(np.all(half <= inner))
        # One too long for the basket (a rake) lies across its rim with its centre of mass over the middle.
        local[:2, 3] = centre + rng.uniform(-slack, slack) - (middle if fits else 0.0)
        floor = top if fits else max(top, rim)
        local[2, 3] += floor + BASKET_DROP_GAP - seen[:, 2].min()
        position, orientation = matrix_to_pose(base @ local)
        p.resetBasePositionAndOrientation(body, position, orientation, physicsClientId=client)
        p.resetBaseVelocity(body, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], physicsClientId=client)
        top = floor + seen[:, 2].max() - seen[:, 2].min() + BASKET_DROP_GAP
    session.world.step_for(2.0)
    return sorted(set(session.in_basket()) & set(chosen))


def run_scene(scene: Scene, budget: float, overrides: tuple[str, ...] = ()) -> dict[str, Any]:
    """One PickOne in a fresh world for ``scene`` (config ``overrides`` as KEY=VALUE); the row of the results."""
    config = config_loading.load(overrides=["disturbances.profile=realistic", *overrides])
    began = time.perf_counter()
    row: dict[str, Any] = {"set": scene.object_set, "source": scene.source, "seed": scene.seed}
    at = "pick" if scene.source == "floor" else "drop"
    with open_session(config, scene.seed, object_set=scene.object_set, robot_at=at) as session:
        if scene.source == "basket":
            rng = np.random.default_rng([scene.seed, 7])
            row["in_basket"] = load_basket(session, config, BASKET_LOAD[scene.object_set], rng)
            if not row["in_basket"]:
                row.update(outcome="not_placed", success=False, wall_s=time.perf_counter() - began)
                return row
        spec = TrialSpec(
            "PickOne",
            config=config,
            seed=scene.seed,
            blackboard=(("source", scene.source), ("destination", DESTINATION[scene.source])),
            time_budget_s=budget,
        )
        setup_wall = time.perf_counter() - began
        with node_wall_times() as spent:
            result = run_in_session(session, spec)
    run = result.run
    attempts = result.attempts
    row["status"] = run.status
    row["sim_s"] = run.sim_time
    row["run_wall_s"] = run.wall_time
    row["setup_wall_s"] = setup_wall
    register_wall = sum(spent.get(name, 0.0) for name in REGISTER)
    calculate_wall = sum(spent.get(name, 0.0) for name in CALCULATE)
    row["register"] = {"sim_s": 0.0, "wall_s": register_wall}
    row["calculate"] = {"sim_s": 0.0, "wall_s": calculate_wall}
    if attempts:
        attempt = attempts[0]
        started = attempt.times.get("perception", 0.0)
        ended = attempt.times.get("end", run.sim_time)
        row["execute"] = {"sim_s": ended - started, "wall_s": max(0.0, run.wall_time - register_wall - calculate_wall)}
        row["outcome"] = attempt.attempt_class.value if attempt.attempt_class is not None else "unclassified"
        row["target"] = attempt.target
        row["ended_by"] = attempt.ended_by
        row["success"] = attempt.attempt_class is AttemptClass.SUCCESS
    else:
        first = run.errors[-1] if run.errors else {}
        node = str(first.get("node", "")).rsplit("/", 1)[-1]
        row["outcome"] = f"no_attempt:{node}:{first.get('error_name', first.get('error_code', run.reason))}"
        row["ended_by"] = first.get("error_msg", run.reason)
        row["success"] = False
    # The chosen grasp's detection score, to weigh the selection against the outcome.
    chosen = [v for v in result.blackboard.values() if isinstance(v, dict) and v.get("type") == "FeasibleGrasp"]
    if chosen:
        row["grasp_score"] = chosen[0]["grasp"]["score"]
    row["wall_s"] = time.perf_counter() - began
    return row


def describe_row(row: dict[str, Any]) -> str:
    """A scene's outcome, with the chosen grasp's score when one was chosen."""
    score = row.get("grasp_score")
    return row["outcome"] if score is None else f"{row['outcome']} (grasp score {score:.2f})"


def summarise(rows: list[dict[str, Any]], sets: tuple[str, ...], sources: tuple[str, ...]) -> dict[str, Any]:
    """Success, failure breakdown and stage times per set and source."""
    groups: dict[str, Any] = {}
    for object_set in sets:
        for source in sources:
            mine = [r for r in rows if r["set"] == object_set and r["source"] == source]
            tried = [r for r in mine if r["outcome"] != "not_placed"]
            successes = sum(1 for r in tried if r["success"])
            stages = {}
            for stage in ("register", "calculate", "execute"):
                timed = [r[stage] for r in tried if stage in r]
                stages[stage] = {
                    kind: {
                        "mean": statistics.fmean(t[kind] for t in timed) if timed else None,
                        "sd": statistics.pstdev(t[kind] for t in timed) if len(timed) > 1 else None,
                    }
                    for kind in ("sim_s", "wall_s")
                }
            groups[f"{object_set}/{source}"] = {
                "scenes": len(mine),
                "tried": len(tried),
                "successes": successes,
                "success_rate": successes / len(tried) if tried else None,
                "outcomes": dict(collections.Counter(r["outcome"] for r in mine)),
                "stages": stages,
            }
    return groups


def _cell(stat: dict[str, Any]) -> str:
    mean, sd = stat["mean"], stat["sd"]
    if mean is None:
        return "-"
    return f"{mean:.2f}" + (f" +- {sd:.2f}" if sd is not None else "")


def print_table(groups: dict[str, Any], sets: tuple[str, ...], sources: tuple[str, ...]) -> None:
    print(f"\n{'set/source':<16} {'ours':>14} {'paper':>14}  failures")
    for object_set in sets:
        for index, source in enumerate(SOURCES):
            if source not in sources:
                continue
            group = groups[f"{object_set}/{source}"]
            rate = group["success_rate"]
            ours = f"{group['successes']}/{group['tried']}" + (f" ({rate:.0%})" if rate is not None else "")
            failures = {k: v for k, v in group["outcomes"].items() if k != AttemptClass.SUCCESS.value}
            shown = ", ".join(f"{k} {v}" for k, v in sorted(failures.items(), key=lambda kv: -kv[1]))
            print(f"{object_set + '/' + source:<16} {ours:>14} {PAPER_SUCCESS[object_set][index]:>14}  {shown}")
    print(f"\n{'stage (s)':<22} {'source':<8} {'ours sim':>16} {'ours wall':>16} {'paper':>16}")
    for stage, paper in PAPER_TIMES.items():
        for index, source in enumerate(SOURCES):
            if source not in sources:
                continue
            timed = [
                groups[f"{s}/{source}"]["stages"][stage]
                for s in sets
                if groups[f"{s}/{source}"]["stages"][stage]["sim_s"]["mean"] is not None
            ]
            sim = _pooled([t["sim_s"] for t in timed])
            wall = _pooled([t["wall_s"] for t in timed])
            mean, sd = paper[index]
            print(f"{stage:<22} {source:<8} {sim:>16} {wall:>16} {f'{mean:.2f} +- {sd:.2f}':>16}")


def _pooled(stats: list[dict[str, Any]]) -> str:
    means = [s["mean"] for s in stats if s["mean"] is not None]
    return f"{statistics.fmean(means):.2f}" if means else "-"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenes", type=int, default=20, help="seeded scenes per object set and source")
    parser.add_argument("--seed", type=int, default=0, help="the first scene's seed; scene i has seed + i")
    parser.add_argument("--workers", type=int, default=1, help="scenes run in parallel processes")
    parser.add_argument("--sets", default=",".join(SETS), help="object sets, separated by commas")
    parser.add_argument("--sources", default=",".join(SOURCES), help="floor, basket or both, separated by commas")
    parser.add_argument("--budget", type=float, default=180.0, help="simulated-time budget per scene (s)")
    parser.add_argument(
        "--set", action="append", default=[], metavar="KEY=VALUE", help="a config override (repeatable), to compare"
    )
    parser.add_argument("--name", default="bench_grasp_success", help="results file: benchmarks/results/NAME.json")
    args = parser.parse_args()
    overrides = tuple(args.set)
    config_loading.load(overrides=list(overrides))  # a bad override fails here, before any scene
    sets = tuple(s for s in args.sets.split(",") if s)
    sources = tuple(s for s in args.sources.split(",") if s)
    if args.scenes < 1 or args.workers < 1:
        parser.error("--scenes and --workers must be at least 1")
    if not set(sets) <= set(SETS) or not sets:
        parser.error(f"--sets {args.sets!r}: choose among {', '.join(SETS)}")
    if not set(sources) <= set(SOURCES) or not sources:
        parser.error(f"--sources {args.sources!r}: choose among {', '.join(SOURCES)}")
    if not (math.isfinite(args.budget) and args.budget > 0):
        parser.error("--budget must be a positive number of simulated seconds")
    scenes = [Scene(s, src, args.seed + i) for s in sets for src in sources for i in range(args.scenes)]
    print(f"{len(scenes)} scenes ({args.scenes} per set and source), realistic profile, {args.workers} worker(s)")
    begin = time.perf_counter()
    if args.workers == 1:
        rows = []
        for scene in scenes:
            rows.append(run_scene(scene, args.budget, overrides))
            print(f"  {scene.object_set}/{scene.source} seed {scene.seed}: {describe_row(rows[-1])}", flush=True)
    else:
        with concurrent.futures.ProcessPoolExecutor(max_workers=args.workers) as pool:
            futures = [pool.submit(run_scene, scene, args.budget, overrides) for scene in scenes]
            rows = []
            for scene, future in zip(scenes, futures, strict=True):
                rows.append(future.result())
                print(f"  {scene.object_set}/{scene.source} seed {scene.seed}: {describe_row(rows[-1])}", flush=True)
    groups = summarise(rows, sets, sources)
    print_table(groups, sets, sources)
    floor_and_basket = [g["success_rate"] for g in groups.values() if g["success_rate"] is not None]
    met = bool(floor_and_basket) and min(floor_and_basket) >= TARGET_SUCCESS
    print(f"\ntarget >= {TARGET_SUCCESS:.0%} for every set and source: {'met' if met else 'not met'}")
    report.write(
        args.name,
        {
            "scenes_per_group": args.scenes,
            "first_seed": args.seed,
            "sets": list(sets),
            "sources": list(sources),
            "budget_s": args.budget,
            "overrides": list(overrides),
            "disturbance_profile": "realistic",
            "basket_load": BASKET_LOAD,
            "target_success": TARGET_SUCCESS,
            "target_met": met,
            "paper_success": PAPER_SUCCESS,
            "paper_times_s": PAPER_TIMES,
            "groups": groups,
            "wall_s": time.perf_counter() - begin,
            "scenes": rows,
        },
    )


if __name__ == "__main__":
    main()
