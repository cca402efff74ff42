"""Speed of UR10 kinematics, one collision check and grasp feasibility.

Run: python benchmarks/bench_kinematics.py [--seed N]
Prints a table and writes benchmarks/results/bench_kinematics.json.
Targets on 2 cores: IK >= 100 000 poses/s; one collision check well under 1 ms; 50 grasps <= 0.1 s.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
import report  # benchmarks/report.py, beside this script

from autotrans.config import Config
from autotrans.interfaces import Grasp
from autotrans.skills.grasping.feasibility import feasible_grasps
from autotrans.skills.grasping.rank import RankConstants
from autotrans.skills.manipulation import kinematics as kin
from autotrans.skills.manipulation.collision import CollisionScene, octree_from_points


def best_of(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def synthetic_scene(rng: np.random.Generator, n_points: int = 50_000, n_objects: int = 10, per_object: int = 5):
    """A floor patch in front of the robot with can-like objects, and top-ish grasps on them."""
    n_floor = n_points - n_objects * 1000
    floor = np.column_stack(
        [rng.uniform(0.9, 1.9, n_floor), rng.uniform(-0.6, 0.6, n_floor), rng.normal(0.0, 0.001, n_floor)]
    )
    parts, grasps = [floor], []
    centres = np.column_stack([rng.uniform(1.0, 1.6, n_objects), rng.uniform(-0.4, 0.4, n_objects)])
    for cx, cy in centres:
        angle = rng.uniform(0, 2 * np.pi, 1000)
        parts.append(np.column_stack([cx + 0.03 * np.cos(angle), cy + 0.03 * np.sin(angle), rng.uniform(0, 0.1, 1000)]))
        for _ in range(per_object):
            yaw, tilt = rng.uniform(0, np.pi), rng.uniform(0, 0.6)
            approach = np.array([np.sin(tilt) * np.cos(yaw + 1), np.sin(tilt) * np.sin(yaw + 1), -np.cos(tilt)])
            closing = np.cross(approach, [np.cos(yaw), np.sin(yaw), 0.0])
            closing /= np.linalg.norm(closing)
            rotation = np.column_stack([approach, closing, np.cross(approach, closing)])
            grasps.append(Grasp(position=np.array([cx, cy, 0.11]), rotation=rotation, width=0.06))
    return np.concatenate(parts), grasps


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed)
    config = Config()
    rows: list[tuple[str, float, str, str]] = []

    q = rng.uniform(-np.pi, np.pi, (100_000, 6))
    poses = kin.forward(q)
    t = best_of(lambda: kin.forward(q), 3)
    rows.append(("FK batched (100k configurations)", len(q) / t, "configs/s", ""))
    t = best_of(lambda: [kin.forward(x) for x in q[:2000]], 3)
    rows.append(("FK single", 2000 / t, "configs/s", ""))
    t = best_of(lambda: kin.inverse_many(poses), 3)
    rows.append(("IK batched (100k poses, one call)", len(poses) / t, "poses/s", ">= 100000"))
    chunks = np.array_split(poses, 10)
    t = best_of(lambda: [kin.inverse_many(c) for c in chunks], 3)
    rows.append(("IK batched (10k poses per call)", len(poses) / t, "poses/s", ">= 100000"))
    t = best_of(lambda: [kin.inverse(p) for p in poses[:2000]], 3)
    rows.append(("IK single pose (inverse)", 2000 / t, "poses/s", ""))

    cloud, grasps = synthetic_scene(rng)
    t = best_of(lambda: octree_from_points(cloud, config.feasibility.octree_resolution), 3)
    rows.append((f"octree build ({len(cloud)} points)", t * 1e3, "ms", "< 200"))
    scene = CollisionScene.from_config(config, cloud=cloud)
    checks = []
    for x in rng.uniform(-np.pi, np.pi, (3000, 6)):
        start = time.perf_counter()
        scene.in_collision(x, 0.07)
        checks.append(time.perf_counter() - start)
    rows.append(("collision check, random q (median)", statistics.median(checks) * 1e3, "ms", "<< 1"))
    home = np.array(config.arm.home)
    free = []
    for _ in range(3000):
        start = time.perf_counter()
        scene.in_collision(home, 0.07)
        free.append(time.perf_counter() - start)
    rows.append(("collision check, free q = home (median)", statistics.median(free) * 1e3, "ms", "<< 1"))
    rank = RankConstants.from_config(config)
    results = feasible_grasps(grasps, scene, 0.0, rank)
    t = statistics.median([best_of(lambda: feasible_grasps(grasps, scene, 0.0, rank), 1) for _ in range(7)])
    rows.append((f"feasibility of {len(grasps)} grasps ({len(results)} feasible), median", t, "s", "<= 0.1"))

    width = max(len(r[0]) for r in rows)
    print(f"{'measure':<{width}}  {'value':>14}  {'unit':<10} target")
    for name, value, unit, target in rows:
        print(f"{name:<{width}}  {value:>14,.3f}  {unit:<10} {target}")

    report.write(
        "bench_kinematics",
        {"seed": args.seed, "results": [{"measure": n, "value": v, "unit": u, "target": tg} for n, v, u, tg in rows]},
    )


if __name__ == "__main__":
    main()
