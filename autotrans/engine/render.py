"""Render a loaded tree as text (ascii / unicode), dot, svg or png.

Text and dot come from py_trees' own renderers (dot through pydot, which needs no Graphviz
binary); each dot node's label is replaced with the node's BT.CPP ID, its name when it has one of
its own, and its port bindings. svg and png need Graphviz's ``dot`` program.
"""

from __future__ import annotations

import shutil
import typing

import py_trees
import pydot
from py_trees.common import Status

from autotrans.errors import InputError

FORMATS = ("text", "unicode", "dot", "svg", "png")


def node_id(node: py_trees.behaviour.Behaviour) -> str:
    """The BT.CPP ID of a loaded node (``SubTree X`` for a subtree instance)."""
    subtree_id = getattr(node, "subtree_id", None)
    if subtree_id is not None:
        return f"SubTree {subtree_id}"
    return getattr(node, "NODE_ID", "") or type(node).__name__


def node_label(node: py_trees.behaviour.Behaviour, separator: str = "\n") -> str:
    """ID, name (when it is not the ID) and ``port=binding`` entries of one node."""
    identity = node_id(node)
    parts = [identity]
    if node.name != identity.split(" ")[-1]:
        parts.append(f'"{node.name}"')
    for port, binding in getattr(node, "bindings", {}).items():
        parts.append(f"{port}={binding}")
    for port, text in getattr(node, "remapping", {}).items():
        parts.append(f"{port}={text}")
    return separator.join(parts)


# Shapes and colours as py_trees draws its own composites, by what each BT.CPP control does.
_STYLE = {
    "Sequence": ("box", "orange"),
    "SequenceWithMemory": ("box", "orange"),
    "ReactiveSequence": ("box", "orange"),
    "Fallback": ("octagon", "cyan"),
    "ReactiveFallback": ("octagon", "cyan"),
    "IfThenElse": ("octagon", "cyan"),
    "WhileDoElse": ("octagon", "cyan"),
    "Parallel": ("parallelogram", "gold"),
}


def _preorder(node: py_trees.behaviour.Behaviour) -> list[py_trees.behaviour.Behaviour]:
    # The order py_trees.display.dot_tree adds nodes in: a node, then each child's subtree in turn.
    order = [node]
    for child in node.children:
        order.extend(_preorder(child))
    return order


def _dot_graph(root: py_trees.behaviour.Behaviour, name: str) -> pydot.Dot:
    graph = py_trees.display.dot_tree(root)
    graph.set_name(name)
    # set_node_defaults() and friends are stored as pseudo-nodes named node/edge/graph.
    drawn = [n for n in graph.get_nodes() if n.get_name().strip('"') not in ("node", "edge", "graph")]
    for dot_node, behaviour in zip(drawn, _preorder(root), strict=True):
        dot_node.set("label", node_label(behaviour))
        style = _STYLE.get(getattr(behaviour, "NODE_ID", ""))
        if style is not None:
            dot_node.set("shape", style[0])
            dot_node.set("fillcolor", style[1])
    return graph


def to_dot(root: py_trees.behaviour.Behaviour, name: str = "tree") -> str:
    """The tree as a Graphviz dot document with BT.CPP labels."""
    return str(_dot_graph(root, name).to_string())


_STATUS_MARK = {
    Status.SUCCESS: ("[+]", "✔"),
    Status.FAILURE: ("[x]", "✕"),
    Status.RUNNING: ("[*]", "*"),
    Status.INVALID: ("", ""),
}


def to_text(root: py_trees.behaviour.Behaviour, unicode: bool = False, show_status: bool = False) -> str:
    """The tree as indented text, one node a line: ID, name and port bindings (and status when asked)."""
    branch, last, pipe, blank = ("├── ", "└── ", "│   ", "    ") if unicode else ("|-- ", "`-- ", "|   ", "    ")
    lines: list[str] = []

    def walk(node: py_trees.behaviour.Behaviour, prefix: str, connector: str, child_prefix: str) -> None:
        text = node_label(node, separator=" ")
        if show_status and node.status != Status.INVALID:
            mark = _STATUS_MARK[node.status][1 if unicode else 0]
            text += f"  {mark} {node.status.value}"
            if node.feedback_message:
                text += f" ({node.feedback_message})"
        lines.append(prefix + connector + text)
        for index, child in enumerate(node.children):
            final = index == len(node.children) - 1
            walk(child, prefix + child_prefix, last if final else branch, blank if final else pipe)

    walk(root, "", "", "")
    return "\n".join(lines) + "\n"


def render(root: py_trees.behaviour.Behaviour, fmt: str, name: str = "tree") -> str | bytes:
    """The tree in ``fmt`` (one of FORMATS): text for text/unicode/dot, bytes for svg/png.

    Raises:
        InputError: for an unknown format, or svg/png without Graphviz's dot program.
    """
    if fmt == "text":
        return to_text(root)
    if fmt == "unicode":
        return to_text(root, unicode=True)
    if fmt == "dot":
        return to_dot(root, name)
    if fmt in ("svg", "png"):
        if shutil.which("dot") is None:
            raise InputError(
                f"--format {fmt} needs Graphviz's `dot` program, which is not on PATH; install "
                f"Graphviz (e.g. `apt-get install graphviz`) or use --format dot"
            )
        # pydot types create() as str; with a binary format it returns bytes.
        return typing.cast(bytes, _dot_graph(root, name).create(prog="dot", format=fmt))
    raise InputError(f"--format {fmt!r}: choose one of {', '.join(FORMATS)}")
