"""The main job's progress line while a run goes on, and its summary at the end.

:class:`Progress` is an ``on_tick`` hook of :func:`~autotrans.experiments.trial.run_trial`: it shows the
stage (the SubTree instances down to the running leaf, e.g. ``floor_to_basket/pick: ExecuteGrasp``), the
objects moved so far (in the basket and in the bin, from the world's ground truth: shown to the user,
never read by the robot) and the simulated time, for a run in a world (one without is over in a moment).
On a terminal the line is redrawn in place, at most
``task.progress_redraw_hz`` times per wall-clock second; into a pipe or a file it writes one line per
stage change, so a log holds the run's course without a line per tick.

:func:`summary_lines` turns a run's ``metrics.json`` content into the lines ``autotrans run`` prints at
the end: objects moved, grasp attempts and their classes, plans per goal, time per stage, task success.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from typing import IO, Any

from py_trees.common import Status

from autotrans.engine.runner import Runner


class Progress:
    """The progress line of a run (call it after every tick; :meth:`close` when the run ended).

    Args:
        stream: where the line goes (the terminal's stderr, or a pipe).
        redraw_hz: most redraws per wall-clock second on a terminal.
        in_place: redraw the line in place (a terminal); default: whether ``stream`` is a terminal.
    """

    def __init__(self, stream: IO[str], redraw_hz: float, in_place: bool | None = None) -> None:
        self.stream = stream
        self.in_place = stream.isatty() if in_place is None else in_place
        self.min_interval = 1.0 / redraw_hz
        self.stage = ""
        self.stages = 0
        self._labels: dict[Any, str] = {}
        self._last_draw = -float("inf")
        self._width = 0

    def __call__(self, runner: Runner) -> None:
        """After a tick: redraw (in place, when due) or write a line when the stage changed (only in a world)."""
        if runner.resources.robot is None:
            return  # a run without a world is over in a moment; its trace says the rest
        stage = self._stage(runner)
        changed = stage != self.stage
        if changed:
            self.stage = stage
            self.stages += 1
        now = time.perf_counter()
        if self.in_place:
            if changed or now - self._last_draw >= self.min_interval:
                self._last_draw = now
                line = self.line(runner)
                self.stream.write("\r" + line.ljust(self._width))
                self._width = len(line)
                self.stream.flush()
        elif changed:
            self.stream.write(self.line(runner) + "\n")
            self.stream.flush()

    def close(self) -> None:
        """End the line drawn in place (nothing to do into a pipe)."""
        if self.in_place and self._width:
            self.stream.write("\n")
            self.stream.flush()

    def line(self, runner: Runner) -> str:
        """The progress line now: simulated time, stage, objects moved."""
        return f"[{runner.clock.now():8.1f} s simulated] {self.stage or 'starting'} | {objects_moved(runner)}"

    def _stage(self, runner: Runner) -> str:
        if not self._labels:
            self._labels = stage_labels(runner)
        tip = running_leaf(runner.root)
        if tip is None:
            return "done"
        return self._labels.get(tip.id, tip.name)


def running_leaf(root: Any) -> Any:
    """The deepest RUNNING node, following the running child down from ``root``; None when the root is not running."""
    if root.status != Status.RUNNING:
        return None
    node = root
    while True:
        running = [child for child in node.children if child.status == Status.RUNNING]
        if not running:
            return node
        node = running[0]


def stage_labels(runner: Runner) -> dict[Any, str]:
    """Each node's stage label: the SubTree instances above it, then its type (and its name when it has its own)."""
    labels: dict[Any, str] = {}

    def walk(node: Any, instances: tuple[str, ...]) -> None:
        kind = getattr(node, "NODE_ID", "") or node.name
        kind = kind if node.name == kind else f"{kind} '{node.name}'"
        labels[node.id] = f"{'/'.join(instances)}: {kind}" if instances else kind
        below = instances + (node.name,) if getattr(node, "subtree_id", None) else instances
        for child in node.children:
            walk(child, below)

    walk(runner.root, ())
    return labels


def objects_moved(runner: Runner) -> str:
    """How many objects lie in the basket and in the bin now (the ground truth; "" without one)."""
    truth = runner.resources.ground_truth
    if truth is None:
        return "no ground truth"
    total = len(truth.object_names())
    return f"in basket {len(truth.in_basket())}, in bin {len(truth.in_bin())} of {total}"


def summary_lines(metrics: Mapping[str, Any], reason: str) -> list[str]:
    """The end-of-run summary of ``metrics`` (``metrics.json``'s content); ``reason`` is what ended the run."""
    task = metrics["task"]
    verdict = "SUCCESS" if task["success"] else "not achieved"
    lines = [
        f"task: {verdict} ({metrics['tree']}, {metrics['objects']}, seed {metrics['seed']}, tree {metrics['status']}): "
        f"{task['in_bin']} of {task['objects_total']} objects in the bin, {task['in_basket']} in the basket, "
        f"{task['left_at_pick']} left at the pick point, {task['elsewhere']} elsewhere",
        f"what ended the run: {reason}",
    ]
    grasping = metrics["grasping"]
    classes = ", ".join(f"{name} {count}" for name, count in grasping["classes"].items()) or "none"
    lines.append(
        f"grasp attempts: from the floor {grasping['pick']['attempts']} ({grasping['pick']['successes']} into the "
        f"basket), from the basket {grasping['drop']['attempts']} ({grasping['drop']['successes']} into the bin); "
        f"classes: {classes}"
    )
    for goal in metrics["navigation"]["goals"]:
        x, y, yaw = goal["goal"]
        outcome = "reached" if goal["reached"] else f"not reached ({goal['error']})"
        reasons = ";".join(goal["reasons"]) or "-"
        lines.append(
            f"  goal to the {goal['stage']} point ({x:.2f}, {y:.2f}, {yaw:.2f}): {outcome}, {goal['plans']} plan(s) "
            f"({reasons}), {goal['sim_time_s']:.1f} s"
        )
    for stage, parts in metrics["stage_times_s"].items():
        cells = [
            f"{part} {sum(times):.1f} s ({len(times)}x)" for part, times in parts.items() if times
        ]  # only the parts that ran
        lines.append(f"time at the {stage} point (simulated): {', '.join(cells) or 'nothing ran'}")
    lines.append(f"time: {metrics['sim_time_s']:.1f} s simulated, {metrics['wall_time_s']:.1f} s wall")
    return lines
