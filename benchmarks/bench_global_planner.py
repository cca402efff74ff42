"""Global planning time and path cost, each path checked against an independent Dijkstra.

Run: python benchmarks/bench_global_planner.py [--seed N] [--queries N]
Prints a table and writes benchmarks/results/bench_global_planner.json.
Maps: the shipped dock map (assets/maps/dock.yaml; when it is absent, the dock world's boxes rasterised
at 0.05 m, said so in the output), ../shared/data/tb3_sandbox.yaml (a real ROS map; planned for a
TurtleBot-sized footprint, since the Warthog fits nowhere between its pillars), and a synthetic
1000 x 1000 grid of random rectangles. Times: "plan ms" is the best of three plan_path calls (the
planner's A*); "scipy ms" is, as a baseline in the same run, scipy's compiled Dijkstra over the same
grid's graph (graph built beforehand, search only), which is what the planner used before; "first ms" is
the first plan in the process (numba loads the compiled search from its cache, or compiles it).
The reference is a plain heapq Dijkstra over the same cost model (navfn cell costs, 8 neighbours, a
step costs its length times the mean of its two cells), stopping when the goal is popped.
Target on 2 cores: a plan on the 1000 x 1000 grid in <= 100 ms.
"""

from __future__ import annotations

import argparse
import heapq
import math
import time
from pathlib import Path

import numpy as np
import report  # benchmarks/report.py, beside this script
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from autotrans.config import Config
from autotrans.interfaces import Pose2D
from autotrans.skills.navigation.costmap import footprint_polygon, global_costmap, inscribed_radius
from autotrans.skills.navigation.global_planner import (
    HIGHEST_PASSABLE_COST,
    PlanningError,
    plan_path,
    traversal_costs,
)
from autotrans.skills.navigation.grid import OCCUPIED, Costmap, GridGeometry, OccupancyGrid
from autotrans.skills.navigation.map_io import load_map

REPO = Path(__file__).resolve().parents[1]
SANDBOX = REPO.parent / "shared" / "data" / "tb3_sandbox.yaml"
TURTLEBOT_SIZE = (0.28, 0.28)  # TurtleBot3 Burger-like footprint for the sandbox (m)


def reference_cost(costmap: Costmap, start: tuple[int, int], goal: tuple[int, int], config) -> float:
    """A plain heapq Dijkstra of the same cost model, independent of the planner's graph and of scipy."""
    cells = traversal_costs(costmap.costs, config)
    height, width = cells.shape
    flat = [c if math.isfinite(c) else -1.0 for c in cells.ravel().tolist()]
    s, g = start[0] * width + start[1], goal[0] * width + goal[1]
    if flat[s] < 0:
        flat[s] = HIGHEST_PASSABLE_COST
    steps = [(dr, dc, math.hypot(dr, dc)) for dr in (-1, 0, 1) for dc in (-1, 0, 1) if dr or dc]
    best = {s: 0.0}
    queue = [(0.0, s)]
    while queue:
        d, u = heapq.heappop(queue)
        if u == g:
            return d
        if d > best[u]:
            continue
        r, c = divmod(u, width)
        here = flat[u]
        for dr, dc, length in steps:
            nr, nc = r + dr, c + dc
            if 0 <= nr < height and 0 <= nc < width:
                v = nr * width + nc
                there = flat[v]
                if there < 0:
                    continue
                nd = d + 0.5 * (here + there) * length
                if nd < best.get(v, math.inf):
                    best[v] = nd
                    heapq.heappush(queue, (nd, v))
    return math.inf


def dock_map() -> tuple[OccupancyGrid, str]:
    shipped = REPO / "assets" / "maps" / "dock.yaml"
    if shipped.is_file():
        return load_map(shipped), f"dock ({shipped.relative_to(REPO)})"
    from autotrans.sim.worlds import load_world

    world = load_world("dock")
    occupied, (x0, y0) = world.occupancy(0.05)
    grid = OccupancyGrid(
        GridGeometry(occupied.shape[1], occupied.shape[0], 0.05, Pose2D(x0, y0, 0.0)),
        np.where(occupied, OCCUPIED, 0).astype(np.int8),
    )
    return grid, "dock (assets/maps/dock.yaml absent: the dock world's boxes rasterised)"


def synthetic_map(rng: np.random.Generator, size: int = 1000) -> OccupancyGrid:
    data = np.zeros((size, size), dtype=np.int8)
    for _ in range(60):
        r, c = rng.integers(0, size, 2)
        h, w = rng.integers(5, 60, 2)
        data[r : r + h, c : c + w] = OCCUPIED
    data[:60, :60] = data[-60:, -60:] = 0  # free corners for the corner-to-corner query
    return OccupancyGrid(GridGeometry(size, size, 0.05), data)


def free_points(rng: np.random.Generator, costmap: Costmap, count: int) -> list[tuple[float, float]]:
    rows, cols = np.nonzero(costmap.costs < 253)
    picks = rng.choice(len(rows), size=count, replace=False)
    return [tuple(p) for p in costmap.geometry.cell_to_world(rows[picks], cols[picks]).tolist()]


def scipy_dijkstra_seconds(costmap: Costmap, start: tuple[int, int], config) -> float:
    """The baseline: scipy's Dijkstra from the start over the grid's 8-connected graph (search time only)."""
    cells = traversal_costs(costmap.costs, config)
    cells[start] = min(cells[start], HIGHEST_PASSABLE_COST)
    height, width = cells.shape
    flat = cells.ravel()
    index = np.arange(height * width).reshape(height, width)
    tails, heads, weights = [], [], []
    for dr, dc in ((0, 1), (1, -1), (1, 0), (1, 1)):
        rows_a = slice(0, height - dr)
        cols_a = slice(max(0, -dc), width - max(0, dc))
        rows_b = slice(dr, height)
        cols_b = slice(max(0, dc), width + min(0, dc) if dc < 0 else width)
        a = index[rows_a, cols_a].ravel()
        b = index[rows_b, cols_b].ravel()
        keep = np.isfinite(flat[a]) & np.isfinite(flat[b])
        tails.append(a[keep])
        heads.append(b[keep])
        weights.append(math.hypot(dr, dc) * 0.5 * (flat[a[keep]] + flat[b[keep]]))
    graph = csr_matrix((np.concatenate(weights), (np.concatenate(tails), np.concatenate(heads))), (flat.size,) * 2)
    began = time.perf_counter()
    dijkstra(graph, directed=False, indices=start[0] * width + start[1])
    return time.perf_counter() - began


def measure(name: str, costmap: Costmap, start, goal, config, rows: list[dict]) -> None:
    try:
        plan = plan_path(costmap, Pose2D(*start, 0.0), Pose2D(*goal, 0.0), config)
    except PlanningError as error:
        rows.append({"map": name, "start": start, "goal": goal, "error": error.code.name})
        return
    best = min(plan_path(costmap, Pose2D(*start, 0.0), Pose2D(*goal, 0.0), config).planning_time_s for _ in range(3))
    cells = [tuple(int(v[0]) for v in costmap.geometry.world_to_cell(np.array([p]))) for p in (start, goal)]
    baseline = scipy_dijkstra_seconds(costmap, cells[0], config)
    began = time.perf_counter()
    expected = reference_cost(costmap, cells[0], cells[1], config)
    rows.append(
        {
            "map": name,
            "cells": f"{costmap.geometry.width}x{costmap.geometry.height}",
            "start": start,
            "goal": goal,
            "plan_ms": best * 1e3,
            "scipy_dijkstra_ms": baseline * 1e3,
            "cost": plan.cost,
            "reference_cost": expected,
            "relative_difference": abs(plan.cost - expected) / max(expected, 1e-12),
            "reference_s": time.perf_counter() - began,
            "length_m": plan.length,
            "points": len(plan.points),
        }
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--queries", type=int, default=2, help="random start/goal pairs per map (default 2)")
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed)
    config = Config()
    warthog = inscribed_radius(footprint_polygon(*config.robot.base_size[:2]))
    rows: list[dict] = []

    grid, dock_name = dock_map()
    print(f"map: {dock_name}")
    costmap = global_costmap(grid, config.global_costmap, warthog)
    began = time.perf_counter()
    plan_path(costmap, Pose2D(6.0, 8.0, 0.0), Pose2D(6.5, 8.0, 0.0), config.global_planner)
    first_ms = (time.perf_counter() - began) * 1e3
    print(f"first plan in the process: {first_ms:.0f} ms (numba's cache loaded, or the search compiled)")
    from autotrans.sim.worlds import load_world

    world = load_world("dock")
    named = [(world.start[:2], world.pick), (world.pick, world.drop), (world.start[:2], world.drop)]
    for start, goal in named:
        measure("dock", costmap, tuple(start), tuple(goal), config.global_planner, rows)

    if SANDBOX.is_file():
        sandbox = load_map(SANDBOX)
        costmap = global_costmap(sandbox, config.global_costmap, inscribed_radius(footprint_polygon(*TURTLEBOT_SIZE)))
        print(f"map: {SANDBOX.name} (TurtleBot-sized footprint {TURTLEBOT_SIZE[0]} x {TURTLEBOT_SIZE[1]} m)")
        points = free_points(rng, costmap, 2 * args.queries)
        for start, goal in zip(points[::2], points[1::2], strict=True):
            measure("tb3_sandbox", costmap, start, goal, config.global_planner, rows)
    else:
        print(f"{SANDBOX} absent: the sandbox rows are skipped")

    synthetic = synthetic_map(rng)
    costmap = global_costmap(synthetic, config.global_costmap, warthog)
    measure("synthetic", costmap, (1.0, 1.0), (49.0, 49.0), config.global_planner, rows)
    points = free_points(rng, costmap, 2 * args.queries)
    for start, goal in zip(points[::2], points[1::2], strict=True):
        measure("synthetic", costmap, start, goal, config.global_planner, rows)

    print(
        f"{'map':<12} {'cells':>9} {'start':>16} {'goal':>16} {'plan ms':>8} {'scipy ms':>8} "
        f"{'cost':>10} {'reference':>10} {'rel diff':>9} {'length m':>9}"
    )
    for row in rows:
        ends = f"{row['map']:<12} {row.get('cells', ''):>9} {str(tuple(round(v, 2) for v in row['start'])):>16} "
        ends += f"{str(tuple(round(v, 2) for v in row['goal'])):>16}"
        if "error" in row:
            print(f"{ends} {row['error']}")
            continue
        print(
            f"{ends} {row['plan_ms']:8.1f} {row['scipy_dijkstra_ms']:8.1f} "
            f"{row['cost']:10.0f} {row['reference_cost']:10.0f} "
            f"{row['relative_difference']:9.1e} {row['length_m']:9.2f}"
        )
    big = [row for row in rows if row["map"] == "synthetic" and "plan_ms" in row]
    worst = max(big, key=lambda row: row["plan_ms"])
    print(
        f"target: a plan on 1000 x 1000 in <= 100 ms; worst {worst['plan_ms']:.1f} ms "
        f"(scipy's Dijkstra on the same query {worst['scipy_dijkstra_ms']:.1f} ms)"
    )
    report.write("bench_global_planner", {"dock_map": dock_name, "first_plan_ms": first_ms, "rows": rows})


if __name__ == "__main__":
    main()
