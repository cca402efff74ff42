"""Load BehaviorTree.CPP v4 XML into py_trees: a documented subset, refused whole when anything is wrong.

What a file may hold (docs/trees.md has the full description; BT.CPP's src/xml_parsing.cpp is the
reference for what is accepted):

- ``<root BTCPP_format="4" [main_tree_to_execute="ID"]>`` with one or more
  ``<BehaviorTree ID="...">`` (exactly one child each; the ID may be left out when the file holds
  only one tree), ``<include path="..."/>`` (relative to the including file) and at most one
  ``<TreeNodesModel>``.
- Nodes in either form: ``<Sleep msec="300"/>`` or ``<Action ID="Sleep" msec="300"/>``; ``name``
  is optional and defaults to the ID. Attributes BT.CPP ignores (``_uid``, ``_fullpath``, anything
  that is not a valid port name) are ignored; its pre/post-condition scripts are refused.
- Port values: ``{key}`` (an entry of the current tree's blackboard scope), ``{=}`` (the entry
  named like the port), ``{@key}`` (the root scope), or a literal converted by the port's type.
- ``<SubTree ID="X" [name] [_autoremap="true"] port="{key}" other="literal"/>``: each instance
  gets its own blackboard scope (:class:`~autotrans.behaviours.ports.Scope`); its attributes
  remap the subtree's entries to the parent's entries or set its own entries to literals;
  ``_autoremap`` hands every other non-private entry to the parent.

Before anything runs, every tree in the file and its includes is checked, and all problems are
reported together, each with file:line:column: malformed XML, unknown node IDs (each named once,
with the closest known IDs), nodes of BT.CPP that autotrans does not support, missing required
ports, unknown ports, bad literals, scripts, a SubTree that includes itself, SubTree ports a
model declares mandatory but no instance maps, duplicate instance names, nesting deeper than
BT.CPP's 256 levels, a missing include, and a TreeNodesModel that contradicts the registry. No
check recurses, so no tree can reach Python's recursion limit while it is checked.
"""

from __future__ import annotations

import difflib
from collections.abc import Generator, Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import py_trees
from py_trees.common import Status

from autotrans.behaviours.base import Decorator, NodeKind, PortedNode
from autotrans.behaviours.ports import (
    ROOT_SCOPE,
    Binding,
    Direction,
    Literal,
    Port,
    PortError,
    Scope,
    article,
    parse_reference,
)
from autotrans.config import EngineConfig
from autotrans.engine.registry import NodeSpec, Registry, default_registry
from autotrans.engine.xmldoc import Element, parse_bytes, parse_file
from autotrans.errors import InputError

EXPLICIT_FORMS = {
    "Action": NodeKind.ACTION,
    "Condition": NodeKind.CONDITION,
    "Control": NodeKind.CONTROL,
    "Decorator": NodeKind.DECORATOR,
    "SubTree": NodeKind.SUBTREE,
}

#: BT.CPP nodes that autotrans deliberately does not provide, with the reason and the way out.
UNSUPPORTED: dict[str, str] = {
    "Script": "it runs code written in the tree file, and autotrans trees are data only; "
    "set entries with SetBlackboard",
    "ScriptCondition": "it evaluates code written in the tree file; write the check as a condition node",
    "Precondition": "it evaluates code written in the tree file; use IfThenElse with a condition node",
    "RunOnce": "BT.CPP's SKIPPED status has no py_trees equivalent",
    "AsyncSequence": "use Sequence (autotrans leaves never block, so there is nothing to interleave)",
    "AsyncFallback": "use Fallback (autotrans leaves never block, so there is nothing to interleave)",
    "ParallelAll": "use Parallel with success_count/failure_count",
    "Switch2": "it compares blackboard strings; use IfThenElse over condition nodes",
    "Switch3": "it compares blackboard strings; use IfThenElse over condition nodes",
    "Switch4": "it compares blackboard strings; use IfThenElse over condition nodes",
    "Switch5": "it compares blackboard strings; use IfThenElse over condition nodes",
    "Switch6": "it compares blackboard strings; use IfThenElse over condition nodes",
    "ManualSelector": "it needs a person at a terminal during the run",
    "UnsetBlackboard": "not provided; overwrite the entry with SetBlackboard instead",
    "LoopInt": "queue loops need BT.CPP's shared queues; use Repeat",
    "LoopDouble": "queue loops need BT.CPP's shared queues; use Repeat",
    "LoopString": "queue loops need BT.CPP's shared queues; use Repeat",
    "LoopBool": "queue loops need BT.CPP's shared queues; use Repeat",
    "WasEntryUpdated": "blackboard entry versions are not tracked",
    "SkipUnlessUpdated": "blackboard entry versions are not tracked",
    "WaitValueUpdate": "blackboard entry versions are not tracked",
    "TryCatch": "BT.CPP 4.10's TryCatch is not provided yet; a Fallback whose last child does the cleanup "
    "covers failure, but not the cleanup on halt that TryCatch adds",
    "SequenceStar": "that is the BT.CPP v3 name; write SequenceWithMemory",
    "SubTreePlus": "that is the BT.CPP v3 name; write SubTree (v4 remaps ports the same way)",
}


#: BT.CPP's limit on how deeply nodes nest (kMaxNestingDepth in xml_parsing.cpp).
MAX_DEPTH = 256

#: BT.CPP's pre- and post-condition attributes: scripts, which autotrans refuses.
SCRIPT_ATTRIBUTES = ("_failureIf", "_successIf", "_skipIf", "_while", "_onHalted", "_onFailure", "_onSuccess", "_post")

#: Characters BT.CPP does not allow in a port name (findForbiddenChar in basic_types.cpp).
_FORBIDDEN_IN_PORT_NAMES = set(" \t\n\r<>&\"'/\\:*?|.")


def _is_port_name(attr: str) -> bool:
    """BT.CPP's IsAllowedPortName, less the reserved names: other attributes are metadata it ignores."""
    return bool(attr) and attr[0].isascii() and attr[0].isalpha() and not (set(attr) & _FORBIDDEN_IN_PORT_NAMES)


class SubTreeNode(Decorator):
    """One instance of a SubTree: ticks the subtree's root and returns its status."""

    KIND = NodeKind.SUBTREE
    #: the scope's entries that the SubTree element (or its model's defaults) set to literals.
    initial_entries: dict[str, str]
    #: the instance's port settings as written (``msec="600"``, ``goal="{target}"``), for rendering.
    remapping: dict[str, str]

    def setup(self, **kwargs: Any) -> None:
        """Write the entries the instance sets to literals (BT.CPP does when it creates the tree)."""
        super().setup(**kwargs)
        for key, text in getattr(self, "initial_entries", {}).items():
            py_trees.blackboard.Blackboard.set(key, text)

    def decide(self) -> Generator[py_trees.behaviour.Behaviour, None, Status]:
        status = yield from self.tick_child()
        if status != Status.RUNNING:
            self.reset_child()
        return status


@dataclass
class TreeDef:
    """One ``<BehaviorTree>`` of a document."""

    tree_id: str
    element: Element
    description: str


@dataclass
class SubTreeModel:
    """A ``<SubTree>`` entry of a TreeNodesModel: declared ports, their defaults, and the port elements."""

    ports: dict[str, tuple[Direction, str | None]]
    elements: dict[str, Element] = field(default_factory=dict)


@dataclass
class TreeDocument:
    """A tree file with its includes, checked."""

    path: Path
    files: list[Path]
    trees: dict[str, TreeDef]
    main_tree_attr: str | None
    subtree_models: dict[str, SubTreeModel]

    def references(self) -> dict[str, set[str]]:
        """For each tree, the IDs of the trees its SubTree nodes instantiate."""
        return {
            tree_id: {el.attrs.get("ID", "") for el in _subtree_elements(tree.element)}
            for tree_id, tree in self.trees.items()
        }


@dataclass
class LoadedTree:
    """A built tree ready to run."""

    root: py_trees.behaviour.Behaviour
    tree_id: str
    document: TreeDocument
    requires: set[str] = field(default_factory=set)
    #: each SubTree instance's blackboard scope, by instance path ("pick", "pick/approach").
    scopes: dict[str, Scope] = field(default_factory=dict)

    def user_key(self, key: str) -> str:
        """A py_trees blackboard key as the tree's author knows it: ``goal``, or ``pick:goal`` in a SubTree."""
        for scope in self.scopes.values():
            if key.startswith(scope.prefix):
                return f"{scope.path}:{key[len(scope.prefix) :]}"
        return key.removeprefix("/")


def _subtree_elements(element: Element) -> Iterator[Element]:
    # Iterative, so no tree depth reaches Python's recursion limit.
    stack = list(reversed(element.children))
    while stack:
        child = stack.pop()
        if child.tag == "SubTree":
            yield child
        stack.extend(reversed(child.children))


# --------------------------------------------------------------------------------------------------
# Reading a document
# --------------------------------------------------------------------------------------------------


class _Problems:
    def __init__(self) -> None:
        self.lines: list[str] = []
        self.unknown: dict[str, list[Element]] = {}

    def add(self, element: Element | None, message: str, file: Path | None = None) -> None:
        place = element.place if element is not None else str(file)
        self.lines.append(f"{place}: {message}")

    def raise_if_any(self, registry: Registry, path: Path) -> None:
        lines = list(self.lines)
        for node_id, elements in self.unknown.items():
            first = elements[0]
            also = ""
            if len(elements) > 1:
                others = [str(el.line) if el.file == first.file else f"{el.file}:{el.line}" for el in elements[1:]]
                also = f" (also at line{'s' if len(others) > 1 else ''} {', '.join(others)})"
            close = difflib.get_close_matches(node_id, registry.ids(), n=3, cutoff=0.6)
            hint = f"; did you mean {' or '.join(repr(c) for c in close)}?" if close else ""
            lines.append(f"{first.place}: unknown node '{node_id}'{also}{hint}")
        if self.unknown:
            lines.append(
                f"{path}: autotrans knows these nodes: {', '.join(registry.ids())} "
                f"(`autotrans nodes` lists their ports)"
            )
        if lines:
            raise InputError(lines)


def read_document(
    path: str | Path, registry: Registry | None = None, config: EngineConfig | None = None, text: str | None = None
) -> TreeDocument:
    """Read and check a tree file and everything it includes.

    Args:
        path: the file; with ``text``, the name used in messages and the base for includes.
        registry: the node types (default: :func:`default_registry`).
        config: the engine's limits.
        text: the document itself, instead of reading ``path``.

    Raises:
        InputError: with every problem found, each naming file:line:column.
    """
    registry = registry or default_registry()
    config = config or EngineConfig()
    top = Path(path)
    problems = _Problems()
    trees: dict[str, TreeDef] = {}
    subtree_models: dict[str, SubTreeModel] = {}
    model_elements: list[Element] = []
    files: list[Path] = []
    main_tree_attr: str | None = None

    def read(file: Path, include: Element | None, chain: tuple[Path, ...]) -> None:
        nonlocal main_tree_attr
        resolved = file.resolve()
        if resolved in chain:
            problems.add(include, f"<include> of {file} includes itself again ({' -> '.join(p.name for p in chain)})")
            return
        if resolved in (f.resolve() for f in files):
            return
        if include is not None and not file.is_file():
            problems.add(
                include, f"included file {file} does not exist; fix the path (it is relative to {include.file.parent})"
            )
            return
        if include is None and text is not None:
            root = parse_bytes(text.encode("utf-8"), file)
        else:
            root = parse_file(file, config.max_tree_file_bytes)
        files.append(file)
        if root.tag != "root":
            problems.add(root, f'the top element is <{root.tag}>; a tree file starts with <root BTCPP_format="4">')
            return
        version = root.attrs.get("BTCPP_format")
        if version is not None and version.strip() != "4":
            problems.add(
                root, f'BTCPP_format="{version}": only version 4 files are supported; migrate the file to BT.CPP v4'
            )
        for attr in root.attrs:
            # Namespace declarations and namespaced attributes (xmlns:xsi, xsi:...) are XML's, not BT.CPP's.
            if attr not in ("BTCPP_format", "main_tree_to_execute") and attr != "xmlns" and ":" not in attr:
                problems.add(root, f"<root> has no attribute '{attr}'")
        if include is None:
            main_tree_attr = root.attrs.get("main_tree_to_execute")
        unnamed_allowed = sum(child.tag == "BehaviorTree" for child in root.children) == 1
        for child in root.children:
            if child.tag == "BehaviorTree":
                _read_tree(child, trees, registry, unnamed_allowed, problems)
            elif child.tag == "include":
                _read_include(child, file, chain + (resolved,), read, problems)
            elif child.tag == "TreeNodesModel":
                if any(m.file == child.file for m in model_elements):
                    problems.add(child, "a file may hold only one <TreeNodesModel>; merge them")
                model_elements.append(child)
            else:
                problems.add(
                    child,
                    f"<{child.tag}> cannot stand under <root>; expected <BehaviorTree>, <include> or <TreeNodesModel>",
                )

    read(top, None, ())
    if not trees and not problems.lines:
        problems.add(None, "the file defines no <BehaviorTree>", file=top)
    for model in model_elements:
        _check_model(model, registry, trees, subtree_models, problems)
    shallow = _check_depth(trees, problems)
    for tree in trees.values():
        if len(tree.element.children) == 1 and tree.tree_id in shallow:
            _check_node(tree.element.children[0], registry, trees, subtree_models, problems)
            _check_instance_names(tree, problems)
    _check_recursion(trees, problems)
    if not problems.lines:
        _check_instantiated_depth(trees, problems)
    problems.raise_if_any(registry, top)
    return TreeDocument(top, files, trees, main_tree_attr, subtree_models)


def _read_tree(
    element: Element, trees: dict[str, TreeDef], registry: Registry, unnamed_allowed: bool, problems: _Problems
) -> None:
    tree_id = element.attrs.get("ID", "").strip()
    if not tree_id:
        if not unnamed_allowed:
            problems.add(
                element,
                "<BehaviorTree> needs an ID attribute when a file holds several trees, "
                'e.g. <BehaviorTree ID="MainTree">',
            )
            return
        tree_id = "BehaviorTree_0"  # BT.CPP's name for a file's only, unnamed tree
    if tree_id in registry or tree_id in UNSUPPORTED or tree_id in EXPLICIT_FORMS:
        problems.add(
            element,
            f"BehaviorTree ID '{tree_id}' is the name of a node; BT.CPP refuses that too, so give the tree another ID",
        )
        return
    if tree_id in trees:
        problems.add(
            element,
            f"a second BehaviorTree with ID '{tree_id}' (the first is at "
            f"{trees[tree_id].element.place}); give each tree its own ID",
        )
        return
    for attr in element.attrs:
        if attr != "ID" and not attr.startswith("_"):
            problems.add(element, f"<BehaviorTree> has no attribute '{attr}'")
    if len(element.children) != 1:
        problems.add(
            element,
            f"BehaviorTree '{tree_id}' must hold exactly one root node, not {len(element.children)}; "
            f"wrap them in a <Sequence>",
        )
    trees[tree_id] = TreeDef(tree_id, element, element.comment)


def _read_include(element: Element, file: Path, chain: tuple[Path, ...], read: Any, problems: _Problems) -> None:
    if "ros_pkg" in element.attrs:
        problems.add(element, "<include ros_pkg=...> needs ROS; give a path relative to this file instead")
        return
    target = element.attrs.get("path")
    if not target:
        problems.add(element, '<include> needs a path attribute, e.g. <include path="subtrees.xml"/>')
        return
    read(file.parent / target, element, chain)


def _check_model(
    model: Element,
    registry: Registry,
    trees: Mapping[str, TreeDef],
    subtree_models: dict[str, SubTreeModel],
    problems: _Problems,
) -> None:
    for entry in model.children:
        kind = EXPLICIT_FORMS.get(entry.tag)
        node_id = entry.attrs.get("ID", "")
        if kind is None:
            if entry.tag != "MetadataFields":
                problems.add(
                    entry,
                    f"<{entry.tag}> cannot stand in a TreeNodesModel; expected "
                    f"{', '.join('<' + k + '>' for k in EXPLICIT_FORMS)}",
                )
            continue
        if not node_id:
            problems.add(entry, f"<{entry.tag}> in the TreeNodesModel needs an ID")
            continue
        declared: dict[str, tuple[Direction, str | None]] = {}
        declared_elements: dict[str, Element] = {}
        for port_el in entry.children:
            direction = {
                "input_port": Direction.INPUT,
                "output_port": Direction.OUTPUT,
                "inout_port": Direction.INOUT,
            }.get(port_el.tag)
            if direction is None:
                if port_el.tag != "MetadataFields":
                    problems.add(
                        port_el,
                        f"<{port_el.tag}> cannot stand in a model entry; expected "
                        f"<input_port>, <output_port> or <inout_port>",
                    )
                continue
            name = port_el.attrs.get("name", "")
            if not name:
                problems.add(port_el, f"<{port_el.tag}> needs a name")
                continue
            declared[name] = (direction, port_el.attrs.get("default"))
            declared_elements[name] = port_el
            if kind is not NodeKind.SUBTREE:
                spec = registry.get(node_id)
                port = spec.port(name) if spec else None
                if spec is not None and port is None:
                    known = ", ".join(p.name for p in spec.ports) or "none"
                    problems.add(
                        port_el,
                        f"the model gives {node_id} a port '{name}' that autotrans' {node_id} does "
                        f"not have (its ports: {known}); fix or drop the model entry",
                    )
                elif port is not None and port.direction is not direction:
                    problems.add(
                        port_el,
                        f"the model declares {node_id}.{name} as {direction.value}, but it is "
                        f"{article(port.direction.value)} {port.direction.value} port; fix the model entry",
                    )
        if kind is NodeKind.SUBTREE:
            # A model of a tree that no file here defines describes nothing in use: BT.CPP accepts it.
            subtree_models[node_id] = SubTreeModel(declared, declared_elements)
            continue
        spec = registry.get(node_id)
        # Entries for nodes autotrans does not have (BT.CPP's own model lists Script, Switch2, ...)
        # are accepted: a tree that uses such a node is refused where it uses it.
        if spec is not None and spec.kind is not kind:
            problems.add(
                entry,
                f"the model declares '{node_id}' as {article(entry.tag)} {entry.tag}, but it is "
                f"{article(spec.kind.value)} {spec.kind.value}",
            )


def _node_id(element: Element, problems: _Problems) -> tuple[str, NodeKind | None] | None:
    explicit = EXPLICIT_FORMS.get(element.tag)
    if explicit is not None:
        node_id = element.attrs.get("ID", "").strip()
        if not node_id:
            problems.add(
                element, f'<{element.tag}> needs an ID attribute naming the node, e.g. <{element.tag} ID="..."/>'
            )
            return None
        return node_id, explicit
    if "ID" in element.attrs:
        problems.add(
            element,
            f'<{element.tag}> has an ID attribute; ID belongs only to the explicit form (<Action ID="..."/>); drop it',
        )
    return element.tag, None


def _check_node(
    top: Element,
    registry: Registry,
    trees: Mapping[str, TreeDef],
    subtree_models: Mapping[str, SubTreeModel],
    problems: _Problems,
) -> None:
    # Iterative, so no tree depth reaches Python's recursion limit.
    stack = [top]
    while stack:
        element = stack.pop()
        stack.extend(reversed(element.children))
        identified = _node_id(element, problems)
        if identified is None:
            continue
        node_id, explicit = identified
        if explicit is NodeKind.SUBTREE:
            _check_subtree(element, node_id, trees, subtree_models, problems)
            stack = stack[: len(stack) - len(element.children)]  # a SubTree's children are refused, not checked
            continue
        if node_id in UNSUPPORTED:
            problems.add(
                element, f"'{node_id}' is a BT.CPP node that autotrans does not support: {UNSUPPORTED[node_id]}"
            )
        elif node_id in registry:
            _check_spec(element, registry.get(node_id), problems)  # type: ignore[arg-type]
        elif node_id in trees:
            problems.add(element, f'<{node_id}> names a tree; instantiate it with <SubTree ID="{node_id}"/>')
        else:
            problems.unknown.setdefault(node_id, []).append(element)


def _check_subtree(
    element: Element,
    tree_id: str,
    trees: Mapping[str, TreeDef],
    subtree_models: Mapping[str, SubTreeModel],
    problems: _Problems,
) -> None:
    if tree_id not in trees:
        known = ", ".join(sorted(trees)) or "none"
        problems.add(
            element, f"SubTree '{tree_id}' names no BehaviorTree of this file or its includes (trees: {known})"
        )
    if element.children:
        problems.add(element, "a <SubTree> takes no children; its content is the BehaviorTree it names")
    autoremap = False
    remapped: set[str] = set()
    for attr, value in element.attrs.items():
        if attr in ("ID", "name"):
            continue
        if attr == "_autoremap":
            if value.strip().lower() not in _BOOLEANS:
                problems.add(element, f'_autoremap="{value}" must be true or false')
            autoremap = value.strip().lower() in ("true", "1")
            continue
        if attr in SCRIPT_ATTRIBUTES:
            problems.add(element, _underscore_message(attr))
            continue
        if not _is_port_name(attr):
            continue  # metadata such as Groot2's _uid and _fullpath: BT.CPP ignores it
        remapped.add(attr)
        problem = _reference_problem(value)
        if problem:
            problems.add(element, f"SubTree {tree_id}, {attr}: {problem}")
    model = subtree_models.get(tree_id)
    if model is not None and not autoremap:
        for port_name, (_direction, default) in model.ports.items():
            if port_name not in remapped and default is None:
                port_place = model.elements[port_name].place if port_name in model.elements else "the model"
                problems.add(
                    element,
                    f"SubTree '{tree_id}' leaves port '{port_name}' unmapped, and its model ({port_place}) gives "
                    f'it no default; add {port_name}="{{...}}" here or a default to the model',
                )


_BOOLEANS = ("true", "false", "1", "0")


def _underscore_message(attr: str) -> str:
    return (
        f"attribute '{attr}' is a BT.CPP pre/post-condition script, and autotrans runs no code from tree "
        f"files; express the condition as a node"
    )


def _children_phrase(count: int) -> str:
    return f"{count} child" if count == 1 else f"{count} children"


def _check_spec(element: Element, spec: NodeSpec, problems: _Problems) -> None:
    # The explicit form's kind (<Condition ID="AlwaysSuccess"/>) is not checked: BT.CPP looks the ID up only.
    fewest, most = spec.children
    count = len(element.children)
    if count < fewest or (most is not None and count > most):
        if most == 0:
            wanted = "no children"
        elif most == fewest:
            wanted = f"exactly {_children_phrase(fewest)}"
        elif most is None:
            wanted = f"at least {_children_phrase(fewest)}"
        else:
            wanted = f"{fewest} to {most} children"
        problems.add(element, f"{spec.node_id} takes {wanted}, not {count}")
    literals: dict[str, Any] = {}
    for attr, value in element.attrs.items():
        if attr == "name" or attr == "ID":
            continue
        if attr in SCRIPT_ATTRIBUTES:
            problems.add(element, _underscore_message(attr))
            continue
        if not _is_port_name(attr):
            continue  # metadata (_uid, _fullpath, _autoremap off a SubTree, xmlns:...): BT.CPP ignores it
        port = spec.port(attr)
        if port is None:
            known = ", ".join(p.name for p in spec.ports) or "none"
            problems.add(element, f"{spec.node_id} has no port '{attr}' (its ports: {known})")
            continue
        problem = _literal_problem(port, value)
        if problem:
            problems.add(element, f"{spec.node_id}.{attr}: {problem}")
        elif parse_reference(value) is None and port.direction is Direction.INPUT:
            literals[attr] = port.convert(value)
    for problem in spec.factory.check(literals, count):
        problems.add(element, f"{spec.node_id}: {problem}")
    for port in spec.ports:
        if port.required and port.name not in element.attrs and port.default is None:
            about = f" ({port.description})" if port.description else ""
            problems.add(element, f"{spec.node_id} needs port '{port.name}'{about}; add {port.name}=\"...\"")


def _reference_problem(text: str) -> str | None:
    """What is wrong with a ``{key}`` reference, or None (also for literals)."""
    key = parse_reference(text)
    if key is None:
        return None
    if not key:
        return "empty blackboard reference {}; write {key}"
    if key.startswith("@@"):
        return f"{{{key}}} is not a key: '@' names the root scope once; write {{{key[1:]}}}"
    if key.startswith("@") and len(key) == 1:
        return "{@} names no entry; write {@key}"
    return None


def _literal_problem(port: Port, text: str) -> str | None:
    """What is wrong with ``text`` as this port's value, or None."""
    if parse_reference(text) is not None:
        return _reference_problem(text)
    if port.direction is Direction.OUTPUT:
        return (
            f"an output port must name a blackboard entry such as "
            f'{port.name}="{{{port.name}}}", not the literal {text!r}'
        )
    if port.direction is Direction.INOUT and port.type is str:
        # SetBlackboard's output_key: the literal is the name of the entry to write.
        return None if text.strip() else "name the entry, e.g. goal or {goal}"
    if port.direction is Direction.INOUT:
        return (
            f"an inout port must name a blackboard entry such as "
            f'{port.name}="{{{port.name}}}", not the literal {text!r}'
        )
    try:
        port.convert(text)
    except PortError as error:
        return str(error)
    return None


def _element_depths(top: Element) -> Iterator[tuple[Element, int]]:
    """Every element under ``top`` with its depth (``top`` is 1), without recursion."""
    stack = [(top, 1)]
    while stack:
        element, depth = stack.pop()
        yield element, depth
        stack.extend((child, depth + 1) for child in reversed(element.children))


def _check_depth(trees: Mapping[str, TreeDef], problems: _Problems) -> set[str]:
    """The trees whose nodes nest at most MAX_DEPTH deep; each deeper one is reported once."""
    shallow = set()
    for tree in trees.values():
        too_deep = next(
            (el for child in tree.element.children for el, depth in _element_depths(child) if depth > MAX_DEPTH), None
        )
        if too_deep is None:
            shallow.add(tree.tree_id)
        else:
            problems.add(
                too_deep,
                f"BehaviorTree '{tree.tree_id}' nests nodes more than {MAX_DEPTH} deep (BT.CPP's limit); "
                f"split it into SubTrees",
            )
    return shallow


def _check_instantiated_depth(trees: Mapping[str, TreeDef], problems: _Problems) -> None:
    """Refuse trees whose nodes, counted through their SubTree instances, nest more than MAX_DEPTH deep.

    BT.CPP counts each subtree's nesting on its own; autotrans counts the whole instantiated tree,
    so that building, ticking, rendering and tracing stay far from Python's recursion limit.
    Runs after the recursion check (there are no SubTree cycles).
    """
    depth_of: dict[str, int] = {}
    too_deep: set[str] = set()
    # Trees in an order where every tree comes after the trees its SubTrees name (no cycles here).
    order: list[str] = []
    state: dict[str, int] = {}
    for start in trees:
        stack = [(start, False)]
        while stack:
            tree_id, done = stack.pop()
            if done:
                if state.get(tree_id) != 2:
                    state[tree_id] = 2
                    order.append(tree_id)
                continue
            if state.get(tree_id) or tree_id not in trees:
                continue
            state[tree_id] = 1
            stack.append((tree_id, True))
            for element in _subtree_elements(trees[tree_id].element):
                stack.append((element.attrs.get("ID", ""), False))
    for tree_id in order:
        deepest, at = 0, None
        for child in trees[tree_id].element.children:
            for element, depth in _element_depths(child):
                total = depth + depth_of.get(element.attrs.get("ID", ""), 0) if element.tag == "SubTree" else depth
                if total > deepest:
                    deepest, at = total, element
        depth_of[tree_id] = deepest
        # One line per cause: a tree too deep only through a SubTree already reported is not reported again.
        through_reported = at is not None and at.tag == "SubTree" and at.attrs.get("ID", "") in too_deep
        if deepest > MAX_DEPTH:
            too_deep.add(tree_id)
        if deepest > MAX_DEPTH and at is not None and not through_reported:
            problems.add(
                at,
                f"BehaviorTree '{tree_id}' nests nodes {deepest} deep counting its SubTrees, more than "
                f"{MAX_DEPTH}; flatten the nesting",
            )


def _check_instance_names(tree: TreeDef, problems: _Problems) -> None:
    """Refuse two SubTree instances of one name in one tree: they would have one instance path (BT.CPP refuses it)."""
    first: dict[str, Element] = {}
    for element in _subtree_elements(tree.element):
        name = element.attrs.get("name")
        if name is None:
            continue
        if name in first:
            problems.add(
                element,
                f"a second SubTree instance named '{name}' in BehaviorTree '{tree.tree_id}' (the first is at "
                f"{first[name].place}); give each instance its own name, or none",
            )
        else:
            first[name] = element


def _check_recursion(trees: Mapping[str, TreeDef], problems: _Problems) -> None:
    """Report SubTree cycles: a depth-first walk over the trees, without recursion, each tree walked once."""
    reported: set[frozenset[str]] = set()
    finished: set[str] = set()
    for start in trees:
        if start in finished:
            continue
        chain = [start]
        pending = [iter(list(_subtree_elements(trees[start].element)))]
        while pending:
            element = next(pending[-1], None)
            if element is None:
                pending.pop()
                finished.add(chain.pop())
                continue
            target = element.attrs.get("ID", "")
            if target in chain:
                cycle = chain[chain.index(target) :] + [target]
                key = frozenset(cycle)
                if key not in reported:
                    reported.add(key)
                    problems.add(
                        element,
                        f"SubTree '{target}' includes itself ({' -> '.join(cycle)}); a tree cannot contain itself",
                    )
                continue
            if target in finished or target not in trees:
                continue
            chain.append(target)
            pending.append(iter(list(_subtree_elements(trees[target].element))))


# --------------------------------------------------------------------------------------------------
# Choosing and building the main tree
# --------------------------------------------------------------------------------------------------


def choose_main(document: TreeDocument, requested: str | None = None) -> str:
    """The main tree: the one asked for, else main_tree_to_execute, else the only tree, else the one no other uses.

    Raises:
        InputError: when the choice is impossible or ambiguous.
    """
    ids = sorted(document.trees)
    if requested is not None:
        if requested not in document.trees:
            raise InputError(f"{document.path}: no BehaviorTree '{requested}' (trees: {', '.join(ids)})")
        return requested
    if document.main_tree_attr:
        if document.main_tree_attr not in document.trees:
            raise InputError(
                f'{document.path}: main_tree_to_execute="{document.main_tree_attr}" names no tree '
                f"(trees: {', '.join(ids)})"
            )
        return document.main_tree_attr
    if len(ids) == 1:
        return ids[0]
    referenced = set().union(*document.references().values())
    roots = [tree_id for tree_id in ids if tree_id not in referenced]
    if len(roots) == 1:
        return roots[0]
    raise InputError(
        f"{document.path}: {len(ids)} trees and no main one ({', '.join(roots or ids)} could each be "
        f"it); pass --tree ID or add main_tree_to_execute to <root>"
    )


def build(document: TreeDocument, tree_id: str, registry: Registry | None = None) -> LoadedTree:
    """Instantiate ``tree_id`` of a checked document as a py_trees tree.

    Every SubTree instance gets its own blackboard scope (:class:`Scope`), as BT.CPP's
    ``Blackboard::create(parent)``: its attributes remap its entries to the parent's (``{key}``) or
    set them to literals (a literal becomes the instance's own entry, which nodes inside may
    overwrite); without ``_autoremap`` its TreeNodesModel's defaults fill the ports left unmapped.

    Raises:
        InputError: when a SubTree sets an entry to a literal that a port inside cannot read.
    """
    registry = registry or default_registry()
    problems = _Problems()
    requires: set[str] = set()
    scopes: dict[str, Scope] = {}
    #: absolute key -> (literal text, what set it: the SubTree element or the model's port element)
    initial: dict[str, tuple[str, Element]] = {}
    unnamed = [0]

    def bind(element: Element, spec: NodeSpec, scope: Scope) -> dict[str, Binding]:
        bindings: dict[str, Binding] = {}
        for port in spec.ports:
            text = element.attrs.get(port.name)
            if text is None:
                if port.direction.writes and isinstance(port.default, str) and parse_reference(port.default):
                    text = port.default
                else:
                    continue
            key = parse_reference(text)
            if key is None:
                bindings[port.name] = Literal(port.convert(text), text)
                continue
            binding = scope.resolve(port.name if key == "=" else key)
            preset = initial.get(binding.key)
            if preset is not None and port.direction.reads:
                try:
                    port.convert(preset[0])
                except PortError as error:
                    by = "its model's default" if preset[1].tag.endswith("_port") else "the SubTree"
                    problems.add(
                        preset[1],
                        f"{spec.node_id}.{port.name} (at {element.place}) reads {binding.describe()}, which {by} "
                        f"sets to {error}",
                    )
                    continue
            bindings[port.name] = binding
        return bindings

    def node(element: Element, scope: Scope, path: str) -> py_trees.behaviour.Behaviour:
        explicit = EXPLICIT_FORMS.get(element.tag)
        node_id = element.attrs["ID"] if explicit is not None else element.tag
        name = element.attrs.get("name", node_id)
        if explicit is NodeKind.SUBTREE:
            return subtree(element, node_id, scope, path)
        spec = registry.get(node_id)
        assert spec is not None  # read_document refused unknown IDs
        requires.update(spec.requires)
        children = []
        for child in element.children:  # a loop, not a comprehension: one frame less per level
            children.append(node(child, scope, path))
        bindings = bind(element, spec, scope)
        if spec.kind in (NodeKind.ACTION, NodeKind.CONDITION):
            made: PortedNode = spec.factory(name, bindings)  # type: ignore[call-arg]
        else:
            made = spec.factory(name, bindings, children)  # type: ignore[call-arg]
        made.source = element.place
        made.scope = scope
        return made  # type: ignore[return-value]

    def subtree(element: Element, target: str, parent: Scope, parent_path: str) -> py_trees.behaviour.Behaviour:
        name = element.attrs.get("name")
        if name is None:
            unnamed[0] += 1
            own = f"{target}::{unnamed[0]}"  # BT.CPP's path of an unnamed instance: ID::uid
        else:
            own = name
        path = f"{parent_path}/{own}" if parent_path else own
        autoremap = element.attrs.get("_autoremap", "false").strip().lower() in ("true", "1")
        scope = Scope(f"/@{len(scopes) + 1}/", path, parent, autoremap=autoremap)
        scopes[path] = scope
        settings: dict[str, tuple[str, Element]] = {}
        for attr, value in element.attrs.items():
            if attr in ("ID", "name") or not _is_port_name(attr):
                continue
            settings[attr] = (value, element)
        model = document.subtree_models.get(target)
        if model is not None and not autoremap:
            for port_name, (_direction, default) in model.ports.items():
                if port_name not in settings and default is not None:
                    settings[port_name] = (default, model.elements.get(port_name, element))
        for attr, (value, source) in settings.items():
            key = parse_reference(value)
            if key is None:
                initial[scope.prefix + attr] = (value, source)
            else:
                scope.remaps[attr] = parent.resolve(attr if key == "=" else key)
        inner = node(document.trees[target].element.children[0], scope, path)
        instance = SubTreeNode(name or target, None, [inner])
        instance.source = element.place
        instance.scope = parent
        instance.subtree_id = target  # type: ignore[attr-defined]
        instance.remapping = {attr: value for attr, (value, _source) in settings.items()}
        instance.initial_entries = {
            key: text for key, (text, _source) in initial.items() if key.startswith(scope.prefix)
        }
        return instance

    root = node(document.trees[tree_id].element.children[0], ROOT_SCOPE, "")
    problems.raise_if_any(registry, document.path)
    for key, (text, _source) in initial.items():
        py_trees.blackboard.Blackboard.set(key, text)
    return LoadedTree(root, tree_id, document, requires, scopes)


def load(
    path: str | Path,
    tree_id: str | None = None,
    registry: Registry | None = None,
    config: EngineConfig | None = None,
    text: str | None = None,
) -> LoadedTree:
    """Read, check and build the main tree of a file (or ``tree_id``); ``text`` stands in for the file's content.

    Raises:
        InputError: with every problem found.
    """
    registry = registry or default_registry()
    document = read_document(path, registry, config, text)
    return build(document, choose_main(document, tree_id), registry)
