"""The runner: tick a tree at the control rate against a clock, within a simulated-time budget.

The loop is DESIGN.md's time model, BT.CPP's ``tickOnce``: tick the tree, tick it again at once
while a node asked to be woken (up to ``engine.max_loops_per_tick`` ticks), then advance the world
(or a plain clock when the tree needs no world) by one control period. It stops on SUCCESS or
FAILURE, when the budget of simulated time is used up (then the tree is halted and the run counts
as failed), or on a TreeError (a node returned INVALID, say: the tree is halted, the run is an
ERROR naming the node), or on any other exception out of a node (an ERROR too, its traceback in the trace).

Every status change (node path, old and new status, simulated and wall time, feedback message,
and the node's own fields such as an error code) and every blackboard write goes to a JSONL trace
as it happens, one object per line, flushed at once, so a run that is killed keeps everything it
did up to that point. The trace opens with a ``start`` record and closes with an ``end`` record
(also when the run is interrupted: status INTERRUPTED).

Nodes receive the run's typed resources (:class:`~autotrans.behaviours.resources.RunResources`);
:func:`unmet_requirements` says, before anything runs, which node needs what the run lacks.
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

from autotrans.behaviours.base import (
    Navigation,
    PortedNode,
    RunResources,
    TreeError,
    check_ticked,
    take_wake_up_signal,
)
from autotrans.behaviours.ports import ROOT_SCOPE
from autotrans.config import Config
from autotrans.engine.loader import LoadedTree
from autotrans.errors import InputError
from autotrans.interfaces import Clock, GroundTruth, Pose2D, Robot
from autotrans.randomness import RandomStreams

INTERRUPTED = "INTERRUPTED"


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
    """How a run ended.

    Attributes:
        status: SUCCESS, FAILURE, BUDGET (the time budget ran out) or INTERRUPTED (Ctrl-C).
        reason: why, in words.
        ticks: ticks done.
        sim_time: simulated seconds.
        wall_time: wall-clock seconds.
        summaries: (node path, one line) for each node that said what it produced, in order of finishing.
        errors: the error codes nodes finished with, in order: node path, code, name and message.
    """

    status: str
    reason: str
    ticks: int
    sim_time: float
    wall_time: float
    summaries: tuple[tuple[str, str], ...] = ()
    errors: tuple[dict[str, Any], ...] = ()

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
            "summaries": [{"node": node, "summary": line} for node, line in self.summaries],
            "errors": list(self.errors),
        }


class RunInterrupted(KeyboardInterrupt):
    """Ctrl-C during :meth:`Runner.run`: the tree was halted and the trace closed; ``result`` says where it stopped."""

    def __init__(self, result: RunResult) -> None:
        super().__init__(result.reason)
        self.result = result


def unmet_requirements(root: py_trees.behaviour.Behaviour, provided: frozenset[str], lacking: str) -> list[str]:
    """One problem per node that REQUIRES a resource not in ``provided``, naming the node and its file:line.

    Args:
        root: the built tree.
        provided: the resources the run has (``RunResources.provided()``).
        lacking: what the run is, for the message, e.g. "a run without a world".
    """
    problems = []
    for node in root.iterate():
        if not isinstance(node, PortedNode):
            continue
        missing = sorted(set(node.REQUIRES) - provided)
        if missing:
            place = f"{node.source}: " if node.source else ""
            problems.append(f"{place}{node.NODE_ID} '{node.name}' needs {', '.join(missing)}, which {lacking} lacks")
    return problems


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
    """Collects each node as it yields during a tick, with the status it settled on and the wall time it took.

    A leaf yields right after its own update, so the wall time since the previous yield of the tick is the
    leaf's computation (composites yield after their children and are given none): simulated time does not
    move during a tick, so this is the time a synchronous node blocks the robot's control loop.
    """

    def __init__(self) -> None:
        super().__init__(full=False)
        self._seen: list[tuple[py_trees.behaviour.Behaviour, Status]] = []
        self._busy: dict[Any, float] = {}
        self._mark = time.perf_counter()

    def initialise(self) -> None:
        self._mark = time.perf_counter()

    def run(self, behaviour: py_trees.behaviour.Behaviour) -> None:
        now = time.perf_counter()
        if not behaviour.children:
            self._busy[behaviour.id] = self._busy.get(behaviour.id, 0.0) + now - self._mark
        self._mark = now
        self._seen.append((behaviour, behaviour.status))

    def take(self) -> list[tuple[py_trees.behaviour.Behaviour, Status]]:
        seen, self._seen = self._seen, []
        return seen

    def take_busy(self, node_id: Any) -> float:
        """The wall seconds ``node_id`` computed since the last call for it."""
        return self._busy.pop(node_id, 0.0)


def tick_tree(tree: py_trees.trees.BehaviourTree) -> None:
    """``tree.tick()`` as py_trees does it, without its walk of the whole tree when no visitor asks for one.

    py_trees walks every node after each tick for its "full" visitors; the runner has none, and the walk
    cost a run of the main job a few percent of its wall time.
    """
    for handler in tree.pre_tick_handlers:
        handler(tree)
    for visitor in tree.visitors:
        visitor.initialise()
    partial = [visitor for visitor in tree.visitors if not visitor.full]
    full = [visitor for visitor in tree.visitors if visitor.full]
    for node in tree.root.tick():
        for visitor in partial:
            node.visit(visitor)
    if full:
        for node in tree.root.iterate():
            for visitor in full:
                node.visit(visitor)
    for visitor in tree.visitors:
        visitor.finalise()
    for handler in tree.post_tick_handlers:
        handler(tree)
    tree.count += 1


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
        robot: the robot's ports, in a run with a world.
        navigation: the navigation stack, in a run whose tree navigates.
        ground_truth: the world's ground truth, in a run whose nodes declare it (metrics only).
        random: the run's named random streams (default: fixed by seed 0).
        trace: where status changes and blackboard writes go.
        on_tick: called after every tick (for ``--watch``).

    Raises:
        InputError: when a node REQUIRES a resource this run lacks (e.g. the robot, without a world).
    """

    def __init__(
        self,
        loaded: LoadedTree,
        config: Config,
        clock: Clock,
        step: Callable[[], None],
        *,
        robot: Robot | None = None,
        navigation: Navigation | None = None,
        ground_truth: GroundTruth | None = None,
        random: RandomStreams | None = None,
        trace: Trace | None = None,
        on_tick: Callable[[Runner], None] | None = None,
    ) -> None:
        self.loaded = loaded
        self.config = config
        self.clock = clock
        self.step = step
        self.resources = RunResources(
            clock=clock,
            config=config,
            random=random or RandomStreams(0),
            robot=robot,
            navigation=navigation,
            ground_truth=ground_truth,
        )
        problems = unmet_requirements(
            loaded.root, self.resources.provided(), "a run without a world" if robot is None else "this run"
        )
        if problems:
            raise InputError(problems)
        self.trace = trace or Trace(None)
        self.on_tick = on_tick
        self.tree = py_trees.trees.BehaviourTree(loaded.root)
        self.paths = node_paths(loaded.root)
        self.ticks = 0
        self._wall_start = time.perf_counter()
        self._last: dict[Any, Status] = {}
        self._last_failure = ""
        self._summaries: dict[str, str] = {}
        self._errors: list[dict[str, Any]] = []
        self._visitor = _SettledVisitor()
        self.tree.visitors.append(self._visitor)
        # The nodes whose last recorded status is not INVALID (only they can be halted unseen), and every
        # node's place in a depth-first walk, so halts are recorded in the walk's order.
        self._live: dict[Any, py_trees.behaviour.Behaviour] = {}
        self._order = {node.id: index for index, node in enumerate(self._nodes())}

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
        """Set the tree up, tick it to the end or the budget, and return how it ended.

        Raises:
            RunInterrupted: on Ctrl-C; the tree was halted and the trace's ``end`` record says INTERRUPTED.
        """
        py_trees.blackboard.Blackboard.enable_activity_stream(maximum_size=100_000)
        try:
            self.tree.setup(resources=self.resources)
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
        except KeyboardInterrupt:
            raise RunInterrupted(self.interrupt()) from None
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
            except Exception as error:  # a fault in a node or a skill: the run ends, what it produced is kept
                return self._fault(error)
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
        tick_tree(self.tree)
        self._record()

    def _halt(self) -> None:
        self.root.stop(Status.INVALID)
        self._record()

    def interrupt(self) -> RunResult:
        """Halt the tree (running leaves cancel their work), record it, and close the trace as INTERRUPTED."""
        if self.root.status == Status.RUNNING:
            self._halt()
        else:
            self._record()
        return self._finish(INTERRUPTED, f"interrupted (Ctrl-C) at tick {self.ticks}")

    def _fault(self, error: Exception) -> RunResult:
        """End the run as an ERROR after an exception escaped a node; the trace keeps the traceback."""
        import traceback

        self._write({"type": "error", "error": f"{type(error).__name__}: {error}", "traceback": traceback.format_exc()})
        try:
            if self.root.status == Status.RUNNING:
                self._halt()
        except Exception:  # noqa: BLE001 - the halt met the same fault: the run ends all the same
            pass
        return self._finish(
            "ERROR", f"internal error at tick {self.ticks}: {type(error).__name__}: {error} (traceback in the trace)"
        )

    def _finish(self, status: str, reason: str) -> RunResult:
        result = RunResult(
            status,
            reason,
            self.ticks,
            self.clock.now(),
            time.perf_counter() - self._wall_start,
            tuple(self._summaries.items()),
            tuple(self._errors),
        )
        record = result.as_dict()
        del record["summaries"], record["errors"]  # already in the nodes' own records
        self._write({"type": "end", **record})
        return result

    def _record(self) -> None:
        # Statuses as nodes settled them during the tick (the visitor saw each yield), then halts:
        # a node that was RUNNING and is INVALID now was halted without yielding.
        for node, status in self._visitor.take():
            self._note(node, status)
        # Only a node last recorded RUNNING can have been halted, and only one last recorded as finished needs
        # its reset: the others are INVALID in the record already (a walk of the whole tree each tick found
        # the same, at a tenth of a millisecond per tick).
        live = self._live
        last = len(self._order)
        for node in sorted(live.values(), key=lambda node: self._order.get(node.id, last)):
            if node.status != Status.INVALID:
                continue
            if self._last.get(node.id, Status.INVALID) == Status.RUNNING:
                self._note(node, Status.INVALID)
            else:
                self._last[node.id] = Status.INVALID  # reset after finishing: not an event
                del live[node.id]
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
        if status == Status.INVALID:
            self._live.pop(node.id, None)
        else:
            self._live[node.id] = node
        path = self.paths.get(node.id, node.name)
        if status == Status.FAILURE and node.feedback_message:
            self._last_failure = f"{path}: {node.feedback_message}"
        fields: dict[str, Any] = {}
        if isinstance(node, PortedNode) and status in (Status.SUCCESS, Status.FAILURE):
            fields = node.trace_fields()
            if fields.get("error_code"):
                self._errors.append({"node": path, **fields})
            summary = node.summary() if status == Status.SUCCESS else ""
            if summary:
                self._summaries.pop(path, None)  # keep the order of the latest finish
                self._summaries[path] = summary
        self._write(
            {
                "type": "status",
                "node": path,
                "id": getattr(node, "subtree_id", None) or getattr(node, "NODE_ID", ""),
                "from": previous.value,
                "to": status.value,
                "feedback": node.feedback_message,
                # Wall seconds the node computed in its own ticks since its last status record.
                "busy_s": round(self._visitor.take_busy(node.id), 6),
                **fields,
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
