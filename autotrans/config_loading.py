"""Building a run's configuration: defaults, then a TOML file, then ``section.key=value`` overrides.

``load`` is what the command line calls; ``set_value`` changes one key from its text form;
``describe`` and ``to_toml`` give the configuration's text form (``autotrans config``). Every refusal is
an ``InputError`` with one line naming the file (or the ``--set``), the key, the value and the fix:
unknown keys, sections given as values (and the reverse), wrong types, non-finite numbers (``nan``
and ``inf`` would pass every bound check and then hang or poison a run), values out of bounds or not
among the choices, and values of different keys that cannot hold together.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
import types
import typing
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from autotrans.config import Config
from autotrans.errors import InputError


def load(config_file: str | Path | None = None, overrides: Sequence[str] = ()) -> Config:
    """Build a configuration from the defaults, an optional TOML file and ``section.key=value`` overrides.

    Args:
        config_file: a TOML file whose tables are sections, or None.
        overrides: ``section.key=value`` texts, applied in order after the file; values in TOML syntax
            (a bare word is a string).

    Returns:
        The configuration.

    Raises:
        InputError: on an unreadable file, an unknown key, a wrong type, a non-finite number, a value out of
            range, or values that cannot hold together.
    """
    config = Config()
    if config_file is not None:
        path = Path(config_file)
        try:
            data = tomllib.loads(path.read_text(encoding="utf-8"))
        except OSError as error:
            raise InputError(f"{path}: cannot read the config file ({error.strerror}); check the path") from None
        except tomllib.TOMLDecodeError as error:
            raise InputError(f"{path}: not valid TOML ({error}); fix the syntax") from None
        config = apply_table(config, data, origin=str(path))
    for override in overrides:
        key, sep, text = override.partition("=")
        if not sep or not key.strip():
            raise InputError(f"--set {override!r}: expected section.key=value, e.g. --set engine.tick_rate_hz=20")
        config = set_value(config, key.strip(), text.strip(), origin=f"--set {override}")
    problems = consistency_problems(config)
    if problems:
        raise InputError(problems)
    return config


def consistency_problems(config: Config) -> list[str]:
    """Values of different keys that cannot hold together, one line each."""
    problems = []
    gripper = config.gripper
    pad_thickness = gripper.pad_size[1]
    if pad_thickness >= gripper.finger_width:
        problems.append(
            f"config: gripper.pad_size's thickness {pad_thickness:g} is not below gripper.finger_width = "
            f"{gripper.finger_width:g}; the pad is part of the finger, so make it thinner or the finger wider"
        )
    if config.grasping.min_width >= gripper.max_width:
        problems.append(
            f"config: grasping.min_width = {config.grasping.min_width:g} is not below gripper.max_width = "
            f"{gripper.max_width:g}; the narrowest grasp must be narrower than the widest opening"
        )
    return problems


def set_value(config: Any, dotted_key: str, text: str, origin: str, prefix: str = "") -> Any:
    """A copy of ``config`` (a Config or one of its sections) with ``dotted_key`` set from its text form.

    Args:
        config: the configuration or section to change.
        dotted_key: ``section.key`` relative to ``config``.
        text: the value in TOML syntax; a bare word is a string.
        origin: where the value comes from, for messages (``--set engine.tick_rate_hz=20``).
        prefix: the dotted path of ``config`` itself, for messages.

    Raises:
        InputError: on an unknown key, a wrong type, a non-finite number or a value out of range.
    """
    head, _, rest = dotted_key.partition(".")
    name = f"{prefix}{head}"
    fields = {f.name: f for f in dataclasses.fields(config)}
    if head not in fields:
        raise InputError(f"{origin}: unknown key {name!r}; known here: {', '.join(fields)}")
    current = getattr(config, head)
    if dataclasses.is_dataclass(current):
        if not rest:
            raise InputError(
                f"{origin}: {name!r} is a section; name one of its keys, e.g. {name}."
                f"{dataclasses.fields(current)[0].name}"
            )
        return dataclasses.replace(config, **{head: set_value(current, rest, text, origin, f"{name}.")})
    if rest:
        raise InputError(f"{origin}: {name!r} is a value, not a section; drop '.{rest}'")
    value = _parse_text(typing.get_type_hints(type(config))[head], name, text, origin)
    return dataclasses.replace(config, **{head: _checked(fields[head], value, origin, name)})


def apply_table(config: Any, data: dict[str, Any], origin: str, prefix: str = "") -> Any:
    """A copy of ``config`` with the keys of a parsed TOML table applied (tables are sections).

    Raises:
        InputError: on an unknown key, a table where a value belongs (or the reverse), a wrong type, a
            non-finite number or a value out of range.
    """
    fields = {f.name: f for f in dataclasses.fields(config)}
    hints = typing.get_type_hints(type(config))
    changes: dict[str, Any] = {}
    for key, value in data.items():
        name = f"{prefix}{key}"
        if key not in fields:
            raise InputError(f"{origin}: unknown key {name!r}; known here: {', '.join(fields)}")
        current = getattr(config, key)
        if dataclasses.is_dataclass(current):
            if not isinstance(value, dict):
                raise InputError(f"{origin}: {name!r} is a section; write it as a [{name}] table")
            changes[key] = apply_table(current, value, origin, f"{name}.")
        else:
            if isinstance(value, dict):
                raise InputError(f"{origin}: {name!r} is a value, not a section")
            changes[key] = _checked(fields[key], _coerce(hints[key], name, value, origin), origin, name)
    return dataclasses.replace(config, **changes)


def _parse_text(kind: Any, name: str, text: str, origin: str) -> Any:
    """Parse a ``--set`` value: TOML syntax if it parses, else a bare string."""
    try:
        value = tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        value = text
    return _coerce(kind, name, value, origin)


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _finite(value: float, name: str, origin: str) -> float:
    if not math.isfinite(value):
        raise InputError(f"{origin}: {name} = {value!r} is not a finite number; give a finite value")
    return float(value)


def _coerce(kind: Any, name: str, value: Any, origin: str) -> Any:
    origin_type = typing.get_origin(kind)
    if kind is bool:
        if isinstance(value, bool):
            return value
        raise InputError(f"{origin}: {name} must be true or false, not {value!r}")
    if kind is int:
        if isinstance(value, int) and not isinstance(value, bool):
            return value
        raise InputError(f"{origin}: {name} must be a whole number, not {value!r}")
    if kind is float:
        if _is_number(value):
            return _finite(value, name, origin)
        raise InputError(f"{origin}: {name} must be a number, not {value!r}")
    if kind is str:
        if isinstance(value, str):
            return value
        raise InputError(f"{origin}: {name} must be a string, not {value!r}")
    if origin_type is tuple:
        args = typing.get_args(kind)
        if not isinstance(value, (list, tuple)):
            raise InputError(f"{origin}: {name} must be a list like [1.0, 2.0], not {value!r}")
        element = args[0]
        if len(args) == 2 and args[1] is Ellipsis:
            types_ = [element] * len(value)
        else:
            if len(value) != len(args):
                raise InputError(f"{origin}: {name} must have {len(args)} values, not {len(value)}")
            types_ = list(args)
        out: list[Any] = []
        for item, item_type in zip(value, types_, strict=True):
            if item_type is float and _is_number(item):
                out.append(_finite(item, name, origin))
            elif item_type is int and isinstance(item, int) and not isinstance(item, bool):
                out.append(item)
            elif item_type is str and isinstance(item, str):
                out.append(item)
            else:
                raise InputError(f"{origin}: {name} holds {item!r}, which is not a {item_type.__name__}")
        return tuple(out)
    if isinstance(kind, types.UnionType) or origin_type is typing.Union:
        raise TypeError(f"config field {name} uses a union type; give it one type")
    raise TypeError(f"config field {name} has unsupported type {kind!r}")


def _checked(f: dataclasses.Field[Any], value: Any, origin: str, name: str) -> Any:
    meta = f.metadata
    numbers = value if isinstance(value, tuple) else (value,)
    for number in numbers:
        if _is_number(number):
            if "min" in meta and number < meta["min"]:
                raise InputError(f"{origin}: {name} = {number!r} is below its minimum {meta['min']}")
            if "max" in meta and number > meta["max"]:
                raise InputError(f"{origin}: {name} = {number!r} is above its maximum {meta['max']}")
    if "choices" in meta and value not in meta["choices"]:
        choices = ", ".join(repr(c) for c in meta["choices"])
        raise InputError(f"{origin}: {name} = {value!r} is not one of {choices}")
    return value


def describe(config: Any | None = None, prefix: str = "") -> list[tuple[str, Any, str]]:
    """Every key of the configuration as (dotted key, value, help), in declaration order."""
    config = Config() if config is None else config
    rows: list[tuple[str, Any, str]] = []
    for f in dataclasses.fields(config):
        value = getattr(config, f.name)
        if dataclasses.is_dataclass(value):
            rows.extend(describe(value, f"{prefix}{f.name}."))
        else:
            rows.append((f"{prefix}{f.name}", value, f.metadata.get("help", "")))
    return rows


def to_toml(config: Any | None = None) -> str:
    """The configuration as a TOML document with each key's help as a comment."""
    config = Config() if config is None else config
    lines: list[str] = []

    def emit(obj: Any, table: str) -> None:
        scalars = [f for f in dataclasses.fields(obj) if not dataclasses.is_dataclass(getattr(obj, f.name))]
        if scalars and table:
            lines.append(f"[{table}]")
        for f in scalars:
            if f.metadata.get("help"):
                lines.append(f"# {f.metadata['help']}")
            lines.append(f"{f.name} = {_toml_value(getattr(obj, f.name))}")
        if scalars:
            lines.append("")
        for f in dataclasses.fields(obj):
            value = getattr(obj, f.name)
            if dataclasses.is_dataclass(value):
                emit(value, f"{table}.{f.name}" if table else f.name)

    emit(config, "")
    return "\n".join(lines)


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, tuple):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    return repr(value)
