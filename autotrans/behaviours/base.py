"""Base classes of every tree node: declared ports, blackboard access, and BT.CPP's halt/reset.

A node class declares, as class attributes, its BehaviorTree.CPP node ID (``NODE_ID``), its kind
(``KIND``), its ports (``PORTS``), the run resources it needs (``REQUIRES``, e.g. ``("clock",)`` or
``("robot",)``) and those it reads when the run has them (``USES``): fields of
:class:`~autotrans.behaviours.resources.RunResources`, which ``setup(resources=...)`` hands over and
the node keeps as ``self.resources``. The engine's registry finds concrete classes by their
``NODE_ID``; a class without one is abstract and never appears in a tree.

After a run, a node can say in one line what it produced (:meth:`PortedNode.summary`, printed by
``autotrans run``) and add machine-readable fields to its trace records (:meth:`PortedNode.trace_fields`,
e.g. an error code).

Leaves follow py_trees' lifecycle and never block: start work in ``initialise()``, poll it in
``update()`` (RUNNING until done) and cancel it in ``terminate(Status.INVALID)``. Inputs are read
with :meth:`PortedNode.get_input` and outputs written with :meth:`PortedNode.set_output`; an input
that cannot be read (an entry nothing has written yet, a string that does not convert) makes the
leaf FAIL with the reason as its feedback message, instead of raising out of the tree.
"""

from __future__ import annotations

import abc
import enum
import typing
from collections.abc import Iterator, Mapping, Sequence
from typing import Any, ClassVar

import py_trees
from py_trees.common import Access, Status

from autotrans.behaviours.ports import ROOT_SCOPE, Binding, Literal, Port, PortError, Ref, Scope
from autotrans.behaviours.resources import Navigation as Navigation  # re-exported for the engine
from autotrans.behaviours.resources import RunResources as RunResources  # re-exported for the engine


class NodeKind(enum.Enum):
    """BT.CPP's node categories, as written in tree files and TreeNodesModel."""

    ACTION = "Action"
    CONDITION = "Condition"
    CONTROL = "Control"
    DECORATOR = "Decorator"
    SUBTREE = "SubTree"


class InputUnavailable(Exception):
    """An input port whose value cannot be read this tick."""


# --------------------------------------------------------------------------------------------------
# The tick model (BT.CPP's emitWakeUpSignal / tickOnce) and errors of a running tree
# --------------------------------------------------------------------------------------------------


class TreeError(Exception):
    """A running tree broke BT.CPP's rules (a child returned INVALID, a count no child set can meet).

    BT.CPP throws a LogicError/RuntimeError here; the runner ends the run as an error with this
    message, which names the node (its file:line:column when it was loaded from a file).
    """


_WAKE_UP = "_autotrans_wake_up"


def _top(node: py_trees.behaviour.Behaviour) -> py_trees.behaviour.Behaviour:
    while node.parent is not None:
        node = node.parent
    return node


def emit_wake_up_signal(node: py_trees.behaviour.Behaviour) -> None:
    """Ask that the tree holding ``node`` be ticked again at once, within the same control period.

    BT.CPP's ``TreeNode::emitWakeUpSignal``: Repeat, RetryUntilSuccessful and SequenceWithMemory
    return RUNNING after a synchronous child finishes and ask for this, so whoever ticks the tree
    (the runner, :func:`autotrans.testing.tick`) re-ticks it before time moves on.
    """
    setattr(_top(node), _WAKE_UP, True)


def take_wake_up_signal(root: py_trees.behaviour.Behaviour) -> bool:
    """Whether a node under ``root`` asked to be woken since the last call (and clear the request)."""
    requested = bool(getattr(root, _WAKE_UP, False))
    setattr(root, _WAKE_UP, False)
    return requested


def describe_node(node: py_trees.behaviour.Behaviour) -> str:
    """How messages name a node: its ID and name, and the place in the tree file it came from."""
    node_id = getattr(node, "NODE_ID", "") or type(node).__name__
    label = node_id if node.name == node_id else f"{node_id} '{node.name}'"
    source = getattr(node, "source", "")
    return f"{source}: {label}" if source else label


def check_ticked(node: py_trees.behaviour.Behaviour) -> Status:
    """The status ``node`` settled on in its tick; a node left INVALID (idle) is a TreeError, as in BT.CPP."""
    if node.status == Status.INVALID:
        raise TreeError(
            f"{describe_node(node)} returned INVALID from its tick; a tick must end in SUCCESS, FAILURE or "
            f"RUNNING (fix the node's update())"
        )
    return node.status


def reset(node: py_trees.behaviour.Behaviour) -> None:
    """BT.CPP's ``haltChild``: halt the node if it is running, then mark it idle (INVALID).

    Unlike py_trees' ``stop(INVALID)`` on a finished node, this does not call ``terminate`` on
    nodes that are not running, so a leaf's cancellation code only runs for work in progress.
    """
    if node.status == Status.RUNNING:
        node.stop(Status.INVALID)
    else:
        node.status = Status.INVALID


def _fail_on_input(
    node: py_trees.behaviour.Behaviour, error: InputUnavailable
) -> Iterator[py_trees.behaviour.Behaviour]:
    """End ``node`` as FAILURE, halting first whatever it had running."""
    node.feedback_message = str(error)
    if isinstance(node, PortedNode):
        node.input_failed(str(error))
    if node.status == Status.RUNNING:
        node.stop(Status.INVALID)
    node.stop(Status.FAILURE)
    yield node


class PortedNode:
    """Mixin for nodes with declared ports and a blackboard client bound to them."""

    NODE_ID: ClassVar[str] = ""
    KIND: ClassVar[NodeKind]
    PORTS: ClassVar[tuple[Port, ...]] = ()
    #: RunResources fields the node cannot work without (the run is refused before it starts).
    REQUIRES: ClassVar[tuple[str, ...]] = ()
    #: RunResources fields the node reads when the run has them.
    USES: ClassVar[tuple[str, ...]] = ()
    #: (fewest, most) children; None = no upper bound.
    CHILDREN: ClassVar[tuple[int, int | None]] = (0, 0)

    name: str
    feedback_message: str
    bindings: dict[str, Binding]
    resources: RunResources
    #: file:line:column of the element this node was loaded from ("" when built in code).
    source: str = ""
    #: the blackboard scope the node was built in (its SubTree instance's, or the root's).
    scope: Scope = ROOT_SCOPE

    @classmethod
    def port(cls, name: str) -> Port | None:
        """The declared port called ``name``, if any."""
        for port in cls.PORTS:
            if port.name == name:
                return port
        return None

    @classmethod
    def check(cls, literals: Mapping[str, Any], children: int) -> list[str]:
        """Problems the loader can see from a node's literal port values and child count (override to add)."""
        return []

    @classmethod
    def description(cls) -> str:
        """The first line of the class docstring: what the node does."""
        doc = (cls.__doc__ or "").strip()
        return doc.splitlines()[0].replace("``", "") if doc else ""

    def _bind_ports(self, bindings: Mapping[str, Binding] | None) -> None:
        self.bindings = dict(bindings or {})
        self.resources = RunResources()
        unknown = set(self.bindings) - {port.name for port in self.PORTS}
        if unknown:
            raise ValueError(f"{self.NODE_ID} has no port(s) {sorted(unknown)}")
        client = typing.cast(py_trees.behaviour.Behaviour, self).attach_blackboard_client(name=self.name)
        self._blackboard = client
        for port in self.PORTS:
            binding = self.bindings.get(port.name)
            if not isinstance(binding, Ref):
                continue
            if port.direction.reads:
                client.register_key(binding.key, access=Access.READ)
            if port.direction.writes:
                client.register_key(binding.key, access=Access.WRITE)

    def get_input(self, name: str) -> Any:
        """The current value of input port ``name``.

        Literals were converted when the tree was loaded. Blackboard strings are converted by the
        port's type on read, as BT.CPP does. An unbound optional port gives its default.

        Raises:
            InputUnavailable: the entry has not been written yet, or its text does not convert.
        """
        port = self.port(name)
        if port is None or not port.direction.reads:
            raise KeyError(f"{self.NODE_ID} declares no input port {name!r}")
        binding = self.bindings.get(name)
        if binding is None:
            # A text default means what the same text would mean in a tree file.
            if isinstance(port.default, str) and port.port_type is not None and port.type is not str:
                return port.convert(port.default)
            return port.default
        if isinstance(binding, Literal):
            return binding.value
        if not self._blackboard.exists(binding.key):
            raise InputUnavailable(f"input '{name}' reads {binding.describe()}, which nothing has written yet")
        value = self._blackboard.get(binding.key)
        try:
            if isinstance(value, str) and port.port_type is not None and port.type is not str:
                return port.convert(value)
            return port.validate(value)
        except PortError as error:
            raise InputUnavailable(f"input '{name}' reads {binding.describe()} = {error}") from None

    def set_output(self, name: str, value: Any) -> None:
        """Write ``value`` to the blackboard entry bound to output port ``name`` (no-op when unbound)."""
        port = self.port(name)
        if port is None or not port.direction.writes:
            raise KeyError(f"{self.NODE_ID} declares no output port {name!r}")
        binding = self.bindings.get(name)
        if isinstance(binding, Ref):
            self._blackboard.set(binding.key, value, overwrite=True)

    def write_entry(self, entry: Ref, value: Any) -> None:
        """Write ``value`` to an entry chosen while running (SetBlackboard's ``output_key``)."""
        if not self._blackboard.is_registered(entry.key, access=Access.WRITE):
            self._blackboard.register_key(entry.key, access=Access.WRITE)
        self._blackboard.set(entry.key, value, overwrite=True)

    def summary(self) -> str:
        """One line on what the node produced in its last run ("" for nothing to say); override to add."""
        return ""

    def trace_fields(self) -> dict[str, Any]:
        """Machine-readable fields added to the trace record of the node's last finish; override to add."""
        return {}

    def input_failed(self, message: str) -> None:
        """Called when the node fails because an input could not be read (override to record it)."""

    def _take_resources(self, kwargs: Mapping[str, Any]) -> None:
        given = kwargs.get("resources")
        if given is None:
            # Resources passed one by one (``tree.setup(clock=...)``), as py_trees' own setup does.
            given = RunResources.from_mapping({k: v for k, v in kwargs.items() if k in RunResources.names()})
        if not isinstance(given, RunResources):
            raise TypeError(f"{self.NODE_ID} '{self.name}': setup(resources=...) takes a RunResources")
        missing = sorted(set(self.REQUIRES) - given.provided())
        if missing:
            raise RuntimeError(
                f"{self.NODE_ID} '{self.name}'{' at ' + self.source if self.source else ''} needs "
                f"{', '.join(missing)}, which this run does not provide"
            )
        self.resources = given


class Leaf(PortedNode, py_trees.behaviour.Behaviour):
    """Base of actions and conditions."""

    CHILDREN = (0, 0)

    def __init__(self, name: str, bindings: Mapping[str, Binding] | None = None):
        py_trees.behaviour.Behaviour.__init__(self, name)
        self._bind_ports(bindings)

    def setup(self, **kwargs: Any) -> None:
        """Take the resources this node REQUIRES from the tree's setup arguments."""
        self._take_resources(kwargs)

    def tick(self) -> Iterator[py_trees.behaviour.Behaviour]:
        """py_trees' tick, turning an unreadable input into FAILURE with its reason."""
        try:
            yield from super().tick()
        except InputUnavailable as error:
            yield from _fail_on_input(self, error)


class Action(Leaf):
    """An action leaf: does something, possibly over many ticks."""

    KIND = NodeKind.ACTION


class Condition(Leaf):
    """A condition leaf: answers SUCCESS or FAILURE within the tick, never RUNNING."""

    KIND = NodeKind.CONDITION


class _Flow(PortedNode):
    """What controls and decorators share: :meth:`decide` drives the children, halting resets them."""

    def setup(self, **kwargs: Any) -> None:
        """Take the resources this node REQUIRES from the tree's setup arguments."""
        self._take_resources(kwargs)

    @abc.abstractmethod
    def decide(self) -> typing.Generator[py_trees.behaviour.Behaviour, None, Status]:
        """Tick children as the node's semantics say and return its status."""

    def on_halt(self) -> None:
        """Reset internal state when halted (override where BT.CPP's halt() does)."""

    def emit_wake_up_signal(self) -> None:
        """Ask to be ticked again within this control period (see :func:`emit_wake_up_signal`)."""
        emit_wake_up_signal(typing.cast(py_trees.behaviour.Behaviour, self))

    def reset_children(self) -> None:
        """BT.CPP's resetChildren: halt running children, mark all idle."""
        for child in typing.cast(py_trees.behaviour.Behaviour, self).children:
            reset(child)

    def tick(self) -> Iterator[py_trees.behaviour.Behaviour]:
        """Run :meth:`decide` and settle this node's status."""
        node = typing.cast(py_trees.behaviour.Behaviour, self)
        if node.status != Status.RUNNING:
            node.initialise()
        try:
            status = yield from self.decide()
        except InputUnavailable as error:
            yield from _fail_on_input(node, error)
            return
        if status != Status.RUNNING:
            node.stop(status)
        node.status = status
        yield node

    def stop(self, new_status: Status = Status.INVALID) -> None:
        """Finish (SUCCESS/FAILURE) or halt (INVALID): halting halts the children too."""
        node = typing.cast(py_trees.behaviour.Behaviour, self)
        if new_status == Status.INVALID:
            self.reset_children()
            self.on_halt()
        node.terminate(new_status)
        node.status = new_status


class Control(_Flow, py_trees.composites.Composite):
    """Base of BT.CPP control nodes: subclasses implement :meth:`decide`, a generator over child ticks.

    ``decide`` ticks children with ``status = yield from self.tick_child(child)`` and returns the
    control's new status. Halting a running control (``stop(INVALID)``) halts its children and
    calls :meth:`on_halt`.
    """

    KIND = NodeKind.CONTROL
    CHILDREN: ClassVar[tuple[int, int | None]] = (1, None)

    def __init__(
        self,
        name: str,
        bindings: Mapping[str, Binding] | None = None,
        children: Sequence[py_trees.behaviour.Behaviour] = (),
    ):
        py_trees.composites.Composite.__init__(self, name, list(children))
        self._bind_ports(bindings)

    def tick_child(
        self, child: py_trees.behaviour.Behaviour
    ) -> typing.Generator[py_trees.behaviour.Behaviour, None, Status]:
        """Tick one child (BT.CPP's executeTick) and return its new status (a TreeError if it is INVALID)."""
        self.current_child = child
        yield from child.tick()
        return check_ticked(child)


class Decorator(_Flow, py_trees.decorators.Decorator):
    """Base of BT.CPP decorators: subclasses implement :meth:`decide` over their one child."""

    KIND = NodeKind.DECORATOR
    CHILDREN = (1, 1)

    def __init__(
        self,
        name: str,
        bindings: Mapping[str, Binding] | None = None,
        children: Sequence[py_trees.behaviour.Behaviour] = (),
    ):
        if len(children) != 1:
            raise ValueError(f"{self.NODE_ID} takes exactly one child, not {len(children)}")
        py_trees.decorators.Decorator.__init__(self, name=name, child=children[0])
        self._bind_ports(bindings)

    def update(self) -> Status:
        """Unused: a decorator's logic lives in :meth:`decide`."""
        return self.status

    def tick_child(self) -> typing.Generator[py_trees.behaviour.Behaviour, None, Status]:
        """Tick the child and return its new status (a TreeError if it is INVALID)."""
        yield from self.decorated.tick()
        return check_ticked(self.decorated)

    def reset_child(self) -> None:
        """BT.CPP's resetChild."""
        reset(self.decorated)
