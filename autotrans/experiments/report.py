"""A campaign's report: the paper's Table I and Table II with its figures beside ours, failures by cause, plots.

Read from a campaign folder's ``results.jsonl`` (one record per trial, with the trial's ``metrics.json``
content; :mod:`autotrans.experiments.campaign`), written into its ``report/`` folder:

- ``table1.md`` / ``table1.csv``: per object set the trials, P-Nav and D-Nav (goals reached / plans, the
  paper's navigation success of a goal being 1 / plans), P-Grasp and D-Grasp (successful grasps /
  attempts), Task (trials whose every object reached the bin); the paper's row under ours; and the
  overall grasping, navigation and task success. A trial without metrics (crashed, over its wall-clock
  budget) counts as a failed task and adds nothing to the other cells; the column "no metrics" says how
  many there were.
- ``table2.md`` / ``table2.csv``: mean +- standard deviation of each stage's simulated time at the pick and
  the drop point (register cloud, calculate grasp, execute grasp, navigate to point), ours and the paper's,
  and the time to move one object.
- ``failures.md`` / ``failures.csv``: the failures by cause per set, in the words of the paper's section V
  (REFERENCE.md, "The paper": failure causes): the grasp attempts' classes, replanning and unreached goals,
  objects left behind or lost, the leaves' error codes and the trials that ended badly.
- ``success.png`` (success per set, ours and the paper's), ``stage_times.png`` (time per stage) and
  ``places.png`` (the pick and drop points of every trial on the world, per set, like the paper's Fig. 9),
  drawn with matplotlib's Agg backend.
- ``report.md``: all the tables, and the pictures linked.

The paper's overall figures aggregate differently by metric: its task success is pooled (18 of 21 trials,
85.7 %), its grasping success is the mean of the eight grasp cells' rates (80.8 %), and its navigation
success is a mean of 1 / plans over goals. Ours follow the same rules: task pooled, grasping the mean of
our grasp cells' rates, navigation the mean over goals of (reached / plans).
"""

from __future__ import annotations

import csv
import io
import json
import math
import statistics
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from autotrans.errors import InputError
from autotrans.files import write_atomic

# --------------------------------------------------------------------------------------------------
# The paper's figures (Zapata-Impata, Shah, Singh, Platt, "AutOTranS: an Autonomous Open World
# Transportation System", Tables I and II and section V; as REFERENCE.md, "The paper", transcribes them)
# --------------------------------------------------------------------------------------------------

#: Table I: per set the task type, trials, and (successes, attempts) of P-Nav, P-Grasp, D-Nav, D-Grasp, Task.
PAPER_TABLE_I: dict[str, dict[str, Any]] = {
    "bags": {"task": "one by one", "trials": 5, "cells": ((20, 23), (15, 19), (15, 15), (15, 15), (5, 5))},
    "garbage": {"task": "all", "trials": 6, "cells": ((6, 6), (50, 56), (6, 8), (50, 60), (5, 6))},
    "tools": {"task": "all", "trials": 5, "cells": ((5, 5), (17, 28), (5, 5), (18, 27), (3, 5))},
    "fruits": {"task": "all", "trials": 5, "cells": ((5, 5), (30, 33), (5, 5), (30, 39), (5, 5))},
}
#: Table I's overall figures (fractions).
PAPER_OVERALL = {"grasping": 0.808, "navigation": 0.961, "task": 0.857}
#: Table II: (mean, sd) in seconds by (stage, place).
PAPER_TABLE_II: dict[tuple[str, str], tuple[float, float]] = {
    ("register", "pick"): (3.78, 0.21),
    ("register", "drop"): (33.20, 9.00),
    ("calculate", "pick"): (10.14, 5.41),
    ("calculate", "drop"): (17.72, 8.05),
    ("execute", "pick"): (48.12, 7.09),
    ("execute", "drop"): (50.86, 13.72),
    ("navigate", "pick"): (98.18, 25.73),
    ("navigate", "drop"): (137.86, 39.49),
}
#: Section V: moving one object between the points took 118 s on average.
PAPER_SECONDS_PER_OBJECT = 118.0

#: Table I's columns, as the paper names them: (name, metrics section, place).
COLUMNS = (
    ("P-Nav", "navigation", "pick"),
    ("P-Grasp", "grasping", "pick"),
    ("D-Nav", "navigation", "drop"),
    ("D-Grasp", "grasping", "drop"),
)
#: Table II's rows: (metrics key, the paper's name).
STAGES = (
    ("register", "Register cloud"),
    ("calculate", "Calculate grasp"),
    ("execute", "Execute grasp"),
    ("navigate", "Navigate to point"),
)
PLACES = ("pick", "drop")

#: Grasp attempt classes (autotrans.skills.manipulation.attempts) in the words of the paper's section V.
ATTEMPT_CAUSES = {
    "no_grip": "no grip / poor grip",
    "slip_while_lifting": "slip while lifting",
    "object_moved_before_grasp": "wind moved the object during registration",
    "no_trajectory": "no collision-free trajectory to the best grasp",
    "dropped_outside_container": "object fell outside the basket or bin",
    "two_objects": "two touching objects grasped at once",
}
#: Trial statuses other than SUCCESS, as causes.
STATUS_CAUSES = {
    "FAILURE": "trial: the tree failed",
    "BUDGET": "trial: over the simulated-time budget",
    "ERROR": "trial: a node broke a BT.CPP rule or raised an exception",
    "INTERRUPTED": "trial: interrupted",
    "CRASHED": "trial: crashed (no metrics)",
    "OVER_BUDGET": "trial: over the wall-clock budget (no metrics)",
}


@dataclass(frozen=True)
class Ratio:
    """Successes out of attempts; ``rate`` is None without attempts."""

    successes: int
    attempts: int

    @property
    def rate(self) -> float | None:
        return self.successes / self.attempts if self.attempts else None

    def cell(self) -> str:
        """``20/23 (87%)``, or ``-`` without attempts."""
        if not self.attempts:
            return "-"
        return f"{self.successes}/{self.attempts} ({100.0 * self.successes / self.attempts:.0f}%)"


def _percent(value: float | None) -> str:
    return "-" if value is None else f"{100.0 * value:.1f}%"


def read_campaign(folder: Path) -> list[dict[str, Any]]:
    """The trial records of a campaign folder, one per trial (sorted by trial id).

    Raises:
        InputError: when the folder holds no ``results.jsonl``.
    """
    from autotrans.experiments.campaign import RESULTS_FILE, read_results

    path = folder / RESULTS_FILE
    if not path.is_file():
        raise InputError(f"{folder}: no {RESULTS_FILE}; run `autotrans experiment --out {folder}` first")
    latest = {record["trial"]: record for record in read_results(path)}
    return [latest[key] for key in sorted(latest)]


def _sets(records: Sequence[dict[str, Any]]) -> list[str]:
    """The sets in the paper's order, then any other."""
    present = {str(record["set"]) for record in records}
    return [name for name in PAPER_TABLE_I if name in present] + sorted(present - set(PAPER_TABLE_I))


def _metrics(record: dict[str, Any]) -> dict[str, Any] | None:
    metrics = record.get("metrics")
    return metrics if isinstance(metrics, dict) else None


def _section(metrics: dict[str, Any], kind: str, place: str) -> Ratio:
    data = metrics.get(kind, {}).get(place, {})
    if kind == "navigation":
        return Ratio(int(data.get("reached", 0)), int(data.get("plans", 0)))
    return Ratio(int(data.get("successes", 0)), int(data.get("attempts", 0)))


def task_succeeded(record: dict[str, Any]) -> bool:
    """Whether the trial's task succeeded (a trial without metrics did not)."""
    metrics = _metrics(record)
    return bool(metrics and metrics.get("task", {}).get("success"))


@dataclass(frozen=True)
class SetRow:
    """Table I's row of one set."""

    name: str
    trees: tuple[str, ...]
    trials: int
    without_metrics: int
    cells: tuple[Ratio, ...]
    task: Ratio


def set_row(name: str, records: Sequence[dict[str, Any]]) -> SetRow:
    """Table I's row for the records of one set."""
    cells = []
    for _, kind, place in COLUMNS:
        ratios = [_section(metrics, kind, place) for record in records if (metrics := _metrics(record))]
        cells.append(Ratio(sum(r.successes for r in ratios), sum(r.attempts for r in ratios)))
    return SetRow(
        name,
        tuple(sorted({str(record.get("tree", "")) for record in records})),
        len(records),
        sum(1 for record in records if _metrics(record) is None),
        tuple(cells),
        Ratio(sum(1 for record in records if task_succeeded(record)), len(records)),
    )


def navigation_success(records: Sequence[dict[str, Any]]) -> float | None:
    """The mean over every navigation goal of reached / plans (the paper: 1 / plans a goal); None without goals."""
    scores = []
    for record in records:
        metrics = _metrics(record)
        if metrics is None:
            continue
        for goal in metrics.get("navigation", {}).get("goals", []):
            plans = int(goal.get("plans", 0))
            scores.append(1.0 / plans if goal.get("reached") and plans > 0 else 0.0)
    return statistics.fmean(scores) if scores else None


def overall(rows: Sequence[SetRow], records: Sequence[dict[str, Any]]) -> dict[str, float | None]:
    """Overall grasping (mean of the grasp cells' rates), navigation (mean over goals) and task (pooled) success."""
    grasp_rates = [
        rate
        for row in rows
        for (name, _, _), cell in zip(COLUMNS, row.cells, strict=True)
        if "Grasp" in name and (rate := cell.rate) is not None
    ]
    trials = sum(row.trials for row in rows)
    return {
        "grasping": statistics.fmean(grasp_rates) if grasp_rates else None,
        "navigation": navigation_success(records),
        "task": sum(row.task.successes for row in rows) / trials if trials else None,
    }


def _paper_ratio(pair: tuple[int, int]) -> Ratio:
    return Ratio(*pair)


def table_one(records: Sequence[dict[str, Any]]) -> tuple[list[str], list[list[str]]]:
    """Table I's header and rows (ours, then the paper's, per set; then the overall figures)."""
    header = ["set", "source", "trials", "no metrics", *(name for name, _, _ in COLUMNS), "Task"]
    rows: list[list[str]] = []
    by_set = {name: [r for r in records if r["set"] == name] for name in _sets(records)}
    set_rows = [set_row(name, chosen) for name, chosen in by_set.items()]
    for row in set_rows:
        rows.append(
            [
                f"{row.name} ({', '.join(row.trees)})",
                "ours",
                str(row.trials),
                str(row.without_metrics),
                *(cell.cell() for cell in row.cells),
                row.task.cell(),
            ]
        )
        paper = PAPER_TABLE_I.get(row.name)
        if paper is not None:
            cells = [_paper_ratio(pair) for pair in paper["cells"]]
            rows.append(
                [f"{row.name} ({paper['task']})", "paper", str(paper["trials"]), "", *(c.cell() for c in cells)]
            )
    ours = overall(set_rows, records)
    for key in ("grasping", "navigation", "task"):
        rows.append([f"overall {key}", "ours", "", "", _percent(ours[key]), "", "", "", ""])
        rows.append([f"overall {key}", "paper", "", "", _percent(PAPER_OVERALL[key]), "", "", "", ""])
    return header, rows


def stage_samples(
    records: Sequence[dict[str, Any]], stage: str, place: str, field: str = "stage_times_s"
) -> list[float]:
    """Every time of one stage at one place, over the trials with metrics.

    Args:
        records: the campaign's records.
        stage: register, calculate, execute or navigate.
        place: pick or drop.
        field: ``stage_times_s`` (simulated seconds) or ``stage_compute_s`` (wall seconds of computation).
    """
    samples: list[float] = []
    for record in records:
        metrics = _metrics(record)
        if metrics is not None:
            samples.extend(float(t) for t in metrics.get(field, {}).get(place, {}).get(stage, []))
    return samples


def mean_sd(samples: Sequence[float]) -> tuple[float, float] | None:
    """Mean and sample standard deviation (0 for one sample); None without samples."""
    if not samples:
        return None
    return statistics.fmean(samples), statistics.stdev(samples) if len(samples) > 1 else 0.0


def _mean_sd_cell(value: tuple[float, float] | None, count: int | None = None) -> str:
    if value is None:
        return "-"
    text = f"{value[0]:.2f} +- {value[1]:.2f} s"
    return text if count is None else f"{text} (n={count})"


def seconds_per_object(records: Sequence[dict[str, Any]]) -> float | None:
    """The mean over trials that moved objects of simulated time / objects in the bin; None when none did."""
    values = []
    for record in records:
        metrics = _metrics(record)
        moved = int(metrics.get("task", {}).get("in_bin", 0)) if metrics else 0
        if metrics is not None and moved > 0:
            values.append(float(metrics.get("sim_time_s", 0.0)) / moved)
    return statistics.fmean(values) if values else None


def table_two(records: Sequence[dict[str, Any]]) -> tuple[list[str], list[list[str]]]:
    """Table II's header and rows: each stage at the pick and the drop point, ours and the paper's."""
    header = [
        "stage",
        "pick (ours, simulated)",
        "pick (ours, computing)",
        "pick (paper)",
        "drop (ours, simulated)",
        "drop (ours, computing)",
        "drop (paper)",
    ]
    rows = []
    for stage, title in STAGES:
        row = [title]
        for place in PLACES:
            simulated = stage_samples(records, stage, place)
            computing = stage_samples(records, stage, place, "stage_compute_s")
            row += [
                _mean_sd_cell(mean_sd(simulated), len(simulated)),
                _mean_sd_cell(mean_sd(computing), len(computing)),
                _mean_sd_cell(PAPER_TABLE_II[(stage, place)]),
            ]
        rows.append(row)
    ours = seconds_per_object(records)
    per_object = "-" if ours is None else f"{ours:.1f} s"
    rows.append(["Moving one object (mean)", per_object, "", f"{PAPER_SECONDS_PER_OBJECT:.0f} s", "", "", ""])
    return header, rows


def failure_counts(record: dict[str, Any]) -> Counter[str]:
    """One trial's failures by cause (the paper's words where it has them)."""
    counts: Counter[str] = Counter()
    status = str(record.get("status"))
    if status in STATUS_CAUSES:
        counts[STATUS_CAUSES[status]] += 1
    for error in record.get("errors") or []:
        counts[f"error code: {error.get('error_name', error.get('error_code'))}"] += 1
    metrics = _metrics(record)
    if metrics is None:
        return counts
    for name, count in metrics.get("grasping", {}).get("classes", {}).items():
        if name != "success" and count:
            counts[f"grasp: {ATTEMPT_CAUSES.get(name, name)}"] += int(count)
    for place in PLACES:
        data = metrics.get("navigation", {}).get(place, {})
        goals, reached, plans = (int(data.get(key, 0)) for key in ("goals", "reached", "plans"))
        if plans > goals:
            counts[f"navigation needed a new plan ({place} point)"] += plans - goals
        if goals > reached:
            counts[f"navigation goal not reached ({place} point)"] += goals - reached
    task = metrics.get("task", {})
    for key, cause in (
        ("left_at_pick", "objects left (undetected) at the pick point"),
        ("in_basket", "objects left in the basket"),
        ("elsewhere", "objects ended elsewhere (fell out of the bin or basket)"),
    ):
        if task.get(key):
            counts[cause] += int(task[key])
    return counts


def failure_table(records: Sequence[dict[str, Any]]) -> tuple[list[str], list[list[str]]]:
    """The failure breakdown: one row per cause, one column per set, and the total."""
    names = _sets(records)
    per_set = {name: Counter[str]() for name in names}
    for record in records:
        per_set[str(record["set"])].update(failure_counts(record))
    causes = sorted(set().union(*per_set.values())) if per_set else []
    rows = [
        [cause, *(str(per_set[name][cause]) for name in names), str(sum(per_set[n][cause] for n in names))]
        for cause in causes
    ]
    return ["cause", *names, "total"], rows


def markdown(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    """A markdown table."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return "\n".join(lines) + "\n"


def csv_text(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    """The table as CSV."""
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(header)
    writer.writerows(rows)
    return buffer.getvalue()


# --------------------------------------------------------------------------------------------------
# Plots
# --------------------------------------------------------------------------------------------------


def _figure(width: float, height: float) -> tuple[Any, Any]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt, plt.figure(figsize=(width, height))


def plot_success(records: Sequence[dict[str, Any]], path: Path) -> Path:
    """Navigation, grasping and task success per set, ours beside the paper's."""
    names = _sets(records)
    plt, figure = _figure(11.0, 3.6)
    rows = {name: set_row(name, [r for r in records if r["set"] == name]) for name in names}
    panels = (
        ("Navigation (goals reached / plans)", (0, 2)),
        ("Grasping (successes / attempts)", (1, 3)),
        ("Task (trials)", None),
    )
    for index, (title, cells) in enumerate(panels):
        axis = figure.add_subplot(1, 3, index + 1)
        ours, paper = [], []
        for name in names:
            row = rows[name]
            mine = [row.cells[i] for i in cells] if cells else [row.task]
            ours.append(_pooled_rate(mine))
            known = PAPER_TABLE_I.get(name)
            theirs = [_paper_ratio(known["cells"][i]) for i in cells] if known and cells else []
            if known and not cells:
                theirs = [_paper_ratio(known["cells"][4])]
            paper.append(_pooled_rate(theirs))
        positions = range(len(names))
        axis.bar([p - 0.2 for p in positions], [100 * (v or 0.0) for v in ours], 0.4, label="ours")
        axis.bar([p + 0.2 for p in positions], [100 * (v or 0.0) for v in paper], 0.4, label="paper")
        for position, value in zip(positions, ours, strict=True):
            if value is None:  # no attempts at all: say so rather than draw a bar of 0
                axis.text(position - 0.2, 2.0, "no data", rotation=90, ha="center", va="bottom", fontsize=8)
        axis.set_xticks(list(positions), names)
        axis.set_ylim(0, 105)
        axis.set_ylabel("success (%)")
        axis.set_title(title, fontsize=10)
        if index == 0:
            axis.legend(loc="lower left")
    figure.tight_layout()
    return _save(plt, figure, path)


def _pooled_rate(ratios: Sequence[Ratio]) -> float | None:
    attempts = sum(r.attempts for r in ratios)
    return sum(r.successes for r in ratios) / attempts if attempts else None


def plot_stage_times(records: Sequence[dict[str, Any]], path: Path) -> Path:
    """Mean +- sd simulated time per stage at the pick and the drop point, ours beside the paper's."""
    plt, figure = _figure(10.0, 3.8)
    for index, place in enumerate(PLACES):
        axis = figure.add_subplot(1, 2, index + 1)
        ours = [mean_sd(stage_samples(records, stage, place)) or (0.0, 0.0) for stage, _ in STAGES]
        paper = [PAPER_TABLE_II[(stage, place)] for stage, _ in STAGES]
        positions = range(len(STAGES))
        axis.bar([p - 0.2 for p in positions], [m for m, _ in ours], 0.4, yerr=[s for _, s in ours], label="ours")
        axis.bar([p + 0.2 for p in positions], [m for m, _ in paper], 0.4, yerr=[s for _, s in paper], label="paper")
        axis.set_xticks(list(positions), [title.split()[0] for _, title in STAGES])
        axis.set_ylabel("simulated time (s)")
        axis.set_title(f"at the {place} point", fontsize=10)
        axis.legend(loc="upper left")
    figure.tight_layout()
    return _save(plt, figure, path)


def plot_places(records: Sequence[dict[str, Any]], world: Any, path: Path) -> Path:
    """Each trial's pick point (o), drop point (x) and start (^) on the world's obstacles, one colour per set."""
    plt, figure = _figure(9.0, 6.5)
    axis = figure.add_subplot(1, 1, 1)
    if world is not None:
        for box in world.obstacles:
            corners = box.footprint()
            axis.fill(corners[:, 0], corners[:, 1], color="0.75", zorder=1)
        x0, y0, x1, y1 = world.bounds
        axis.plot([x0, x1, x1, x0, x0], [y0, y0, y1, y1, y0], color="0.4", linewidth=1.0)
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for index, name in enumerate(_sets(records)):
        colour = colours[index % len(colours)]
        chosen = [r for r in records if r["set"] == name and r.get("places")]
        for record in chosen:
            pick, drop = record["places"]["pick"], record["places"]["drop"]
            axis.plot([pick[0], drop[0]], [pick[1], drop[1]], color=colour, alpha=0.3, linewidth=0.8, zorder=2)
        for key, marker, label in (("pick", "o", "pick"), ("drop", "x", "drop"), ("start", "^", "start")):
            xs = [record["places"][key][0] for record in chosen]
            ys = [record["places"][key][1] for record in chosen]
            axis.scatter(xs, ys, marker=marker, color=colour, label=f"{name} {label}", zorder=3, s=30)
    axis.set_aspect("equal")
    axis.set_xlabel("x (m)")
    axis.set_ylabel("y (m)")
    axis.set_title("pick (o) and drop (x) points and starts (^) per set")
    axis.legend(fontsize=7, ncol=4, loc="upper center", bbox_to_anchor=(0.5, -0.12))
    figure.tight_layout()
    return _save(plt, figure, path)


def _save(plt: Any, figure: Any, path: Path) -> Path:
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=110, bbox_inches="tight")
    plt.close(figure)
    write_atomic(path, buffer.getvalue())
    return path


def _world(folder: Path) -> Any:
    """The campaign's world (from its config.toml), or None when it cannot be read."""
    from autotrans import config_loading
    from autotrans.experiments.campaign import CONFIG_FILE

    path = folder / CONFIG_FILE
    try:
        config = config_loading.load(path if path.is_file() else None)
        from autotrans.sim.worlds import load_world

        return load_world(config.scene.world)
    except InputError:
        return None


def write_report(folder: Path, out: Path | None = None) -> Path:
    """Write the report of the campaign in ``folder`` into ``out`` (default ``folder/report``); returns ``out``.

    Raises:
        InputError: when ``folder`` holds no results.
    """
    from autotrans.experiments.campaign import REPORT_DIR

    records = read_campaign(folder)
    out = out or folder / REPORT_DIR
    out.mkdir(parents=True, exist_ok=True)
    sections = [
        ("Table I: success per set", "table1", table_one(records)),
        (
            "Table II: time per stage (simulated seconds, and the wall seconds the nodes computed)",
            "table2",
            table_two(records),
        ),
        ("Failures by cause", "failures", failure_table(records)),
    ]
    notes = {
        # The error codes count every failed leaf, also the looks the trees expect to fail: without this
        # line a reader takes the loops' ends for missed detections.
        "failures": "The error codes count every leaf that failed, those the trees expect too: a look that finds "
        "NO_OBJECTS ends the loops once the basket or the pick area is empty, and a missed object shows as "
        "objects left at the pick point or in the basket.\n",
    }
    statuses = Counter(str(record.get("status")) for record in records)
    text = [
        f"# Campaign report: {folder}\n",
        f"{len(records)} trials: " + ", ".join(f"{count} {status}" for status, count in sorted(statuses.items())),
        "\nThe paper's figures: Zapata-Impata et al., AutOTranS, Tables I and II. A trial without metrics "
        "(crashed or over its wall-clock budget) counts as a failed task.\n",
    ]
    for title, stem, (header, rows) in sections:
        table = markdown(header, rows)
        write_atomic(out / f"{stem}.md", table)
        write_atomic(out / f"{stem}.csv", csv_text(header, rows))
        text += [f"## {title}\n", table]
        if stem in notes:
            text.append(notes[stem])
    plot_success(records, out / "success.png")
    plot_stage_times(records, out / "stage_times.png")
    plot_places(records, _world(folder), out / "places.png")
    text += [
        "## Plots\n",
        "![success per set](success.png)\n\n![time per stage](stage_times.png)\n\n"
        "![pick and drop points](places.png)\n",
    ]
    write_atomic(out / "report.md", "\n".join(text))
    write_atomic(out / "summary.json", json.dumps(_summary(records), indent=2, sort_keys=True) + "\n")
    return out


def _summary(records: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """The report's numbers as data (for benchmarks and scripts)."""
    rows = [set_row(name, [r for r in records if r["set"] == name]) for name in _sets(records)]
    figures = overall(rows, records)
    return {
        "sets": {
            row.name: {
                "trials": row.trials,
                "without_metrics": row.without_metrics,
                **{
                    name: [cell.successes, cell.attempts] for (name, _, _), cell in zip(COLUMNS, row.cells, strict=True)
                },
                "Task": [row.task.successes, row.task.attempts],
            }
            for row in rows
        },
        "overall": {key: (None if value is None or math.isnan(value) else value) for key, value in figures.items()},
    }
