"""The world made realistic: how far the wind moves the pile, and whether the robot is put on top of it.

For every object set and seed (the dock world, the realistic disturbance profile, the robot at the
world's start so it touches nothing):
- wind: how far each object moves in --seconds of wind under the wind profile as before (``uniform``:
  the 10 m speed all the way down) and now (``log``: the boundary-layer law at each object's height),
  beside the ideal profile's no-wind run, which shows how much the pile still settles by itself;
- start pose: whether the base at the pick point overlaps an object's footprint at the nominal place
  (as before: no clearance, no back-off) and at the place :func:`approach_pose` now chooses, and how
  far that backs off.

Run: python benchmarks/bench_world_realism.py [--seeds 20] [--seconds 5]
Writes benchmarks/results/bench_world_realism.json.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import time

import numpy as np
import report  # benchmarks/report.py, beside this script

from autotrans.config import Config
from autotrans.errors import InputError
from autotrans.sim.objects import SET_NAMES
from autotrans.sim.session import approach_pose, footprint_overlaps_base, open_session

WIND_CASES = ("uniform", "log", "ideal")


def _config(case: str) -> Config:
    """The default configuration with the wind profile of one case ("ideal": the no-wind profile)."""
    config = Config()
    disturbances = config.disturbances
    if case == "ideal":
        disturbances = dataclasses.replace(disturbances, profile="ideal")
    else:
        disturbances = dataclasses.replace(disturbances, profile="realistic", wind_profile=case)
    return dataclasses.replace(config, disturbances=disturbances)


def _moves(config: Config, seed: int, object_set: str, seconds: float) -> list[float]:
    """How far (m, in the plane) each object moves in ``seconds`` of the configuration's weather."""
    with open_session(config, seed, object_set=object_set, robot_at="start") as session:
        before = session.scene.object_poses()
        session.world.step_for(seconds)
        after = session.scene.object_poses()
    return [float(np.linalg.norm(after[name][:2, 3] - before[name][:2, 3])) for name in before]


def _start_poses(config: Config, seed: int, object_set: str) -> dict[str, float | bool]:
    """Whether the base overlaps an object at the nominal place and at the chosen one, and the back-off (m)."""
    nominal_config = dataclasses.replace(
        config, scene=dataclasses.replace(config.scene, start_clearance=0.0, start_max_backoff=0.0)
    )
    half = np.array(config.robot.base_size[:2]) / 2.0
    with open_session(config, seed, object_set=object_set, robot_at="start") as session:
        scene = session.scene
        try:
            approach_pose(scene, nominal_config)
            overlap_before = False
        except InputError:
            overlap_before = True
        chosen = approach_pose(scene, config)
        overlap_after = any(footprint_overlaps_base(chosen, half, scene.footprint(name)) for name in scene.objects)
        backoff = math.hypot(chosen.x - scene.pick[0], chosen.y - scene.pick[1]) - config.robot.camera_target[0]
    return {"overlap_before": overlap_before, "overlap_after": overlap_after, "backoff": backoff}


def bench(seeds: int, seconds: float, sets: tuple[str, ...]) -> dict[str, dict]:
    """Per object set: the wind's moves in each case and the start-pose overlaps over ``seeds`` scenes."""
    configs = {case: _config(case) for case in WIND_CASES}
    results: dict[str, dict] = {}
    for object_set in sets:
        start = time.perf_counter()
        per_case: dict[str, list[list[float]]] = {case: [] for case in WIND_CASES}
        poses = []
        for seed in range(seeds):
            for case in WIND_CASES:
                per_case[case].append(_moves(configs[case], seed, object_set, seconds))
            poses.append(_start_poses(configs["log"], seed, object_set))
        wind = {}
        for case, scenes in per_case.items():
            scene_max = [max(moves) for moves in scenes]
            every = [move for moves in scenes for move in moves]
            wind[case] = {
                "scene_max_median_m": float(np.median(scene_max)),
                "scene_max_max_m": float(np.max(scene_max)),
                "object_mean_m": float(np.mean(every)),
                "objects_over_0_3_m": int(sum(move > 0.3 for move in every)),
                "objects": len(every),
            }
        backoffs = [float(pose["backoff"]) for pose in poses]
        results[object_set] = {
            "scenes": seeds,
            "wind": wind,
            "overlap_before": int(sum(bool(pose["overlap_before"]) for pose in poses)),
            "overlap_after": int(sum(bool(pose["overlap_after"]) for pose in poses)),
            "backoff_max_m": max(backoffs),
            "backed_off": int(sum(b > 1e-9 for b in backoffs)),
            "wall_s": time.perf_counter() - start,
        }
    return results


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=20, help="seeded scenes per object set (default 20)")
    parser.add_argument("--seconds", type=float, default=5.0, help="simulated seconds of wind (default 5)")
    parser.add_argument("--sets", nargs="+", default=list(SET_NAMES), choices=SET_NAMES, help="object sets")
    args = parser.parse_args()
    results = bench(args.seeds, args.seconds, tuple(args.sets))
    print(f"objects' moves in {args.seconds:g} s of the realistic wind (2.5 m/s at 10 m, gusts 1.5 m/s), robot away")
    print("max move per scene, median / max over scenes (m); objects moved > 0.3 m")
    header = f"{'set':8} {'uniform (before)':>24} {'log law (now)':>24} {'no wind':>20}"
    print(header)
    for object_set, row in results.items():
        cells = []
        for case in WIND_CASES:
            w = row["wind"][case]
            cells.append(
                f"{w['scene_max_median_m']:.3f} / {w['scene_max_max_m']:.3f}  "
                f"{w['objects_over_0_3_m']:>2}/{w['objects']:<3}"
            )
        print(f"{object_set:8} {cells[0]:>24} {cells[1]:>24} {cells[2]:>20}")
    print()
    print("robot at the pick point: scenes whose base overlaps an object's footprint")
    print(f"{'set':8} {'scenes':>6} {'before':>7} {'now':>4} {'backed off':>10} {'max back-off (m)':>17}")
    for object_set, row in results.items():
        print(
            f"{object_set:8} {row['scenes']:>6} {row['overlap_before']:>7} {row['overlap_after']:>4} "
            f"{row['backed_off']:>10} {row['backoff_max_m']:>17.2f}"
        )
    report.write("bench_world_realism", {"seeds": args.seeds, "seconds": args.seconds, "sets": results})


if __name__ == "__main__":
    main()
