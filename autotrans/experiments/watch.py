"""``autotrans run --watch``: the live tree with its statuses, the running skill's feedback and the simulated time.

On a terminal the picture is redrawn in place (the cursor goes back up over the last picture; no
full-screen clear, so nothing flickers), at most ``recording.watch_redraw_hz`` times per wall second and
always after the last tick, and the run is paced to ``speed`` simulated seconds per wall second (0: as
fast as it goes). When the output is not a terminal (a pipe, a file, CI), nothing is paced and the tree
is not drawn per tick: one line is written each time another leaf runs (and, at most once a simulated
second, when its feedback changes), and the tree with its final statuses at the end, so watching does
not slow the run.
"""

from __future__ import annotations

import shutil
import sys
import time
from typing import Any, TextIO

import py_trees
from py_trees.common import Status


def running_leaf(root: py_trees.behaviour.Behaviour) -> py_trees.behaviour.Behaviour | None:
    """The deepest running node, following the running child down from the root (None when the root is not running)."""
    if root.status != Status.RUNNING:
        return None
    node = root
    while True:
        child = next((c for c in node.children if c.status == Status.RUNNING), None)
        if child is None:
            return node
        node = child


def running_now(root: py_trees.behaviour.Behaviour) -> str:
    """What runs: ``Navigate 'to_pick': following the path``, or the root's final status."""
    leaf = running_leaf(root)
    if leaf is None:
        return f"{root.name}: {root.status.value}"
    feedback = f": {leaf.feedback_message}" if leaf.feedback_message else ""
    return f"{getattr(leaf, 'NODE_ID', type(leaf).__name__)} '{leaf.name}'{feedback}"


def status_line(root: py_trees.behaviour.Behaviour, now: float, ticks: int) -> str:
    """``t =   12.300 s  tick 492  Navigate 'to_pick': following the path (3.2 m to go)``."""
    return f"t = {now:8.3f} s  tick {ticks}  {running_now(root)}"


class Watch:
    """An ``on_tick`` hook drawing the live tree.

    Args:
        speed: simulated seconds per wall second on a terminal (0 = as fast as possible).
        redraw_hz: most redraws per wall second on a terminal.
        out: where to draw (default: standard output).
        terminal: whether ``out`` is a terminal (default: ask it).
    """

    def __init__(self, speed: float, redraw_hz: float, out: TextIO | None = None, terminal: bool | None = None):
        self.out = out or sys.stdout
        self.terminal = self.out.isatty() if terminal is None else terminal
        self.speed = speed
        self.min_interval = 1.0 / redraw_hz
        self.start = time.perf_counter()
        self._last_draw = -float("inf")
        self._drawn_lines = 0
        self._last_line = ""
        self._last_leaf: Any = None
        self._last_time = 0.0
        self.draws = 0

    def __call__(self, runner: Any) -> None:
        root = runner.root
        finished = root.status != Status.RUNNING
        if self.terminal:
            wall = time.perf_counter()
            if finished or wall - self._last_draw >= self.min_interval:
                self._draw(runner)
                self._last_draw = wall
            if self.speed > 0 and not finished:
                ahead = runner.clock.now() / self.speed - (time.perf_counter() - self.start)
                if ahead > 0:
                    time.sleep(ahead)
            return
        # A new line when another node runs, or when the feedback changed and a simulated second has passed.
        leaf, shown, now = running_leaf(root), running_now(root), runner.clock.now()
        if leaf is not self._last_leaf or (shown != self._last_line and now >= self._last_time + 1.0):
            self.out.write(status_line(root, now, runner.ticks) + "\n")
            self._last_leaf, self._last_line, self._last_time = leaf, shown, now
        if finished:
            self.out.write(self._picture(runner))
        self.out.flush()

    def _picture(self, runner: Any) -> str:
        from autotrans.engine.render import to_text

        unicode = (getattr(self.out, "encoding", "") or "").lower().replace("-", "") == "utf8"
        return to_text(runner.root, unicode=unicode, show_status=True).rstrip("\n") + "\n"

    def _draw(self, runner: Any) -> None:
        width = max(20, shutil.get_terminal_size((100, 40)).columns - 1)
        lines = [status_line(runner.root, runner.clock.now(), runner.ticks), *self._picture(runner).splitlines()]
        # Lines cut to the terminal's width, so each takes one row and going back up is exact.
        text = "\n".join(line[:width] for line in lines) + "\n"
        back = f"\x1b[{self._drawn_lines}F\x1b[J" if self._drawn_lines else ""
        self.out.write(back + text)
        self.out.flush()
        self._drawn_lines = len(lines)
        self.draws += 1
