"""The main job: wall time and simulated time of ``autotrans run collect_all``, per stage.

Each run is the command line's main job (``autotrans run collect_all`` as a subprocess, so start-up, the
world's construction and the writing of the run folder count), with the default world, object set and pick
and drop points, one seed per run. Per run: the exit status, what ended it, wall time (the process) and
simulated time, the task's outcome (objects in the bin of the set), grasp attempts and successes, the plans
per goal, and per stage (pick, drop) and part (register, calculate, execute, navigate, as the paper's
Table II groups them) the simulated seconds from metrics.json; the real-time factor (simulated / wall); and
the CPU seconds the process used (user + system), which on a shared machine says more than the wall time
(the wall time of a run beside other busy processes is its CPU time stretched by their share of the cores).
Target on 2 cores: <= 90 s wall per run.

With --profile each run goes under cProfile (``python -m cProfile``; the profiler itself adds some 20 %) and the
table is followed by where the run's time went, as a tree: the world's stepping (the physics engine, the wind,
the robot's controllers), the navigation stack (the lidar, the cameras' scans, the local planner), the tree's
ticks (the cameras' clouds for registration, grasping, motion planning) and the rest; seconds of the profiled
process, so shares say more than the seconds on a shared machine.

Run: python benchmarks/bench_collect.py [--seeds 0] [--objects SET] [--tree collect_all] [--budget S]
    [--set KEY=VALUE] [--label NAME] [--profile]
Prints a table and writes benchmarks/results/bench_collect.json (bench_collect_NAME.json with --label); run
folders go to
benchmarks/results/collect_runs/<tree>-seed-<seed>.
"""

from __future__ import annotations

import argparse
import json
import pstats
import resource
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import report  # benchmarks/report.py, beside this script

RUNS = report.RESULTS / "collect_runs"
TARGET_WALL_S = 90.0
PARTS = ("register", "calculate", "execute", "navigate")
# Where a profiled run's time went: (depth, label, function, caller). A function is named by the end of its file's
# path and its name as pstats keys them (a built-in by "~" and its name); its time is the time with everything it
# called, counting only the calls from ``caller`` when one is given.
Function = tuple[str, str]
BREAKDOWN: tuple[tuple[int, str, Function, Function | None], ...] = (
    (0, "building the world (pile settling)", ("autotrans/sim/session.py", "open_session"), None),
    (0, "world stepping", ("autotrans/sim/world.py", "physics_step"), None),
    (
        1,
        "physics engine (stepSimulation)",
        ("~", "<built-in method pybullet.stepSimulation>"),
        ("autotrans/sim/world.py", "physics_step"),
    ),
    (1, "wind", ("autotrans/sim/disturbances.py", "__call__"), None),
    (1, "robot controllers", ("autotrans/sim/simulated_robot.py", "_physics_step"), None),
    (0, "navigation stack", ("autotrans/skills/navigation/navigation_stack.py", "update"), None),
    (1, "lidar scans", ("autotrans/sim/sensors.py", "scan"), None),
    (1, "camera scans", ("autotrans/skills/navigation/navigation_stack.py", "_observe_cameras"), None),
    (1, "local planner", ("autotrans/skills/navigation/local_planner.py", "compute_velocity"), None),
    (0, "tree ticks", ("autotrans/engine/runner.py", "tick_tree"), None),
    (0, "camera renders, all", ("autotrans/sim/sensors.py", "render"), None),
)


def run_once(
    tree: str, seed: int, objects: str | None, budget: float | None, sets: list[str], profile: bool = False
) -> dict[str, Any]:
    """One ``autotrans run`` of ``tree`` with ``seed``; its metrics.json and how long the process took.

    With ``profile`` the process runs under cProfile and the row holds the time ``breakdown`` (see BREAKDOWN).
    """
    folder = RUNS / f"{tree}-{objects or 'default'}-seed-{seed}{'-overrides' if sets else ''}"
    profile_file = folder.with_name(folder.name + ".prof")
    command = [sys.executable]
    if profile:
        folder.parent.mkdir(parents=True, exist_ok=True)
        command += ["-m", "cProfile", "-o", str(profile_file)]
    command += ["-m", "autotrans", "run", tree, "--seed", str(seed), "--out", str(folder), "--force"]
    command += ["--quiet"]
    if objects is not None:
        command += ["--objects", objects]
    if budget is not None:
        command += ["--budget", str(budget)]
    for item in sets:
        command += ["--set", item]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    started = time.perf_counter()
    finished = subprocess.run(command, capture_output=True, text=True, check=False)
    wall = time.perf_counter() - started
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    if finished.returncode == 2:
        raise SystemExit(f"autotrans refused the run: {finished.stderr.strip()}")
    metrics = json.loads((folder / "metrics.json").read_text(encoding="utf-8"))
    ended = next((line for line in finished.stdout.splitlines() if line.startswith("what ended the run:")), "")
    row = {
        "seed": seed,
        "exit_status": finished.returncode,
        "ended_by": ended.removeprefix("what ended the run: "),
        "process_wall_s": round(wall, 2),
        "process_cpu_s": round(cpu, 2),
        "metrics": metrics,
        "folder": str(folder),
    }
    if profile:
        row["breakdown_s"] = breakdown(profile_file)
        row["profile"] = str(profile_file)
    return row


def breakdown(profile_file: Path) -> dict[str, float]:
    """Seconds of the profiled run per line of BREAKDOWN, and the whole run's (``total``)."""
    stats = pstats.Stats(str(profile_file))
    table = stats.stats  # type: ignore[attr-defined]  # pstats keeps its table in an attribute typeshed omits
    seconds = {"total": round(float(stats.total_tt), 2)}  # type: ignore[attr-defined]

    def named(key: tuple[str, int, str], function: Function) -> bool:
        return key[0].endswith(function[0]) and key[2] == function[1]

    for _, label, function, caller in BREAKDOWN:
        found = 0.0
        for key, (_calls, _primitive, _own, cumulative, callers) in table.items():
            if not named(key, function):
                continue
            if caller is None:
                found += cumulative
            else:
                found += sum(timing[3] for by, timing in callers.items() if named(by, caller))
        seconds[label] = round(found, 2)
    return seconds


def print_breakdown(rows: list[dict[str, Any]]) -> None:
    """The profiled runs' time per part, indented under the part holding it, with its share of the run."""
    for row in rows:
        if "breakdown_s" not in row:
            continue
        seconds = row["breakdown_s"]
        total = seconds["total"] or 1.0
        print(f"\nseed {row['seed']}: where the profiled {seconds['total']:.1f} s went")
        for depth, label, *_ in BREAKDOWN:
            share = 100 * seconds[label] / total
            print(f"  {'  ' * depth}{label:<{36 - 2 * depth}}{seconds[label]:>9.1f} s {share:>5.1f} %")


def print_table(rows: list[dict[str, Any]]) -> None:
    """One line per run, then the stage times of each."""
    print(
        f"{'seed':>4} {'exit':>4} {'wall s':>8} {'cpu s':>8} {'sim s':>8} {'RTF':>5} {'in bin':>7} {'attempts':>9} "
        f"{'plans':>6}  ended by"
    )
    for row in rows:
        metrics = row["metrics"]
        task, grasping, navigation = metrics["task"], metrics["grasping"], metrics["navigation"]
        attempts = grasping["pick"]["attempts"] + grasping["drop"]["attempts"]
        successes = grasping["pick"]["successes"] + grasping["drop"]["successes"]
        plans = "/".join(str(goal["plans"]) for goal in navigation["goals"]) or "-"
        rtf = metrics["sim_time_s"] / row["process_wall_s"] if row["process_wall_s"] else 0.0
        print(
            f"{row['seed']:>4} {row['exit_status']:>4} {row['process_wall_s']:>8.1f} {row['process_cpu_s']:>8.1f} "
            f"{metrics['sim_time_s']:>8.1f} "
            f"{rtf:>5.2f} {task['in_bin']:>3}/{task['objects_total']:<3} {successes:>4}/{attempts:<4} {plans:>6}  "
            f"{row['ended_by'][:90]}"
        )
    print(f"\nsimulated seconds per stage and part (sum, count); target <= {TARGET_WALL_S:g} s wall per run")
    for row in rows:
        for stage, parts in row["metrics"]["stage_times_s"].items():
            cells = "  ".join(f"{part} {sum(parts[part]):7.1f} ({len(parts[part])})" for part in PARTS)
            print(f"seed {row['seed']:>3} {stage:>4}: {cells}")


def main() -> None:
    """Run the main job per seed, print the table and write the JSON."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", default="0", help="comma-separated seeds (default 0)")
    parser.add_argument("--tree", default="collect_all", help="the task tree (default collect_all)")
    parser.add_argument("--objects", help="the object set (default: the config's)")
    parser.add_argument("--budget", type=float, help="simulated-time budget (default: run.time_budget_s)")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="config override")
    parser.add_argument("--label", help="write bench_collect_LABEL.json (a run with overrides beside the default one)")
    parser.add_argument("--profile", action="store_true", help="run under cProfile and say where the time went")
    args = parser.parse_args()
    seeds = [int(seed) for seed in args.seeds.split(",")]
    rows = [run_once(args.tree, seed, args.objects, args.budget, args.set, args.profile) for seed in seeds]
    print_table(rows)
    print_breakdown(rows)
    report.write(
        f"bench_collect_{args.label}" if args.label else "bench_collect",
        {
            "tree": args.tree,
            "objects": args.objects,
            "overrides": args.set,
            "seeds": seeds,
            "target_wall_s": TARGET_WALL_S,
            "runs": rows,
        },
    )


if __name__ == "__main__":
    main()
