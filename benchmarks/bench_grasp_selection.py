"""Grasp selection: AP of the selection's order and EXECUTED grasp success, per object set and per change (issue 9).

For each object set and seed: the dock world's pile at the pick point, the robot at work in front of it,
the realistic disturbance profile. The tree benchmarks/grasp_selection.xml runs RegisterCloud (the fixed
cameras) -> DetectGrasps -> SelectGrasp -> ExecuteGrasp (open, pre-grasp, approach, close, lift) against the
simulated robot. A scene is a success when the world's ground truth shows an object lifted (its centre more
than 0.2 m above where it lay when the tree started) and touching both fingers once the tree has ended.

AP (as benchmarks/bench_grasp_quality.py: the graspnet-style force-closure test against the true meshes at
their poses when the tree started, mean precision over k = 1..50 and mu = 0.2..1.2) is that of the
selection's order: the grasps it keeps, best first, then the rest of the detector's grasps in the
detector's order.

The selection changes are measured cumulatively, each a set of ``selection.*`` config values:
baseline (the paper's R over every reachable grasp, grasp wrapped alone: the selection before issue 9),
+score (R only among grasps scoring >= 0.8 of the best), +wrap (pre-grasp and grasp wrapped together,
branches with a joint step > pi refused), +centroid (long objects held near their centroid), +widest
(closing at or below the widest section), +support (jaw support seen required, on both jaws preferred),
then two ``grip.*`` changes: +level (closing axis within 20 deg of horizontal preferred) and +deeper (the
approach ends up to 4 cm deeper than the detector's grasp while the cloud and floor leave room). The sim
gripper's close ending when its opening settles is on in every row.

Run: python benchmarks/bench_grasp_selection.py [--sets garbage fruits tools bags] [--scenes 5] [--workers 1]
     [--changes baseline +score ...]
Writes benchmarks/results/bench_grasp_selection.json.
"""

from __future__ import annotations

import argparse
import concurrent.futures
import time
from pathlib import Path
from typing import Any

import numpy as np
import py_trees
import report  # benchmarks/report.py, beside this script
from bench_grasp_quality import meshes_in_base

from autotrans import config_loading
from autotrans.config import Config
from autotrans.engine.loader import load
from autotrans.engine.runner import Runner
from autotrans.interfaces import Grasp, PointCloud
from autotrans.randomness import RandomStreams
from autotrans.sim.ground_truth import SimGroundTruth
from autotrans.sim.objects import OBJECT_SETS
from autotrans.sim.session import open_session
from autotrans.skills.grasping.feasibility import feasible_grasps
from autotrans.skills.grasping.quality import MeshScene, average_precision, evaluate_grasps
from autotrans.skills.grasping.rank import RankConstants
from autotrans.skills.grasping.selection import object_shape, select_grasps
from autotrans.skills.manipulation.collision import CollisionScene
from autotrans.skills.perception.segmentation import segment_objects
from autotrans.testing import read_blackboard

TREE_FILE = Path(__file__).resolve().parent / "grasp_selection.xml"
LIFTED_M = 0.2
BUDGET_S = 120.0

# Each change adds its selection.* values to the previous ones.
CHANGES: dict[str, tuple[str, ...]] = {
    "baseline": (
        "selection.min_jaw_contacts=0",
        "selection.prefer_both_jaws=false",
        "selection.score_fraction=0.0",
        "selection.pair_wrap=false",
        "selection.max_joint_step=100.0",
        "selection.prefer_centroid=false",
        "selection.prefer_widest=false",
        "grip.prefer_level_closing=false",
        "grip.extra_depth=0.0",
    ),
    "+score": ("selection.score_fraction=0.8",),
    "+wrap": ("selection.pair_wrap=true", "selection.max_joint_step=3.141593"),
    "+centroid": ("selection.prefer_centroid=true",),
    "+widest": ("selection.prefer_widest=true",),
    "+support": ("selection.min_jaw_contacts=1", "selection.prefer_both_jaws=true"),
    "+level": ("grip.prefer_level_closing=true",),
    "+deeper": (f"grip.extra_depth={Config().grip.extra_depth}",),
}


def overrides_for(change: str) -> list[str]:
    """The config overrides of ``change`` and every change before it."""
    names = list(CHANGES)
    return [text for name in names[: names.index(change) + 1] for text in CHANGES[name]]


def selection_order(grasps: list[Grasp], cloud: PointCloud, config: Config, seed: int) -> list[Grasp]:
    """The grasps in the selection's order (kept ones best first), then the rest in the detector's order."""
    scene = CollisionScene.from_config(config)
    scene.set_cloud(cloud.points)
    height = config.feasibility.floor_height
    reachable = feasible_grasps(
        grasps,
        scene,
        height,
        RankConstants.from_config(config),
        None,
        pair_wrap=config.selection.pair_wrap,
        max_joint_step=config.selection.max_joint_step,
    )
    segmentation = segment_objects(cloud, config.segmentation, RandomStreams(seed)("segmentation"), height)
    shapes = [object_shape(segmentation.cluster(i).points, config.selection) for i in range(segmentation.cluster_count)]
    kept = [
        g.grasp
        for g in select_grasps(
            reachable, shapes, config.selection, config.gripper, config.grasping.extremal_threshold, config.grip
        ).ordered
    ]
    kept_ids = {id(g) for g in kept}
    return kept + [g for g in grasps if id(g) not in kept_ids]


def run_scene(object_set: str, seed: int, change: str) -> dict[str, Any]:
    """One scene with one change: run the tree, read the ground truth, score the selection's order."""
    config = config_loading.load(overrides=[*overrides_for(change), f"run.time_budget_s={BUDGET_S}"])
    py_trees.blackboard.Blackboard.clear()
    begin = time.perf_counter()
    with open_session(config, seed, object_set=object_set, robot_at="pick") as session:
        truth = SimGroundTruth(session)
        start_z = {name: pose[2, 3] for name, pose in truth.object_poses().items()}
        meshes = MeshScene(meshes_in_base(session))
        loaded = load(TREE_FILE)
        runner = Runner(
            loaded,
            config,
            session.world.clock,
            session.world.step,
            robot=session.robot,
            ground_truth=truth,
            random=RandomStreams(seed),
        )
        result = runner.run()
        poses = truth.object_poses()
        held = set(truth.touching_finger("left")) & set(truth.touching_finger("right"))
        lifted = sorted(name for name in held if poses[name][2, 3] - start_z[name] > LIFTED_M)
        row: dict[str, Any] = {
            "set": object_set,
            "seed": seed,
            "change": change,
            "status": result.status,
            "success": bool(lifted),
            "lifted": lifted,
            "error": next(({k: e.get(k) for k in ("node", "error_code", "error_msg")} for e in result.errors), None),
            "sim_time_s": round(result.sim_time, 2),
            "wall_time_s": round(time.perf_counter() - begin, 2),
            "ap": None,
            "detector_rank": None,
        }
        try:
            grasps = read_blackboard("grasps")
            cloud = read_blackboard("cloud")
        except KeyError:
            return row
        order = selection_order(grasps, cloud, config, seed)
        top = order[: config.quality.top_k]
        qualities = evaluate_grasps(top, meshes, config.gripper, floor_z=0.0, config=config.quality)
        row["ap"] = average_precision(qualities, top_k=config.quality.top_k).ap
        try:
            chosen = read_blackboard("grasp")
            row["detector_rank"] = next(i + 1 for i, g in enumerate(grasps) if g is chosen.grasp)
        except (KeyError, StopIteration):
            pass
        return row


def main() -> None:
    """Run every set, scene and change, print the table and write the JSON."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sets", nargs="+", default=list(OBJECT_SETS), choices=list(OBJECT_SETS))
    parser.add_argument("--scenes", type=int, default=5, help="seeded scenes per object set (seeds 0..n-1)")
    parser.add_argument("--first-seed", type=int, default=0)
    parser.add_argument("--workers", type=int, default=1)
    parser.add_argument("--changes", nargs="+", default=list(CHANGES), choices=list(CHANGES))
    args = parser.parse_args()
    jobs = [
        (object_set, seed, change)
        for change in args.changes
        for object_set in args.sets
        for seed in range(args.first_seed, args.first_seed + args.scenes)
    ]
    started = time.perf_counter()
    rows: list[dict[str, Any]] = []
    if args.workers > 1:
        with concurrent.futures.ProcessPoolExecutor(args.workers) as pool:
            rows = list(pool.map(run_scene, *zip(*jobs, strict=True)))
    else:
        rows = [run_scene(*job) for job in jobs]
    print(f"{'set':<9}{'seed':>5} {'change':<10}{'status':<9}{'lifted':<22}{'AP':>7}{'#det':>6}{'wall s':>8}  error")
    for row in rows:
        error = row["error"] or {}
        ap = "" if row["ap"] is None else f"{row['ap']:.3f}"
        print(
            f"{row['set']:<9}{row['seed']:>5} {row['change']:<10}{row['status']:<9}{','.join(row['lifted']):<22}"
            f"{ap:>7}{row['detector_rank'] or '':>6}{row['wall_time_s']:>8.1f}  "
            f"{error.get('node', '')} {error.get('error_code', '')}"
        )
    summary: list[dict[str, Any]] = []
    print(f"\n{'change':<10}" + "".join(f"{s:>16}" for s in args.sets) + f"{'all':>16}")
    for change in args.changes:
        cells = []
        for object_set in [*args.sets, None]:
            chosen = [r for r in rows if r["change"] == change and (object_set is None or r["set"] == object_set)]
            aps = [r["ap"] for r in chosen if r["ap"] is not None]
            wins = sum(r["success"] for r in chosen)
            cell = {
                "change": change,
                "set": object_set or "all",
                "scenes": len(chosen),
                "success": wins,
                "success_rate": wins / len(chosen) if chosen else 0.0,
                "ap": float(np.mean(aps)) if aps else None,
            }
            summary.append(cell)
            cells.append(f"{wins}/{len(chosen)} AP {cell['ap'] or 0.0:.2f}")
        print(f"{change:<10}" + "".join(f"{c:>16}" for c in cells))
    print(f"{len(rows)} runs in {time.perf_counter() - started:.0f} s")
    report.write(
        "bench_grasp_selection",
        {
            "scenes": args.scenes,
            "first_seed": args.first_seed,
            "changes": {name: list(CHANGES[name]) for name in args.changes},
            "summary": summary,
            "results": rows,
        },
    )


if __name__ == "__main__":
    main()
