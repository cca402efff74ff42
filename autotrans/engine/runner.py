"""The runner: tick a tree at the control rate against a clock, within a simulated-time budget.

The loop is DESIGN.md's time model, BT.CPP's ``tickOnce``: tick the tree, tick it again at once
while a node asked to be woken (up to ``engine.max_loops_per_tick`` ticks), then advance the world
(or a plain clock when the tree needs no world) by one control period. It stops on SUCCESS or
FAILURE, when the budget of simulated time is used up (then the tree is halted and the run counts
as failed), or on a TreeError (a node returned INVALID, say: the tree is halted, the run is an
ERROR naming the node).

Every status change (node path, old and new status, simulated and wall time, feedback message)
and every blackboard write goes to a JSONL trace as it happens, one object per line, flushed at
once, so a run that is killed keeps everything it did up to that point.
"""

from __future__ import annotations

import dataclasses
import json
import math
import time
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass
from typing import IO, Any

import numpy as np
import py_trees
from py_trees.common import Status

from autotrans.behaviours.base import TreeError, check_ticked, take_wake_up_signal
from autotrans.behaviours.ports import ROOT_SCOPE
from autotrans.config import Config
from autotrans.engine.loader import LoadedTree
from autotrans.interfaces import Pose2D
from autotrans.randomness import RandomStreams


class PlainClock:
    """A simulated clock for trees that need no world: time advances only when the runner steps it."""

    def __init__(self, rate_hz: float) -> None:
        self._ticks = 0
        self._period = 1.0 / rate_hz

    def now(self) -> float:
        """Simulated seconds since the start."""
        return self._ticks * self._period

    def step(self) -> None:
        """Advance one control period."""
        self._ticks += 1


@dataclass(frozen=True)
class RunResult:
    """How a run ended."""

    status: str
    reason: str
    ticks: int
    sim_time: float
    wall_time: float

    @property
    def succeeded(self) -> bool:
        """Whether the tree returned SUCCESS."""
        return self.status == Status.SUCCESS.value

    def as_dict(self) -> dict[str, Any]:
        """A JSON-ready summary."""
        return {
            "status": self.status,
            "reason": self.reason,
            "ticks": self.ticks,
            "sim_time_s": round(self.sim_time, 6),
            "wall_time_s": round(self.wall_time, 6),
        }


def node_paths(root: py_trees.behaviour.Behaviour) -> dict[Any, str]:
    """A readable, unique path for every node: names joined by '/', siblings of one name numbered."""
    paths: dict[Any, str] = {}

    def walk(node: py_trees.behaviour.Behaviour, path: str) -> None:
        paths[node.id] = path
        seen: dict[str, int] = {}
        for child in node.children:
            seen[child.name] = seen.get(child.name, 0) + 1
        counters: dict[str, int] = {}
        for child in node.children:
            name = child.name
            if seen[name] > 1:
                counters[name] = counters.get(name, 0) + 1
                name = f"{name}[{counters[name]}]"
            walk(child, f"{path}/{name}")

    walk(root, root.name)
    return paths


def jsonable(value: Any, depth: int = 0) -> Any:
    """A JSON-ready form of a blackboard value: small arrays as lists, big ones and deep objects as summaries."""
    if value is None or isinstance(value, (bool, int, str)):
        return value
    if isinstance(value, float):
        return round(value, 6) if math.isfinite(value) else str(value)
    if isinstance(value, Pose2D):
        return str(value)
    if isinstance(value, np.ndarray):
        if value.size <= 16:
            return np.round(value.astype(float), 6).tolist()
        return {"array": list(value.shape), "dtype": str(value.dtype)}
    if depth >= 3:
        return type(value).__name__
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        fields = {f.name: jsonable(getattr(value, f.name), depth + 1) for f in dataclasses.fields(value)}
        return {"type": type(value).__name__, **fields}
    if isinstance(value, (list, tuple)):
        if len(value) > 20:
            return {"sequence": len(value), "first": jsonable(value[0], depth + 1)}
        return [jsonable(v, depth + 1) for v in value]
    if isinstance(value, Mapping):
        return {str(k): jsonable(v, depth + 1) for k, v in list(value.items())[:20]}
    return str(value)


class Trace:
    """The JSONL trace of a run, written line by line."""

    def __init__(self, stream: IO[str] | None) -> None:
        self._stream = stream

    def write(self, record: dict[str, Any]) -> None:
        """Append one record and flush it."""
        if self._stream is not None:
            self._stream.write(json.dumps(record, separators=(",", ":")) + "\n")
            self._stream.flush()


class _SettledVisitor(py_trees.visitors.VisitorBase):
    """Collects each node as it yields during a tick, with the status it settled on."""

    def __init__(self) -> None:
        super().__init__(full=False)
        self._seen: list[tuple[py_trees.behaviour.Behaviour, Status]] = []

    def run(self, behaviour: py_trees.behaviour.Behaviour) -> None:
        self._seen.append((behaviour, behaviour.status))

    def take(self) -> list[tuple[py_trees.behaviour.Behaviour, Status]]:
        seen, self._seen = self._seen, []
        return seen


def tick_period(tick: Callable[[], None], root: py_trees.behaviour.Behaviour, max_loops: int) -> int:
    """One control period of BT.CPP's ``Tree::tickOnce``: tick, and tick again while a node asked to be woken.

    ``tick`` ticks the tree once (BT.CPP's ``tickExactlyOnce``). While the root is RUNNING and a
    node emitted a wake-up signal during the last tick (Repeat, RetryUntilSuccessful and
    SequenceWithMemory after a synchronous child), the tree is ticked again at once, up to
    ``max_loops`` ticks in all, so a forever loop over synchronous children still lets time move.

    Returns:
        How many times the tree was ticked.

    Raises:
        TreeError: a node (the root included) returned INVALID, or broke another rule of BT.CPP.
    """
    take_wake_up_signal(root)  # a request left over from a tick that finished the tree is stale
    loops = 0
    while True:
        tick()
        loops += 1
        check_ticked(root)
        if root.status != Status.RUNNING or loops >= max_loops or not take_wake_up_signal(root):
            return loops


class Runner:
    """Ticks one loaded tree until it ends.

    Args:
        loaded: the tree to run.
        config: the run's configuration (tick rate, time budget).
        clock: the run's clock; the world's simulated clock, or a PlainClock.
        step: advances the world (and so the clock) by one control period.
        resources: passed to every node's ``setup()`` besides ``clock`` and ``config`` (e.g. ``robot``,
            and ``random``: named random streams, by default fixed by seed 0).
        trace: where status changes and blackboard writes go.
        on_tick: called after every tick (for ``--watch``).
    """

    def __init__(
        self,
        loaded: LoadedTree,
        config: Config,
        clock: Any,
        step: Callable[[], None],
        resources: Mapping[str, Any] | None = None,
        trace: Trace | None = None,
        on_tick: Callable[[Runner], None] | None = None,
    ) -> None:
        self.loaded = loaded
        self.config = config
        self.clock = clock
        self.step = step
        self.resources = {"random": RandomStreams(0), **(resources or {})}
        self.trace = trace or Trace(None)
        self.on_tick = on_tick
        self.tree = py_trees.trees.BehaviourTree(loaded.root)
        self.paths = node_paths(loaded.root)
        self.ticks = 0
        self._wall_start = time.perf_counter()
        self._last: dict[Any, Status] = {}
        self._last_failure = ""
        self._visitor = _SettledVisitor()
        self.tree.visitors.append(self._visitor)

    @property
    def root(self) -> py_trees.behaviour.Behaviour:
        """The tree's root node."""
        return self.loaded.root

    def seed_blackboard(self, values: Mapping[str, Any]) -> None:
        """Write initial entries (``--bb key=value``) at the root scope."""
        for key, value in values.items():
            entry = ROOT_SCOPE.resolve(key.removeprefix("/"))
            py_trees.blackboard.Blackboard.set(entry.key, value)
            self._write({"type": "blackboard", "key": entry.user_key, "value": jsonable(value), "by": "--bb"})

    def blackboard_snapshot(self) -> dict[str, Any]:
        """Every blackboard entry now, in its JSON-ready form (big arrays summarised).

        Keys are as the tree's author knows them: ``goal`` at the root, ``pick:goal`` for the entry
        ``goal`` of the SubTree instance ``pick``.
        """
        storage = py_trees.blackboard.Blackboard.storage
        return {self.loaded.user_key(key): jsonable(value) for key, value in sorted(storage.items())}

    def run(self) -> RunResult:
        """Set the tree up, tick it to the end or the budget, and return how it ended."""
        py_trees.blackboard.Blackboard.enable_activity_stream(maximum_size=100_000)
        try:
            self.tree.setup(clock=self.clock, config=self.config, **self.resources)
            self._write(
                {
                    "type": "start",
                    "tree": self.loaded.tree_id,
                    "file": str(self.loaded.document.path),
                    "tick_rate_hz": self.config.engine.tick_rate_hz,
                    "time_budget_s": self.config.run.time_budget_s,
                }
            )
            return self._loop()
        finally:
            py_trees.blackboard.Blackboard.disable_activity_stream()

    def _loop(self) -> RunResult:
        budget = self.config.run.time_budget_s
        period = 1.0 / self.config.engine.tick_rate_hz
        max_loops = self.config.engine.max_loops_per_tick
        while True:
            try:
                tick_period(self._tick_and_record, self.root, max_loops)
            except TreeError as error:
                self._halt()
                return self._finish("ERROR", str(error))
            self.ticks += 1
            if self.on_tick is not None:
                self.on_tick(self)
            status = self.root.status
            if status in (Status.SUCCESS, Status.FAILURE):
                reason = self.root.feedback_message or f"the tree returned {status.value}"
                if status == Status.FAILURE and self._last_failure and not self.root.feedback_message:
                    reason += f"; last failure: {self._last_failure}"
                return self._finish(status.value, reason)
            if self.clock.now() + period > budget + 1e-9:
                self._halt()
                return self._finish("BUDGET", f"the time budget of {budget:g} simulated seconds ran out")
            self.step()

    def _tick_and_record(self) -> None:
        self.tree.tick()
        self._record()

    def _halt(self) -> None:
        self.root.stop(Status.INVALID)
        self._record()

    def _finish(self, status: str, reason: str) -> RunResult:
        result = RunResult(status, reason, self.ticks, self.clock.now(), time.perf_counter() - self._wall_start)
        self._write({"type": "end", **result.as_dict()})
        return result

    def _record(self) -> None:
        # Statuses as nodes settled them during the tick (the visitor saw each yield), then halts:
        # a node that was RUNNING and is INVALID now was halted without yielding.
        for node, status in self._visitor.take():
            self._note(node, status)
        for node in self._nodes():
            previous = self._last.get(node.id, Status.INVALID)
            if node.status == Status.INVALID and previous == Status.RUNNING:
                self._note(node, Status.INVALID)
            elif node.status == Status.INVALID:
                self._last[node.id] = Status.INVALID  # reset after finishing: not an event
        stream = py_trees.blackboard.Blackboard.activity_stream
        if stream is not None:
            for item in stream.data:
                if item.activity_type in ("WRITE", "INITIALISED"):
                    self._write(
                        {
                            "type": "blackboard",
                            "key": self.loaded.user_key(item.key),
                            "value": jsonable(item.current_value),
                            "by": item.client_name,
                        }
                    )
            stream.clear()

    def _note(self, node: py_trees.behaviour.Behaviour, status: Status) -> None:
        previous = self._last.get(node.id, Status.INVALID)
        if status == previous:
            return
        self._last[node.id] = status
        if status == Status.FAILURE and node.feedback_message:
            self._last_failure = f"{self.paths.get(node.id, node.name)}: {node.feedback_message}"
        self._write(
            {
                "type": "status",
                "node": self.paths.get(node.id, node.name),
                "id": getattr(node, "subtree_id", None) or getattr(node, "NODE_ID", ""),
                "from": previous.value,
                "to": status.value,
                "feedback": node.feedback_message,
            }
        )

    def _nodes(self) -> Iterator[py_trees.behaviour.Behaviour]:
        stack = [self.root]
        while stack:
            node = stack.pop()
            yield node
            stack.extend(reversed(node.children))

    def _write(self, record: dict[str, Any]) -> None:
        self.trace.write(
            {
                "tick": self.ticks,
                "t_sim": round(self.clock.now(), 6),
                "t_wall": round(time.perf_counter() - self._wall_start, 6),
                **record,
            }
        )
