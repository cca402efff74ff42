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

Run: python benchmarks/bench_collect.py [--seeds 0] [--objects SET] [--tree collect_all] [--budget S]
    [--set KEY=VALUE] [--label NAME]
Prints a table and writes benchmarks/results/bench_collect.json (bench_collect_NAME.json with --label); run
folders go to
benchmarks/results/collect_runs/<tree>-seed-<seed>.
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import time
from typing import Any

import report  # benchmarks/report.py, beside this script

RUNS = report.RESULTS / "collect_runs"
TARGET_WALL_S = 90.0
PARTS = ("register", "calculate", "execute", "navigate")


def run_once(tree: str, seed: int, objects: str | None, budget: float | None, sets: list[str]) -> dict[str, Any]:
    """One ``autotrans run`` of ``tree`` with ``seed``; its metrics.json and how long the process took."""
    folder = RUNS / f"{tree}-{objects or 'default'}-seed-{seed}{'-overrides' if sets else ''}"
    command = [sys.executable, "-m", "autotrans", "run", tree, "--seed", str(seed), "--out", str(folder), "--force"]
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
    return {
        "seed": seed,
        "exit_status": finished.returncode,
        "ended_by": ended.removeprefix("what ended the run: "),
        "process_wall_s": round(wall, 2),
        "process_cpu_s": round(cpu, 2),
        "metrics": metrics,
        "folder": str(folder),
    }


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
    args = parser.parse_args()
    seeds = [int(seed) for seed in args.seeds.split(",")]
    rows = [run_once(args.tree, seed, args.objects, args.budget, args.set) for seed in seeds]
    print_table(rows)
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
