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
        return f"a {self.name} such as {self.example!r}"


def _parse_float(text: str) -> float:
    value = float(text.strip())
    if not math.isfinite(value):
        raise ValueError("not a finite number")
    return value


def _parse_int(text: str) -> int:
    stripped = text.strip()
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
        key_name: the port names a blackboard entry, so a plain literal such as ``goal`` means
            the entry ``{goal}`` (BT.CPP's SetBlackboard ``output_key``).
    """

    name: str
    direction: Direction
    type: type
    default: Any = None
    required: bool = False
    description: str = ""
    key_name: bool = False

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
                f"a {self.type.__name__} cannot be written as text; bind it to a blackboard entry "
                f"such as {{{self.name}}}"
            )
        return port_type.convert(text)


def input_port(name: str, type: type, *, default: Any = None, required: bool = False, description: str = "") -> Port:
    """Declare an input port."""
    return Port(name, Direction.INPUT, type, default, required, description)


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
    """A port bound to a blackboard entry, by its absolute key (``/scope/key``)."""

    key: str

    def __str__(self) -> str:
        # Root-scope keys print as the tree file wrote them; subtree keys keep their scope path.
        return "{" + self.key.removeprefix("/") + "}"


Binding = Literal | Ref


def parse_reference(text: str) -> str | None:
    """The key inside a ``{key}`` reference, or None when the text is a literal."""
    stripped = text.strip()
    if len(stripped) >= 2 and stripped[0] == "{" and stripped[-1] == "}":
        return stripped[1:-1].strip()
    return None
