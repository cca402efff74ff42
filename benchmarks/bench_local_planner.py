"""Cycle time of the trajectory-rollout local planner on a 10 x 10 m, 0.05 m local costmap.

Run: python benchmarks/bench_local_planner.py [--seed N] [--cycles N]
Prints a table and writes benchmarks/results/bench_local_planner.json.
Target on 2 cores: one compute_velocity cycle <= 10 ms (issue 8), the costmap changing every cycle.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
import report  # benchmarks/report.py, beside this script
from scipy import ndimage

from autotrans.config import Config
from autotrans.interfaces import Pose2D
from autotrans.skills.navigation.grid import INSCRIBED_INFLATED_OBSTACLE, LETHAL_OBSTACLE, Costmap, GridGeometry
from autotrans.skills.navigation.local_planner import TrajectoryRollout

SIZE, RESOLUTION, INFLATION = 10.0, 0.05, 0.5  # the paper's local costmap: 10 m window, 0.5 m inflation


def cluttered_costmap(rng: np.random.Generator, centre: tuple[float, float], corridor: float) -> Costmap:
    """Random boxes and two walls along a corridor of the given width around y = 0, inflated as the local map."""
    cells = int(round(SIZE / RESOLUTION))
    geometry = GridGeometry(cells, cells, RESOLUTION, Pose2D(centre[0] - SIZE / 2, centre[1] - SIZE / 2, 0.0))
    xy = geometry.cell_to_world(*np.indices(geometry.shape).reshape(2, -1))
    x, y = xy[:, 0].reshape(geometry.shape), xy[:, 1].reshape(geometry.shape)
    lethal = (np.abs(y) >= corridor / 2) & (np.abs(y) <= corridor / 2 + 0.1)
    for _ in range(12):
        bx, by = rng.uniform(centre[0] - 5, centre[0] + 5), rng.uniform(-5, 5)
        if abs(by) < corridor / 2 + 0.3:
            continue  # keep the corridor passable
        lethal |= (np.abs(x - bx) < rng.uniform(0.1, 0.4)) & (np.abs(y - by) < rng.uniform(0.1, 0.4))
    distance = ndimage.distance_transform_edt(~lethal) * RESOLUTION
    costs = np.where(distance <= INFLATION, INSCRIBED_INFLATED_OBSTACLE, 0).astype(np.uint8)
    costs[lethal] = LETHAL_OBSTACLE
    return Costmap(geometry, costs)


def time_cycles(planner: TrajectoryRollout, costmaps: list[Costmap], velocity: tuple[float, float]) -> list[float]:
    path = np.column_stack([np.linspace(-2.0, 12.0, 29), np.zeros(29)])
    times = []
    for i, costmap in enumerate(costmaps):
        pose = Pose2D(0.01 * i, 0.0, 0.0)
        start = time.perf_counter()
        command = planner.compute_velocity(pose, velocity, path, costmap)
        times.append(time.perf_counter() - start)
        assert command.valid, command.reason
    return times


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--cycles", type=int, default=200)
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed)
    config = Config()
    length, width, _ = config.robot.base_size
    footprint = np.array(
        [[length / 2, width / 2], [-length / 2, width / 2], [-length / 2, -width / 2], [length / 2, -width / 2]]
    )
    period = 1.0 / config.engine.tick_rate_hz
    planner = TrajectoryRollout(config.local_planner, footprint, period, config.base)
    rows: list[tuple[str, float, float, float, str]] = []
    results: dict[str, dict[str, float]] = {}
    cases = [
        ("open corridor 6 m, costmap unchanged", 6.0, False, (0.5, 0.0)),
        ("open corridor 6 m, new costmap every cycle", 6.0, True, (0.5, 0.0)),
        ("narrow corridor 2.8 m, new costmap every cycle", 2.8, True, (0.5, 0.0)),
        ("narrow corridor 2.8 m, at rest (in-place turns too)", 2.8, True, (0.0, 0.0)),
    ]
    for name, corridor, fresh, velocity in cases:
        if fresh:
            costmaps = [cluttered_costmap(rng, (0.01 * i, 0.0), corridor) for i in range(args.cycles)]
        else:
            costmaps = [cluttered_costmap(rng, (0.0, 0.0), corridor)] * args.cycles
        planner.reset()
        times = time_cycles(planner, costmaps, velocity)
        median, p95 = statistics.median(times) * 1e3, float(np.percentile(times, 95)) * 1e3
        worst = max(times) * 1e3
        rows.append((name, median, p95, worst, "<= 10"))
        results[name] = {"median_ms": median, "p95_ms": p95, "max_ms": worst, "cycles": len(times)}
    moving = planner._sample(Pose2D(0.0, 0.0, 0.0), (0.5, 0.0), 10.0)
    print(f"{'case':<55} {'median ms':>10} {'p95 ms':>8} {'max ms':>8}  target")
    for name, median, p95, worst, target in rows:
        print(f"{name:<55} {median:>10.2f} {p95:>8.2f} {worst:>8.2f}  {target}")
    print(f"at 0.5 m/s: {len(moving.linear)} trajectories of {moving.x.shape[1]} poses, checked against")
    print(f"the footprint as {len(planner.cover.radii)} circles")
    report.write(
        "bench_local_planner",
        {
            "costmap": {"size_m": SIZE, "resolution_m": RESOLUTION, "inflation_m": INFLATION},
            "seed": args.seed,
            "cases": results,
            "footprint_circles": len(planner.cover.radii),
            "trajectories_at_full_speed": len(moving.linear),
            "poses_per_trajectory": int(moving.x.shape[1]),
        },
    )


if __name__ == "__main__":
    main()
