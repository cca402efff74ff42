"""Building the dock world's map: drift and map quality with and without scan matching, and build time.

For each seed the robot drives the world's exploration route once (`autotrans map build`'s survey);
the recorded (odometry, scan) pairs are then mapped twice, with the scan matcher (what the command
ships) and without it (odometry alone), and both maps are compared with the world's true occupancy
(``autotrans.experiments.mapping.map_quality``).

Run: python benchmarks/bench_mapping.py [--world dock] [--seeds 0 1 2]
Writes benchmarks/results/bench_mapping.json.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import time

import numpy as np
import report  # benchmarks/report.py, beside this script

from autotrans.config import Config
from autotrans.experiments.mapping import MapBuildSpec, build_map, map_quality
from autotrans.interfaces import Pose2D, wrap_angle
from autotrans.skills.navigation.mapping import OccupancyMapper


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--world", default="dock")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    args = parser.parse_args()
    config = Config()
    lidar = config.robot.lidar_position
    rows = []
    for seed in args.seeds:
        built = build_map(MapBuildSpec(world=args.world, seed=seed, config=config))
        start = Pose2D(*built.world.start)
        variants = {}
        for matching in (True, False):
            mapping = dataclasses.replace(config.mapping, scan_matching=matching)
            mapper = OccupancyMapper(mapping, Pose2D(lidar[0], lidar[1], 0.0), start)
            began = time.perf_counter()
            grid = mapper.build(built.readings)
            seconds = time.perf_counter() - began
            errors = [
                (estimate.distance_to(truth), abs(wrap_angle(estimate.yaw - truth.yaw)))
                for estimate, truth in zip(mapper.trajectory, built.true_poses, strict=True)
            ]
            quality = map_quality(grid, built.world, built.route, config)
            variants["matched" if matching else "odometry"] = {
                "final_position_error_m": errors[-1][0],
                "final_heading_error_deg": math.degrees(errors[-1][1]),
                "max_position_error_m": max(e[0] for e in errors),
                "mapping_s": seconds,
                "per_scan_ms": 1000.0 * seconds / max(mapper.updates, 1),
                **dataclasses.asdict(quality),
            }
        rows.append(
            {
                "seed": seed,
                "completed": built.completed,
                "distance_m": built.distance,
                "sim_s": built.sim_time,
                "build_wall_s": built.wall_time,
                "scans": built.updates,
                "map_cells": [built.grid.geometry.width, built.grid.geometry.height],
                **{f"{name}.{key}": value for name, values in variants.items() for key, value in values.items()},
            }
        )
        row = rows[-1]
        print(
            f"seed {seed}: {row['distance_m']:.1f} m, {row['scans']} scans, {row['sim_s']:.0f} s sim, "
            f"{row['build_wall_s']:.1f} s wall (mapping {row['matched.mapping_s']:.1f} s, "
            f"{row['matched.per_scan_ms']:.0f} ms/scan matched, {row['odometry.per_scan_ms']:.0f} ms/scan without)"
        )
        for name in ("odometry", "matched"):
            print(
                f"  {name:>8}: final error {row[f'{name}.final_position_error_m']:.3f} m "
                f"{row[f'{name}.final_heading_error_deg']:.2f} deg "
                f"(worst {row[f'{name}.max_position_error_m']:.3f} m); "
                f"walls within one cell {row[f'{name}.wall_mapped']:.1%}, free marked occupied "
                f"{row[f'{name}.free_marked_occupied']:.2%}, streets free {row[f'{name}.street_free']:.1%}, "
                f"obstacles not free {row[f'{name}.obstacle_not_free']:.1%}"
            )
    keys = ["final_position_error_m", "wall_mapped", "free_marked_occupied", "street_free"]
    print("median over seeds:")
    for name in ("odometry", "matched"):
        medians = {key: float(np.median([row[f"{name}.{key}"] for row in rows])) for key in keys}
        print(f"  {name:>8}: " + ", ".join(f"{key} {value:.4g}" for key, value in medians.items()))
    report.write("bench_mapping", {"world": args.world, "config": dataclasses.asdict(config.mapping), "rows": rows})


if __name__ == "__main__":
    main()
