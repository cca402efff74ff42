"""Start-up time of the command line: the median wall time of whole processes, beside `python -c pass`.

Run: python benchmarks/bench_startup.py [--runs N]
Prints a table and writes benchmarks/results/bench_startup.json.
Targets on 2 cores: `--version` <= 0.15 s, `list` <= 0.3 s (both include the interpreter's own start-up).
"""

from __future__ import annotations

import argparse
import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path

import report  # benchmarks/report.py, beside this script

TARGETS_S = {"python -m autotrans --version": 0.15, "autotrans list": 0.3}


def script() -> list[str]:
    """The installed `autotrans` command of this interpreter's environment, else `python -m autotrans`."""
    beside = Path(sys.executable).with_name("autotrans")
    found = str(beside) if beside.is_file() else shutil.which("autotrans")
    return [found] if found else [sys.executable, "-m", "autotrans"]


def timed(command: list[str], runs: int) -> list[float]:
    """Wall times of ``runs`` runs of ``command`` (after one unmeasured run that warms the file cache)."""
    subprocess.run(command, capture_output=True, check=True)
    times = []
    for _ in range(runs):
        start = time.perf_counter()
        subprocess.run(command, capture_output=True, check=True)
        times.append(time.perf_counter() - start)
    return times


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=15, help="runs of each command (default 15)")
    args = parser.parse_args()
    commands = {
        "python -c pass": [sys.executable, "-c", "pass"],
        "python -m autotrans --version": [sys.executable, "-m", "autotrans", "--version"],
        "autotrans list": [*script(), "list"],
        "autotrans --help": [*script(), "--help"],
    }
    rows = []
    for name, command in commands.items():
        times = timed(command, args.runs)
        rows.append(
            {
                "command": name,
                "argv": command,
                "median_s": statistics.median(times),
                "min_s": min(times),
                "max_s": max(times),
                "target_s": TARGETS_S.get(name),
            }
        )
    baseline = rows[0]["median_s"]
    print(f"{'command':<32} {'median s':>9} {'min s':>7} {'max s':>7} {'- python':>9} {'target':>7}")
    for row in rows:
        target = f"{row['target_s']:.2f}" if row["target_s"] else ""
        print(
            f"{row['command']:<32} {row['median_s']:9.3f} {row['min_s']:7.3f} {row['max_s']:7.3f} "
            f"{row['median_s'] - baseline:9.3f} {target:>7}"
        )
    report.write("bench_startup", {"runs": args.runs, "results": rows})


if __name__ == "__main__":
    main()
