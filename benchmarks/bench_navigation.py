"""Navigation: the paper's navigation success (1 / plans per goal) over seeded start and goal pairs in the dock world.

Each pair is a start and a goal pose drawn at random in free street space where the 1.52 x 1.38 m base fits:
cells of the global costmap of assets/maps/dock.yaml cheaper than the inscribed cost (253), reachable from the
world's start, and where the world file's obstacles leave a disc free of the base's circumscribed radius (1.03 m)
plus the local costmap's inflation radius (0.5 m) plus one local cell (--margin 0 keeps the bare circumscribed
radius), and away from the pile the trial places at the pick point and the bin at the drop point;
the goal 8-40 m from the start in a straight line, both headings uniform. A pair is one trial (the tree
benchmarks/navigate.xml: just ``Navigate goal="{goal}"``) with the robot started at the start pose and the
navigation stack localised there, in the default world with the realistic disturbance profile, under a
generous simulated-time budget.

Per pair: the tree's status, the plans the goal needed and the paper's navigation success (1 / plans on
SUCCESS, 0 otherwise), simulated and wall time, the path driven (true poses, once per control period),
the final true position and heading error to the goal, the localisation error at the end (estimate vs
truth), the robot's collisions, and the error code on failure. Totals: success rate, mean navigation
success, median and max times, real-time factor. Target: mean navigation success >= 0.98 (the paper: 96.1 %).

The pairs and every trial's seed follow from --seed alone, and a trial is a pure function of its spec, so the
results (apart from wall times) are the same whatever --workers. Run folders (trace.jsonl, result.json) go to
benchmarks/results/navigation_runs/seed-<seed>/pair-<i>.

Run: python benchmarks/bench_navigation.py [--pairs 20] [--seed 0] [--workers 1] [--budget 240] [--only 1,2]
    [--set KEY=VALUE]
Prints a table and writes benchmarks/results/bench_navigation.json (bench_navigation_subset.json with --only).
"""

from __future__ import annotations

import argparse
import concurrent.futures
import math
import statistics
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import report  # benchmarks/report.py, beside this script
from scipy import ndimage

from autotrans import config_loading
from autotrans.config import Config
from autotrans.engine.runner import Runner
from autotrans.errors import InputError
from autotrans.experiments import TrialSpec, run_trial
from autotrans.interfaces import Pose2D, wrap_angle
from autotrans.sim.session import base_circumscribed_radius
from autotrans.sim.worlds import WorldSpec, load_world
from autotrans.skills.navigation import costmap as costmaps
from autotrans.skills.navigation.grid import INSCRIBED_INFLATED_OBSTACLE, Costmap
from autotrans.skills.navigation.map_io import load_map

HERE = Path(__file__).resolve().parent
MAP_FILE = HERE.parent / "assets" / "maps" / "dock.yaml"
TREE_FILE = HERE / "navigate.xml"
RUNS = report.RESULTS / "navigation_runs"
MIN_DISTANCE_M = 8.0
PILE_SCATTER_M = 0.5  # how far beyond scene.pile_radius pile objects may lie once settled (ours)
MAX_DISTANCE_M = 40.0
TARGET_NAVIGATION_SUCCESS = 0.98
PAPER_NAVIGATION_SUCCESS = 0.961


@dataclass(frozen=True)
class Pair:
    """One benchmark pair: where the robot starts, where it goes, and the trial's seed."""

    index: int
    start: Pose2D
    goal: Pose2D
    seed: int

    @property
    def distance(self) -> float:
        """Straight-line distance from start to goal (m)."""
        return self.start.distance_to(self.goal)


def free_cells(
    costmap: Costmap,
    world: WorldSpec,
    start_xy: tuple[float, float],
    radius: float,
    keep_out: tuple[tuple[float, float, float], ...] = (),
) -> np.ndarray:
    """World (x, y) centres of the cells a start or goal may take: see the module docstring.

    Only the connected free region that holds the world's start counts: a pose inside a closed yard would
    have no path, which says nothing about navigation. ``keep_out`` discs (x, y, r) are left out too.
    """
    free = costmap.costs < INSCRIBED_INFLATED_OBSTACLE
    labels, _count = ndimage.label(free)
    row, col = costmap.geometry.world_to_cell(np.array([start_xy], dtype=float))
    region = labels == labels[int(row[0]), int(col[0])]
    rows, cols = np.nonzero(region)
    centres = np.asarray(costmap.geometry.cell_to_world(rows, cols), dtype=float).reshape(-1, 2)
    clear = world.clearance(centres[:, 0], centres[:, 1]) > radius
    for x, y, r in keep_out:
        clear &= np.hypot(centres[:, 0] - x, centres[:, 1] - y) > r
    return centres[clear]


def draw_pairs(candidates: np.ndarray, count: int, seed: int) -> list[Pair]:
    """``count`` pairs drawn from ``candidates`` by one random stream of ``seed`` (the goal 8-40 m from the start)."""
    rng = np.random.default_rng(seed)
    pairs: list[Pair] = []
    while len(pairs) < count:
        start_xy = candidates[rng.integers(len(candidates))]
        distances = np.hypot(*(candidates - start_xy).T)
        eligible = np.flatnonzero((distances >= MIN_DISTANCE_M) & (distances <= MAX_DISTANCE_M))
        if len(eligible) == 0:
            continue
        goal_xy = candidates[eligible[rng.integers(len(eligible))]]
        yaws = rng.uniform(-math.pi, math.pi, size=2)
        trial_seed = int(rng.integers(2**31))
        # Rounded as the goal is written on the blackboard, so the start and goal are exactly these numbers.
        start = Pose2D(round(float(start_xy[0]), 3), round(float(start_xy[1]), 3), round(float(yaws[0]), 4))
        goal = Pose2D(round(float(goal_xy[0]), 3), round(float(goal_xy[1]), 3), round(float(yaws[1]), 4))
        pairs.append(Pair(len(pairs), start, goal, trial_seed))
    return pairs


class Track:
    """Follows a trial tick by tick: the path the robot drove (true poses), where each plan was made, the localisation.

    ``plans`` holds, for each plan the goal needed, the simulated time and the true and estimated poses then,
    so a replan can be found on the map.
    """

    def __init__(self) -> None:
        self.driven = 0.0
        self.last: Pose2D | None = None
        self.localisation_error = math.nan
        self.localisation_yaw_error = math.nan
        self.plans: list[dict[str, Any]] = []

    def __call__(self, runner: Runner) -> None:
        robot, navigation = runner.resources.robot, runner.resources.navigation
        assert robot is not None and navigation is not None
        truth: Pose2D = robot.base_pose()  # type: ignore[attr-defined]  # the simulated robot's ground truth
        if self.last is not None:
            self.driven += truth.distance_to(self.last)
        self.last = truth
        estimate = navigation.pose()
        self.localisation_error = estimate.distance_to(truth)
        self.localisation_yaw_error = abs(wrap_angle(estimate.yaw - truth.yaw))
        reasons = navigation.plan_reasons()
        for index in range(len(self.plans), navigation.plans()):
            self.plans.append(
                {
                    "t_sim": round(runner.clock.now(), 3),
                    "reason": reasons[index].value if index < len(reasons) else "",
                    "true_pose": str(truth),
                    "estimated_pose": str(estimate),
                }
            )


def run_pair(pair: Pair, budget: float, runs: Path, config: Config | None = None) -> dict[str, Any]:
    """Run one pair's trial and measure it (in a worker process when --workers > 1)."""
    track = Track()
    goal = pair.goal
    spec = TrialSpec(
        str(TREE_FILE),
        config=config if config is not None else Config(),
        seed=pair.seed,
        start=pair.start,
        blackboard=(("goal", f"{goal.x};{goal.y};{goal.yaw}"),),
        time_budget_s=budget,
        out=runs / f"pair-{pair.index:02d}",
        force=True,
    )
    begin = time.perf_counter()
    result = run_trial(spec, on_tick=track)
    wall = time.perf_counter() - begin
    plans = result.blackboard.get("plans")
    plans = plans if isinstance(plans, int) else 0
    succeeded = result.succeeded
    final = track.last if track.last is not None else pair.start
    error = result.run.errors[0] if result.run.errors else {}
    world = result.world or {}
    return {
        "pair": pair.index,
        "seed": pair.seed,
        "start": [pair.start.x, pair.start.y, pair.start.yaw],
        "goal": [goal.x, goal.y, goal.yaw],
        "distance_m": round(pair.distance, 3),
        "status": result.status,
        "plans": plans,
        "plan_reasons": result.blackboard.get("plan_reasons", ""),
        "navigation_success": 1.0 / plans if succeeded and plans > 0 else 0.0,
        "sim_time_s": round(result.run.sim_time, 3),
        "wall_time_s": round(result.run.wall_time, 3),
        "trial_wall_time_s": round(wall, 3),
        "driven_m": round(track.driven, 3),
        "final_position_error_m": round(final.distance_to(goal), 4),
        "final_yaw_error_deg": round(math.degrees(abs(wrap_angle(final.yaw - goal.yaw))), 3),
        "localisation_error_m": round(track.localisation_error, 4),
        "localisation_yaw_error_deg": round(math.degrees(track.localisation_yaw_error), 3),
        "robot_collisions": world.get("robot_collisions"),
        "error_code": error.get("error_code"),
        "error": {key: error[key] for key in ("node", "error_code", "error_msg") if key in error} or None,
        "reason": result.run.reason,
        "plan_events": track.plans,
        "run_folder": str(result.folder),
    }


def totals(rows: list[dict[str, Any]], elapsed: float, workers: int) -> dict[str, Any]:
    """The table's last lines: success rate, mean navigation success, times, real-time factor."""
    sim = [row["sim_time_s"] for row in rows]
    wall = [row["wall_time_s"] for row in rows]
    return {
        "pairs": len(rows),
        "successes": sum(row["status"] == "SUCCESS" for row in rows),
        "success_rate": sum(row["status"] == "SUCCESS" for row in rows) / len(rows),
        "navigation_success_mean": statistics.mean(row["navigation_success"] for row in rows),
        "plans_total": sum(row["plans"] for row in rows),
        "sim_time_median_s": statistics.median(sim),
        "sim_time_max_s": max(sim),
        "wall_time_median_s": statistics.median(wall),
        "wall_time_max_s": max(wall),
        "real_time_factor": sum(sim) / sum(wall),
        "driven_total_m": sum(row["driven_m"] for row in rows),
        "robot_collisions_total": sum(row["robot_collisions"] or 0 for row in rows),
        "elapsed_wall_s": elapsed,
        "workers": workers,
        "target_navigation_success": TARGET_NAVIGATION_SUCCESS,
        "paper_navigation_success": PAPER_NAVIGATION_SUCCESS,
    }


def print_table(rows: list[dict[str, Any]], summary: dict[str, Any]) -> None:
    """One line per pair, then the totals."""
    print(
        f"{'pair':>4} {'start x;y;yaw':>20} {'goal x;y;yaw':>20} {'dist':>5} {'status':>8} {'plans':>5} "
        f"{'nav':>5} {'sim s':>6} {'wall s':>6} {'driven':>6} {'pos err':>7} {'yaw err':>7} {'loc err':>7} "
        f"{'coll':>4} code"
    )
    for row in rows:
        start = "{:.2f};{:.2f};{:.2f}".format(*row["start"])
        goal = "{:.2f};{:.2f};{:.2f}".format(*row["goal"])
        print(
            f"{row['pair']:>4} {start:>20} {goal:>20} {row['distance_m']:>5.1f} {row['status']:>8} "
            f"{row['plans']:>5} {row['navigation_success']:>5.2f} {row['sim_time_s']:>6.1f} "
            f"{row['wall_time_s']:>6.1f} {row['driven_m']:>5.1f}m {row['final_position_error_m']:>6.3f}m "
            f"{row['final_yaw_error_deg']:>5.1f}dg {row['localisation_error_m']:>6.3f}m "
            f"{row['robot_collisions'] if row['robot_collisions'] is not None else '-':>4} {row['error_code'] or ''}"
        )
    print(
        f"\nsuccess {summary['successes']}/{summary['pairs']} ({summary['success_rate']:.1%}); "
        f"navigation success (mean 1/plans) {summary['navigation_success_mean']:.1%} "
        f"(target >= {TARGET_NAVIGATION_SUCCESS:.0%}, paper {PAPER_NAVIGATION_SUCCESS:.1%}); "
        f"plans {summary['plans_total']}; collisions {summary['robot_collisions_total']}"
    )
    print(
        f"simulated time median {summary['sim_time_median_s']:.1f} s, max {summary['sim_time_max_s']:.1f} s; "
        f"wall time median {summary['wall_time_median_s']:.1f} s, max {summary['wall_time_max_s']:.1f} s; "
        f"real-time factor {summary['real_time_factor']:.2f} (simulated / wall, per trial); "
        f"{summary['elapsed_wall_s']:.0f} s elapsed with {summary['workers']} worker(s)"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pairs", type=int, default=20, help="how many start and goal pairs")
    parser.add_argument("--seed", type=int, default=0, help="fixes the pairs and every trial's seed")
    parser.add_argument("--workers", type=int, default=1, help="trials run in parallel processes")
    parser.add_argument("--budget", type=float, default=240.0, help="simulated-time budget per trial (s)")
    parser.add_argument(
        "--margin",
        type=float,
        default=None,
        help="clearance beyond the base's circumscribed radius (m); default: the local costmap's inflation radius "
        "plus one of its cells",
    )
    parser.add_argument(
        "--only",
        type=str,
        default="",
        help="run only these pairs of the drawn set, by index, e.g. 1,2,19 (the same pairs and seeds as a full run)",
    )
    parser.add_argument(
        "--set",
        dest="settings",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="a configuration value for every trial, as autotrans --set (e.g. move_base.replan_on_blocked_path=false)",
    )
    args = parser.parse_args()
    if args.pairs < 1 or args.workers < 1:
        parser.error("--pairs and --workers must be at least 1")
    try:
        config = config_loading.load(overrides=args.settings)
    except InputError as error:
        parser.error(str(error))
    local = config.local_costmap
    margin = local.window_inflation_radius + local.window_resolution if args.margin is None else args.margin
    if not (math.isfinite(margin) and margin >= 0.0):
        parser.error(f"--margin {margin}: give a finite clearance of 0 m or more")
    world = load_world(config.scene.world)
    grid = load_map(MAP_FILE)
    footprint = costmaps.footprint_polygon(config.robot.base_size[0], config.robot.base_size[1])
    costmap = costmaps.global_costmap(grid, config.global_costmap, float(costmaps.inscribed_radius(footprint)))
    radius = base_circumscribed_radius(config) + margin
    # The trial piles objects at the pick point and stands the bin at the drop point: a start or goal on them
    # is no navigation problem (the trial refuses such a start), so the pile (with room for objects that
    # roll off it) and the bin are kept out, by the base's clearance radius more.
    scene = config.scene
    keep_out = (
        (float(world.pick[0]), float(world.pick[1]), radius + scene.pile_radius + PILE_SCATTER_M),
        (float(world.drop[0]), float(world.drop[1]), radius + 0.5 * math.hypot(*scene.bin_size[:2])),
    )
    candidates = free_cells(costmap, world, (world.start[0], world.start[1]), radius, keep_out)
    pairs = draw_pairs(candidates, args.pairs, args.seed)
    if args.only:
        try:
            chosen = {int(index) for index in args.only.split(",")}
        except ValueError:
            parser.error(f"--only {args.only!r}: give pair indices separated by commas, e.g. 1,2,19")
        if not chosen <= set(range(args.pairs)):
            parser.error(f"--only {args.only!r}: indices run from 0 to {args.pairs - 1}")
        pairs = [pair for pair in pairs if pair.index in chosen]
    runs = RUNS / f"seed-{args.seed}"
    print(
        f"{args.pairs} pairs, seed {args.seed}, world {world.name}, map {MAP_FILE.name}: {len(candidates)} free cells "
        f"with room for the base (clearance {radius:.2f} m); budget {args.budget:g} s simulated; run folders in {runs}"
    )
    begin = time.perf_counter()
    if args.workers == 1:
        rows = [run_pair(pair, args.budget, runs, config) for pair in pairs]
    else:
        with concurrent.futures.ProcessPoolExecutor(max_workers=args.workers) as pool:
            futures = [pool.submit(run_pair, pair, args.budget, runs, config) for pair in pairs]
            rows = [future.result() for future in futures]
    summary = totals(rows, time.perf_counter() - begin, args.workers)
    print_table(rows, summary)
    # A subset is not the benchmark's figure: it goes to its own file, leaving a full run's alone.
    report.write(
        "bench_navigation_subset" if args.only else "bench_navigation",
        {
            "seed": args.seed,
            "map": str(MAP_FILE),
            "world": world.name,
            "budget_s": args.budget,
            "distance_range_m": [MIN_DISTANCE_M, MAX_DISTANCE_M],
            "clearance_m": radius,
            "candidate_cells": len(candidates),
            "disturbance_profile": config.disturbances.profile,
            "settings": args.settings,
            "totals": summary,
            "pairs": rows,
        },
    )


if __name__ == "__main__":
    main()
