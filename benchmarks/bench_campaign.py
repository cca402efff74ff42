"""Campaign throughput: trials per hour with 1 and 2 local worker processes and with a local Ray (when installed).

The same campaign (sets, trials per set, seed) runs once per backend row into a fresh folder; each row's
wall time runs from the call to the last record (planning the places, spawning workers or starting Ray
included; the report left out). Every row must give the same records apart from wall-clock fields — the
last column says whether it did.

--tree picks what each trial runs: a cheap tree for every set (default ``timing_demo``, which still builds
the world at the trial's places, so the row measures the campaign's own overhead: places, processes,
world construction), or ``paper`` for the configured trees per set (``experiment.tree_<set>``:
CollectOneByOne for the bags, CollectAll for the rest), the real campaign.

Run: python benchmarks/bench_campaign.py [--tree timing_demo|paper|NAME] [--sets garbage,fruits] [--trials 3]
     [--seed 0] [--profile realistic] [--no-ray]
Prints a table and writes benchmarks/results/bench_campaign.json.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import report  # benchmarks/report.py, beside this script

from autotrans import config_loading
from autotrans.errors import InputError
from autotrans.experiments.backends import ray_available
from autotrans.experiments.campaign import PAPER_SETS, RESULTS_FILE, CampaignSpec, read_results, run_campaign


def comparable(records: list[dict[str, Any]]) -> list[dict[str, Any]]:
    out = []
    for record in sorted(records, key=lambda r: r["trial"]):
        record = {key: value for key, value in record.items() if key != "wall_time_s"}
        if isinstance(record.get("metrics"), dict):
            record["metrics"] = {key: value for key, value in record["metrics"].items() if key != "wall_time_s"}
        out.append(record)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tree", default="timing_demo", help="timing_demo (default), paper, or a tree name/file")
    parser.add_argument("--sets", default="garbage,fruits", help="object sets, comma-separated")
    parser.add_argument("--trials", type=int, default=3, help="trials per set")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--profile", choices=("ideal", "realistic"), default="realistic")
    parser.add_argument("--no-ray", action="store_true", help="leave the Ray row out")
    args = parser.parse_args()

    overrides = [f"disturbances.profile={args.profile}"]
    if args.tree != "paper":
        overrides += [f"experiment.tree_{name}={args.tree}" for name in PAPER_SETS]
    config = config_loading.load(None, overrides)
    sets = tuple(name.strip() for name in args.sets.split(","))
    rows: list[tuple[str, str, int | None]] = [("local, 1 worker", "local", 1), ("local, 2 workers", "local", 2)]
    if ray_available() and not args.no_ray:
        rows.append(("local Ray, 2 CPUs", "ray", 2))
    skipped = [] if ray_available() else ["local Ray (pip install -e '.[ray]')"]

    results: dict[str, Any] = {
        "tree": args.tree,
        "sets": list(sets),
        "trials_per_set": args.trials,
        "seed": args.seed,
        "profile": args.profile,
        "rows": [],
    }
    reference: list[dict[str, Any]] | None = None
    print(f"tree {args.tree}, sets {','.join(sets)}, {args.trials} trials per set, seed {args.seed}, {args.profile}")
    print(f"{'backend':22s} {'trials':>6s} {'wall s':>8s} {'s/trial':>8s} {'trials/h':>9s} {'statuses':28s} same")
    with tempfile.TemporaryDirectory(prefix="bench_campaign-") as scratch:
        for label, backend, workers in rows:
            spec = CampaignSpec(
                Path(scratch) / backend / str(workers),
                config,
                sets=sets,
                trials=args.trials,
                seed=args.seed,
                workers=workers,
                backend=backend,
                progress=False,
            )
            started = time.monotonic()
            try:
                summary = run_campaign(spec, report=False)
            except InputError as error:
                print(f"{label}: refused: {'; '.join(error.problems)}", file=sys.stderr)
                sys.exit(2)
            wall = time.monotonic() - started
            records = comparable(read_results(spec.out / RESULTS_FILE))
            same = reference is None or records == reference
            reference = reference if reference is not None else records
            statuses = ", ".join(f"{count} {status}" for status, count in sorted(summary.statuses.items()))
            per_hour = 3600.0 * summary.ran / wall
            print(
                f"{label:22s} {summary.ran:6d} {wall:8.1f} {wall / summary.ran:8.2f} {per_hour:9.0f} "
                f"{statuses:28s} {'yes' if same else 'NO'}"
            )
            trial_walls = [r["wall_time_s"] for r in read_results(spec.out / RESULTS_FILE) if r.get("wall_time_s")]
            results["rows"].append(
                {
                    "backend": label,
                    "workers": workers,
                    "trials": summary.ran,
                    "wall_s": round(wall, 2),
                    "trials_per_hour": round(per_hour, 1),
                    "mean_trial_wall_s": round(sum(trial_walls) / len(trial_walls), 2) if trial_walls else None,
                    "statuses": summary.statuses,
                    "same_results_as_first_row": same,
                }
            )
    if skipped:
        print(f"not installed, rows left out: {', '.join(skipped)}")
    report.write("bench_campaign", results)


if __name__ == "__main__":
    main()
