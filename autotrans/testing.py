"""Helpers for testing behaviours and trees with a mocked blackboard (the test suite uses them too).

py_trees' blackboard is process-global, so tests must clear it around each test: a project's
``conftest.py`` can make :func:`clear_blackboard` an autouse fixture::

    @pytest.fixture(autouse=True)
    def _clean_blackboard():
        autotrans.testing.clear_blackboard()
        yield  # the test runs here
        autotrans.testing.clear_blackboard()

Then build one node as a tree file would (ports written as the XML attribute text, so the
literal conversion is exercised too), seed the blackboard, and tick it::

    clock = FakeClock()
    sleep = make_node("Sleep", ports={"msec": "{wait}"}, resources={"clock": clock})
    seed_blackboard({"wait": "50"})
    assert tick(sleep) == Status.RUNNING
    clock.advance(0.05)
    assert tick(sleep) == Status.SUCCESS

:func:`tick` ticks as one period of the runner does (BT.CPP's ``tickOnce``: again at once while a
node asked to be woken); :func:`tick_exactly_once` ticks once, to check a node tick by tick.
"""

from __future__ import annotations

import typing
from collections.abc import Mapping, Sequence
from typing import Any

import py_trees
from py_trees.common import Status

from autotrans.behaviours.base import PortedNode
from autotrans.behaviours.ports import ROOT_SCOPE, Binding, Literal, Scope, parse_reference
from autotrans.config import EngineConfig
from autotrans.engine.registry import Registry, default_registry
from autotrans.engine.runner import tick_period


def clear_blackboard() -> None:
    """Wipe py_trees' global blackboard (entries, clients and activity stream)."""
    py_trees.blackboard.Blackboard.clear()


class FakeClock:
    """A clock the test moves by hand."""

    def __init__(self, start: float = 0.0) -> None:
        self.time = start

    def now(self) -> float:
        """Current simulated time in seconds."""
        return self.time

    def advance(self, seconds: float) -> None:
        """Move time forward."""
        self.time += seconds


def seed_blackboard(values: Mapping[str, Any]) -> None:
    """Write entries of the root scope (``goal`` or ``@goal``; a leading '/' is dropped)."""
    for key, value in values.items():
        py_trees.blackboard.Blackboard.set(ROOT_SCOPE.resolve(key.removeprefix("/")).key, value)


def read_blackboard(key: str, scope: Scope | None = None) -> Any:
    """Read an entry of the root scope, or of ``scope`` (a SubTree instance's: ``loaded.scopes['pick']``).

    Raises:
        KeyError: when the entry does not exist.
    """
    return py_trees.blackboard.Blackboard.get((scope or ROOT_SCOPE).resolve(key.removeprefix("/")).key)


def make_node(
    node_id: str,
    ports: Mapping[str, str] | None = None,
    children: Sequence[py_trees.behaviour.Behaviour] = (),
    name: str | None = None,
    resources: Mapping[str, Any] | None = None,
    registry: Registry | None = None,
    setup: bool = True,
) -> py_trees.behaviour.Behaviour:
    """Build a registered node as a tree file would, with ports given as attribute text.

    ``{key}`` binds a port to the root-scope entry ``/key``; anything else is a literal converted
    by the port's type (a bad literal raises PortError). ``resources`` go to ``setup()``
    (e.g. ``{"clock": FakeClock()}``) and to the children that have not been given theirs yet:
    a child built with ``make_node(..., resources=...)`` keeps its own.
    """
    registry = registry or default_registry()
    spec = registry.get(node_id)
    if spec is None:
        raise KeyError(f"no node {node_id!r} in the registry")
    bindings: dict[str, Binding] = {}
    for port_name, text in (ports or {}).items():
        port = spec.port(port_name)
        if port is None:
            raise KeyError(f"{node_id} has no port {port_name!r}")
        key = parse_reference(text)
        if key is None:
            bindings[port_name] = Literal(port.convert(text), text)
        else:
            bindings[port_name] = ROOT_SCOPE.resolve(port_name if key == "=" else key)
    for port in spec.ports:
        if port.name not in bindings and port.direction.writes and isinstance(port.default, str):
            key = parse_reference(port.default)
            if key:
                bindings[port.name] = ROOT_SCOPE.resolve(key)
    label = name or node_id
    if spec.children == (0, 0):
        node = spec.factory(label, bindings)  # type: ignore[call-arg]
    else:
        node = spec.factory(label, bindings, list(children))  # type: ignore[call-arg]
    if setup:
        built = typing.cast(py_trees.behaviour.Behaviour, node)
        built.setup(**dict(resources or {}))
        for behaviour in built.iterate():
            # Children built (and set up) before keep their resources; the others get these.
            if behaviour is not built and isinstance(behaviour, PortedNode) and _lacks_resources(behaviour):
                behaviour.setup(**dict(resources or {}))
    return node  # type: ignore[return-value]


def _lacks_resources(node: PortedNode) -> bool:
    return bool(set(node.REQUIRES) - node.resources.provided())


def tick(node: py_trees.behaviour.Behaviour, max_loops: int | None = None) -> Status:
    """Tick a node (and its children) as one control period of the runner does, and return its status.

    That is BT.CPP's ``tickOnce``: the node is ticked, and ticked again at once while a node under
    it asked to be woken (up to ``max_loops`` ticks, by default ``engine.max_loops_per_tick``).
    Use :func:`tick_exactly_once` to see the ticks one by one.

    Raises:
        TreeError: a node returned INVALID (or broke another rule of BT.CPP).
    """
    limit = EngineConfig().max_loops_per_tick if max_loops is None else max_loops
    tick_period(node.tick_once, node, limit)
    return node.status


def tick_exactly_once(node: py_trees.behaviour.Behaviour) -> Status:
    """Tick a node once, ignoring wake-up requests (BT.CPP's ``tickExactlyOnce``), and return its status.

    Raises:
        TreeError: a node returned INVALID (or broke another rule of BT.CPP).
    """
    tick_period(node.tick_once, node, 1)
    return node.status


class Scripted(py_trees.behaviour.Behaviour):
    """A leaf that returns a scripted status per tick and counts what happened to it.

    Args:
        name: the leaf's name.
        statuses: the status of each successive tick; the last one repeats.

    Attributes:
        ticks: how often update() ran.
        starts: how often initialise() ran.
        halts: how often it was halted while RUNNING (terminate(INVALID)).
    """

    def __init__(self, name: str, statuses: Sequence[Status]):
        super().__init__(name)
        if not statuses:
            raise ValueError("give at least one status")
        self.script = list(statuses)
        self.ticks = 0
        self.starts = 0
        self.halts = 0

    def initialise(self) -> None:
        self.starts += 1

    def update(self) -> Status:
        status = self.script[min(self.ticks, len(self.script) - 1)]
        self.ticks += 1
        return status

    def terminate(self, new_status: Status) -> None:
        if new_status == Status.INVALID and self.status == Status.RUNNING:
            self.halts += 1


S, F, R = Status.SUCCESS, Status.FAILURE, Status.RUNNING
