"""Tree ports: what a node declares it reads and writes, and how tree-file text becomes typed values.

A port is BehaviorTree.CPP's idea: a named, typed, directed attribute of a node. In a tree file a
port is bound either to a blackboard entry (``goal="{goal}"``) or to a literal
(``msec="300"``, ``pose="1.5;-2;0.3"``), which is converted by the port's type when the tree is
loaded, so a bad literal is refused before anything runs. Strings read from the blackboard (as
``SetBlackboard`` writes them, or ``--bb key=value`` on the command line) are converted on read,
as BT.CPP does.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from autotrans.interfaces import Pose2D


class PortError(ValueError):
    """A literal that does not convert to its port's type."""


class Direction(enum.Enum):
    """Which way data flows through a port (BT.CPP's input_port / output_port / inout_port)."""

    INPUT = "input"
    OUTPUT = "output"
    INOUT = "inout"

    @property
    def reads(self) -> bool:
        """Whether the node reads this port."""
        return self is not Direction.OUTPUT

    @property
    def writes(self) -> bool:
        """Whether the node writes this port."""
        return self is not Direction.INPUT


@dataclass(frozen=True)
class PortType:
    """A port's value type: its name in tree files and models, and its text conversion."""

    name: str
    python_type: type
    parse: Callable[[str], Any]
    example: str

    def convert(self, text: str) -> Any:
        """Convert tree-file text to a value of this type.

        Raises:
            PortError: when the text is not a valid value.
        """
        try:
            return self.parse(text)
        except (ValueError, TypeError) as error:
            raise PortError(f"{text!r} is not {self.describe()} ({error})") from None

    def describe(self) -> str:
        """How this type is written, for error messages."""
        return f"{article(self.name)} {self.name} such as {self.example!r}"


def article(word: str) -> str:
    """'a' or 'an', as English puts it before ``word`` (by its first letter: 'an int', 'a Pose2D')."""
    return "an" if word[:1].lower() in "aeiou" and word[:1] else "a"


def _ascii_number(text: str) -> str:
    # Python's int() and float() take any Unicode digits ('٣'); BT.CPP's from_chars takes ASCII only.
    if not text.isascii():
        raise ValueError("write the number with ASCII digits")
    return text


def _parse_float(text: str) -> float:
    value = float(_ascii_number(text.strip()))
    if not math.isfinite(value):
        raise ValueError("not a finite number")
    return value


def _parse_int(text: str) -> int:
    stripped = _ascii_number(text.strip())
    if not stripped.lstrip("+-").isdigit():
        raise ValueError("not a whole number")
    return int(stripped)


def _parse_bool(text: str) -> bool:
    lowered = text.strip().lower()
    if lowered in ("true", "1"):
        return True
    if lowered in ("false", "0"):
        return False
    raise ValueError("write true or false")


def _parse_pose2d(text: str) -> Pose2D:
    # BT.CPP writes composite values as fields separated by ';'.
    parts = [part.strip() for part in text.split(";")]
    if len(parts) not in (2, 3):
        raise ValueError("write x;y;yaw (yaw may be left out)")
    values = [_parse_float(part) for part in parts]
    return Pose2D(*values)


def _parse_str(text: str) -> str:
    return text


FLOAT = PortType("float", float, _parse_float, "0.5")
INT = PortType("int", int, _parse_int, "3")
BOOL = PortType("bool", bool, _parse_bool, "true")
STR = PortType("str", str, _parse_str, "floor")
POSE2D = PortType("Pose2D", Pose2D, _parse_pose2d, "1.5;-2.0;0.3")

_TYPES_BY_PYTHON: dict[type, PortType] = {t.python_type: t for t in (FLOAT, INT, BOOL, STR, POSE2D)}


def register_port_type(port_type: PortType) -> None:
    """Make a composite type usable in ports (its python type becomes a valid ``Port.type``)."""
    _TYPES_BY_PYTHON[port_type.python_type] = port_type


def port_type_of(python_type: type) -> PortType | None:
    """The PortType that converts text to ``python_type``, or None when values pass through as objects."""
    return _TYPES_BY_PYTHON.get(python_type)


@dataclass(frozen=True)
class Port:
    """One declared port of a node.

    Attributes:
        name: the attribute name in tree files.
        direction: input, output or inout.
        type: the Python type of the value. Types with a text form (float, int, bool, str,
            Pose2D) accept literals; others (a point cloud, a list of grasps) only travel
            through the blackboard.
        default: the value (for inputs) or the blackboard reference (for outputs, e.g. ``"{grasp}"``)
            used when the tree leaves the port unbound. A string default of an input is converted
            by the type like a literal.
        required: whether the tree must bind the port.
        description: one line for ``autotrans nodes`` and Groot2's palette.
        minimum: the smallest value a number may take (0 for BT.CPP's unsigned ports such as
            Sleep's ``msec``), or None.
    """

    name: str
    direction: Direction
    type: type
    default: Any = None
    required: bool = False
    description: str = ""
    minimum: float | None = None

    @property
    def port_type(self) -> PortType | None:
        """The text conversion of this port's type, if it has one."""
        return port_type_of(self.type)

    @property
    def type_name(self) -> str:
        """The type's name as shown in models and listings."""
        port_type = self.port_type
        return port_type.name if port_type else self.type.__name__

    def convert(self, text: str) -> Any:
        """Convert literal text by this port's type.

        Raises:
            PortError: when the type has no text form or the text is not valid.
        """
        port_type = self.port_type
        if port_type is None:
            raise PortError(
                f"{article(self.type.__name__)} {self.type.__name__} cannot be written as text; bind it to a "
                f"blackboard entry such as {{{self.name}}}"
            )
        return self.validate(port_type.convert(text), text)

    def validate(self, value: Any, text: str | None = None) -> Any:
        """``value`` itself when this port accepts it.

        Raises:
            PortError: a number below the port's minimum.
        """
        if self.minimum is not None and isinstance(value, (int, float)) and value < self.minimum:
            shown = repr(text) if text is not None else repr(value)
            raise PortError(f"{shown} is below {self.minimum:g}; {self.name} cannot be negative")
        return value


def input_port(
    name: str,
    type: type,
    *,
    default: Any = None,
    required: bool = False,
    description: str = "",
    minimum: float | None = None,
) -> Port:
    """Declare an input port."""
    return Port(name, Direction.INPUT, type, default, required, description, minimum)


def output_port(name: str, type: type, *, default: Any = None, required: bool = False, description: str = "") -> Port:
    """Declare an output port; ``default`` is a blackboard reference such as ``"{grasp}"``."""
    return Port(name, Direction.OUTPUT, type, default, required, description)


def inout_port(name: str, type: type, *, default: Any = None, required: bool = False, description: str = "") -> Port:
    """Declare a port the node both reads and writes."""
    return Port(name, Direction.INOUT, type, default, required, description)


# --------------------------------------------------------------------------------------------------
# Bindings: what a loaded tree connects each port to
# --------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Literal:
    """A port bound to a constant value (already converted by the port's type)."""

    value: Any
    text: str

    def __str__(self) -> str:
        return self.text


@dataclass(frozen=True)
class Ref:
    """A port bound to a blackboard entry.

    Attributes:
        key: the entry's key in py_trees' (process-global) blackboard. Entries of a SubTree
            instance live under a scope key (``/@3/``) that no user key can spell.
        name: the entry's name as tree files write it, in the scope that holds it.
        scope: the path of the SubTree instance that holds it ("" for the root scope).
    """

    key: str
    name: str = ""
    scope: str = ""

    def __str__(self) -> str:
        return "{" + (self.name or self.key.removeprefix("/")) + "}"

    def describe(self) -> str:
        """The entry as messages name it: ``{msg}``, or ``{msg} of SubTree instance 'pick'``."""
        return f"{self} of SubTree instance '{self.scope}'" if self.scope else str(self)

    @property
    def user_key(self) -> str:
        """The entry as traces and snapshots show it: ``msg`` at the root, ``pick:msg`` in a SubTree."""
        name = self.name or self.key.removeprefix("/")
        return f"{self.scope}:{name}" if self.scope else name


Binding = Literal | Ref


class Scope:
    """One blackboard of BT.CPP's tree of blackboards: the root's, or a SubTree instance's.

    A key resolves to this scope's own entry unless the SubTree remapped it to an entry of the
    parent, ``_autoremap`` hands it to the parent (keys starting with '_' stay private), or it
    starts with '@' (the root scope's entry). Resolution happens when the tree is built, except
    for SetBlackboard's ``output_key``, whose entry name is only known while it runs.

    Args:
        prefix: the py_trees key prefix of this scope's own entries: "/" for the root, "/@<n>/"
            for a SubTree instance. User keys never start with '@' (``{@k}`` means the root's
            ``k``), so no user key can reach into a scope.
        path: the instance path (names joined by '/'), "" for the root.
        parent: the enclosing scope.
        remaps: this scope's keys that name entries of the parent.
        autoremap: whether unmapped, non-private keys are the parent's entries.
    """

    def __init__(
        self,
        prefix: str = "/",
        path: str = "",
        parent: Scope | None = None,
        remaps: dict[str, Ref] | None = None,
        autoremap: bool = False,
    ):
        self.prefix = prefix
        self.path = path
        self.parent = parent
        self.remaps = dict(remaps or {})
        self.autoremap = autoremap

    @property
    def root(self) -> Scope:
        """The root scope."""
        scope = self
        while scope.parent is not None:
            scope = scope.parent
        return scope

    def resolve(self, key: str) -> Ref:
        """The entry that ``key`` names in this scope (iteratively: scopes may nest deeply)."""
        scope: Scope = self
        while True:
            if key.startswith("@"):
                scope, key = scope.root, key[1:]
                continue
            if key in scope.remaps:
                return scope.remaps[key]
            if scope.autoremap and scope.parent is not None and not key.startswith("_"):
                scope = scope.parent
                continue
            return Ref(scope.prefix + key, key, scope.path)


ROOT_SCOPE = Scope()
"""The scope of nodes built outside a tree file (autotrans.testing.make_node): root entries only."""


def parse_reference(text: str) -> str | None:
    """The key inside a ``{key}`` reference, or None when the text is a literal."""
    stripped = text.strip()
    if len(stripped) >= 2 and stripped[0] == "{" and stripped[-1] == "}":
        return stripped[1:-1].strip()
    return None
