"""The node registry: every node type a tree file may use, by its BehaviorTree.CPP ID.

The engine knows node types only through a :class:`Registry`. The default registry holds the BT.CPP
built-ins of ``autotrans.engine`` (controls, decorators, actions) and every concrete node class
found in the modules of ``autotrans.behaviours`` (a class is concrete when it sets ``NODE_ID``).
"""

from __future__ import annotations

import functools
import importlib
import inspect
import pkgutil
from collections.abc import Iterable, Iterator
from dataclasses import dataclass

from autotrans.behaviours.base import NodeKind, PortedNode
from autotrans.behaviours.long_running import check_error_codes
from autotrans.behaviours.ports import Port
from autotrans.behaviours.resources import RunResources


@dataclass(frozen=True)
class NodeSpec:
    """What the loader needs to know of a node type."""

    node_id: str
    kind: NodeKind
    ports: tuple[Port, ...]
    factory: type[PortedNode]
    description: str
    children: tuple[int, int | None]
    requires: tuple[str, ...]
    builtin: bool
    #: run resources the node reads when present (``USES``), besides those it requires.
    uses: tuple[str, ...] = ()

    def port(self, name: str) -> Port | None:
        """The port called ``name``, if declared."""
        return self.factory.port(name)


class Registry:
    """Node types by ID."""

    def __init__(self) -> None:
        self._specs: dict[str, NodeSpec] = {}

    def register(self, cls: type[PortedNode], *, builtin: bool = False) -> type[PortedNode]:
        """Add a node class under its ``NODE_ID``.

        Raises:
            ValueError: when the class has no NODE_ID or another class already has it, when its ports
                clash, when REQUIRES or USES name something that is no run resource, or when its
                error codes are malformed.
        """
        if not cls.NODE_ID:
            raise ValueError(f"{cls.__qualname__} has no NODE_ID")
        known = self._specs.get(cls.NODE_ID)
        if known is not None and known.factory is not cls:
            raise ValueError(
                f"node ID {cls.NODE_ID!r} is taken by {known.factory.__module__}.{known.factory.__qualname__}"
            )
        names = [port.name for port in cls.PORTS]
        if len(set(names)) != len(names) or "name" in names or "ID" in names:
            raise ValueError(f"{cls.NODE_ID}: port names must be unique and not 'name' or 'ID'")
        unknown = sorted((set(cls.REQUIRES) | set(cls.USES)) - RunResources.names())
        if unknown:
            raise ValueError(
                f"{cls.NODE_ID}: REQUIRES/USES name {', '.join(unknown)}, which are no run resources "
                f"(known: {', '.join(sorted(RunResources.names()))})"
            )
        check_error_codes(cls)
        self._specs[cls.NODE_ID] = NodeSpec(
            cls.NODE_ID,
            cls.KIND,
            tuple(cls.PORTS),
            cls,
            cls.description(),
            cls.CHILDREN,
            tuple(cls.REQUIRES),
            builtin,
            tuple(cls.USES),
        )
        return cls

    def get(self, node_id: str) -> NodeSpec | None:
        """The spec of ``node_id``, or None."""
        return self._specs.get(node_id)

    def __contains__(self, node_id: object) -> bool:
        return node_id in self._specs

    def __iter__(self) -> Iterator[NodeSpec]:
        return iter(sorted(self._specs.values(), key=lambda spec: spec.node_id))

    def ids(self) -> list[str]:
        """Every registered ID, sorted."""
        return sorted(self._specs)


def node_classes(module_names: Iterable[str]) -> list[type[PortedNode]]:
    """The concrete node classes defined in the given modules."""
    classes: list[type[PortedNode]] = []
    for module_name in module_names:
        module = importlib.import_module(module_name)
        for _, obj in inspect.getmembers(module, inspect.isclass):
            if issubclass(obj, PortedNode) and obj.__module__ == module.__name__ and obj.NODE_ID:
                classes.append(obj)
    return classes


BUILTIN_MODULES = ("autotrans.engine.controls", "autotrans.engine.decorators", "autotrans.engine.actions")


def behaviour_modules() -> list[str]:
    """The modules of ``autotrans.behaviours`` (where task nodes live)."""
    package = importlib.import_module("autotrans.behaviours")
    prefix = f"{package.__name__}."
    return sorted(info.name for info in pkgutil.walk_packages(package.__path__, prefix=prefix))


@functools.cache
def default_registry() -> Registry:
    """The BT.CPP built-ins plus every node class of ``autotrans.behaviours``."""
    registry = Registry()
    for cls in node_classes(BUILTIN_MODULES):
        registry.register(cls, builtin=True)
    for cls in node_classes(behaviour_modules()):
        registry.register(cls)
    return registry
