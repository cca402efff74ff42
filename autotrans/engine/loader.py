"""Load BehaviorTree.CPP v4 XML into py_trees: a documented subset, refused whole when anything is wrong.

What a file may hold (docs/trees.md has the full description):

- ``<root BTCPP_format="4" [main_tree_to_execute="ID"]>`` with one or more
  ``<BehaviorTree ID="...">`` (exactly one child each), ``<include path="..."/>`` (relative to
  the including file) and at most one ``<TreeNodesModel>``.
- Nodes in either form: ``<Sleep msec="300"/>`` or ``<Action ID="Sleep" msec="300"/>``; ``name``
  is optional and defaults to the ID.
- Port values: ``{key}`` (an entry of the current tree's blackboard scope), ``{=}`` (the entry
  named like the port), ``{@key}`` (the root scope), or a literal converted by the port's type.
- ``<SubTree ID="X" [name] [_autoremap="true"] port="{key}" other="literal"/>``: each instance
  gets its own scope; its attributes remap the subtree's entries to the parent's entries or set
  them to literals; ``_autoremap`` exposes every other entry of the same name.

Before anything runs, every tree in the file and its includes is checked, and all problems are
reported together, each with file:line:column: malformed XML, unknown node IDs (each named once,
with the closest known IDs), nodes of BT.CPP that autotrans does not support, missing required
ports, unknown ports, bad literals, ``_``-attributes other than ``_autoremap``, a SubTree that
includes itself, a missing include, and a TreeNodesModel that contradicts the registry.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import py_trees
from py_trees.common import Status

from autotrans.behaviours.base import Decorator, NodeKind, PortedNode
from autotrans.behaviours.ports import Binding, Direction, Literal, Port, PortError, Ref, parse_reference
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
    "SequenceStar": "that is the BT.CPP v3 name; write SequenceWithMemory",
    "SubTreePlus": "that is the BT.CPP v3 name; write SubTree (v4 remaps ports the same way)",
}


class SubTreeNode(Decorator):
    """One instance of a SubTree: ticks the subtree's root and returns its status."""

    KIND = NodeKind.SUBTREE

    def decide(self) -> Iterator[py_trees.behaviour.Behaviour]:  # type: ignore[override]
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
    """A ``<SubTree>`` entry of a TreeNodesModel: declared ports and their defaults."""

    ports: dict[str, tuple[Direction, str | None]]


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


def _subtree_elements(element: Element) -> Iterator[Element]:
    for child in element.children:
        if child.tag == "SubTree":
            yield child
        yield from _subtree_elements(child)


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
            if attr not in ("BTCPP_format", "main_tree_to_execute"):
                problems.add(root, f"<root> has no attribute '{attr}'")
        if include is None:
            main_tree_attr = root.attrs.get("main_tree_to_execute")
        for child in root.children:
            if child.tag == "BehaviorTree":
                _read_tree(child, trees, problems)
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
    for tree in trees.values():
        if len(tree.element.children) == 1:
            _check_node(tree.element.children[0], registry, trees, subtree_models, problems)
    _check_recursion(trees, problems)
    problems.raise_if_any(registry, top)
    return TreeDocument(top, files, trees, main_tree_attr, subtree_models)


def _read_tree(element: Element, trees: dict[str, TreeDef], problems: _Problems) -> None:
    tree_id = element.attrs.get("ID", "").strip()
    if not tree_id:
        problems.add(element, '<BehaviorTree> needs an ID attribute, e.g. <BehaviorTree ID="MainTree">')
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
                        f"an {port.direction.value} port; fix the model entry",
                    )
        if kind is NodeKind.SUBTREE:
            if node_id not in trees:
                problems.add(entry, f"the model describes SubTree '{node_id}', but no BehaviorTree has that ID")
            subtree_models[node_id] = SubTreeModel(declared)
            continue
        spec = registry.get(node_id)
        if spec is None:
            problems.add(
                entry,
                f"the model declares {entry.tag} '{node_id}', which autotrans does not provide; "
                f"drop the entry or add the node",
            )
        elif spec.kind is not kind:
            problems.add(entry, f"the model declares '{node_id}' as {entry.tag}, but it is a {spec.kind.value}")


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
    element: Element,
    registry: Registry,
    trees: Mapping[str, TreeDef],
    subtree_models: Mapping[str, SubTreeModel],
    problems: _Problems,
) -> None:
    identified = _node_id(element, problems)
    if identified is None:
        return
    node_id, explicit = identified
    if explicit is NodeKind.SUBTREE:
        _check_subtree(element, node_id, trees, subtree_models, problems)
        return
    if node_id in UNSUPPORTED:
        problems.add(element, f"'{node_id}' is a BT.CPP node that autotrans does not support: {UNSUPPORTED[node_id]}")
    elif node_id in registry:
        _check_spec(element, registry.get(node_id), explicit, problems)  # type: ignore[arg-type]
    elif node_id in trees:
        problems.add(element, f'<{node_id}> names a tree; instantiate it with <SubTree ID="{node_id}"/>')
    else:
        problems.unknown.setdefault(node_id, []).append(element)
    for child in element.children:
        _check_node(child, registry, trees, subtree_models, problems)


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
    model = subtree_models.get(tree_id)
    for attr, value in element.attrs.items():
        if attr in ("ID", "name"):
            continue
        if attr == "_autoremap":
            if value.strip().lower() not in ("true", "false", "1", "0"):
                problems.add(element, f'_autoremap="{value}" must be true or false')
            continue
        if attr.startswith("_"):
            problems.add(element, _underscore_message(attr))
            continue
        if model is not None and attr not in model.ports:
            problems.add(
                element,
                f"SubTree '{tree_id}' declares the ports {', '.join(model.ports) or 'none'} in "
                f"its TreeNodesModel; '{attr}' is not one of them",
            )


def _underscore_message(attr: str) -> str:
    return (
        f"attribute '{attr}' is a BT.CPP pre/post-condition script, and autotrans runs no code from tree "
        f"files; express the condition as a node (only _autoremap is accepted, on SubTree)"
    )


def _check_spec(element: Element, spec: NodeSpec, explicit: NodeKind | None, problems: _Problems) -> None:
    if explicit is not None and explicit is not spec.kind:
        problems.add(
            element,
            f"'{spec.node_id}' is a {spec.kind.value}, not a {explicit.value}; write "
            f'<{spec.kind.value} ID="{spec.node_id}"> or <{spec.node_id}>',
        )
    fewest, most = spec.children
    count = len(element.children)
    if count < fewest or (most is not None and count > most):
        if most == 0:
            wanted = "no children"
        elif most == fewest:
            wanted = f"exactly {fewest} child{'ren' if fewest != 1 else ''}"
        elif most is None:
            wanted = f"at least {fewest} child{'ren' if fewest != 1 else ''}"
        else:
            wanted = f"{fewest} to {most} children"
        problems.add(element, f"{spec.node_id} takes {wanted}, not {count}")
    literals: dict[str, Any] = {}
    for attr, value in element.attrs.items():
        if attr == "name" or (attr == "ID" and explicit is not None):
            continue
        if attr.startswith("_"):
            if attr == "_autoremap":
                problems.add(element, f"_autoremap belongs on <SubTree>, not on {spec.node_id}")
            else:
                problems.add(element, _underscore_message(attr))
            continue
        port = spec.port(attr)
        if port is None:
            known = ", ".join(p.name for p in spec.ports) or "none"
            problems.add(element, f"{spec.node_id} has no port '{attr}' (its ports: {known})")
            continue
        problem = _literal_problem(port, value)
        if problem:
            problems.add(element, f"{spec.node_id}.{attr}: {problem}")
        elif parse_reference(value) is None and not port.key_name and not port.direction.writes:
            literals[attr] = port.convert(value)
    for problem in spec.factory.check(literals, count):
        problems.add(element, f"{spec.node_id}: {problem}")
    for port in spec.ports:
        if port.required and port.name not in element.attrs and port.default is None:
            about = f" ({port.description})" if port.description else ""
            problems.add(element, f"{spec.node_id} needs port '{port.name}'{about}; add {port.name}=\"...\"")


def _literal_problem(port: Port, text: str) -> str | None:
    """What is wrong with ``text`` as this port's value, or None."""
    key = parse_reference(text)
    if key is not None:
        if not key:
            return "empty blackboard reference {}; write {key}"
        return None
    if port.key_name:
        return None if text.strip() else "name the entry, e.g. goal or {goal}"
    if port.direction.writes:
        return (
            f"an {port.direction.value} port must name a blackboard entry such as "
            f'{port.name}="{{{port.name}}}", not the literal {text!r}'
        )
    try:
        port.convert(text)
    except PortError as error:
        return str(error)
    return None


def _check_recursion(trees: Mapping[str, TreeDef], problems: _Problems) -> None:
    reported: set[frozenset[str]] = set()

    def visit(tree_id: str, chain: list[str]) -> None:
        tree = trees.get(tree_id)
        if tree is None:
            return
        for element in _subtree_elements(tree.element):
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
            visit(target, chain + [target])

    for tree_id in trees:
        visit(tree_id, [tree_id])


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


class _Scope:
    """A SubTree instance's blackboard scope: how its entry names map to absolute keys or literals."""

    def __init__(self, prefix: str, parent: _Scope | None, remaps: dict[str, Binding], autoremap: bool):
        self.prefix = prefix
        self.parent = parent
        self.remaps = remaps
        self.autoremap = autoremap
        self.instance_names: dict[str, int] = {}

    def resolve(self, key: str) -> Binding:
        if key.startswith("@"):
            return Ref("/" + key[1:])
        if key in self.remaps:
            return self.remaps[key]
        if self.autoremap and self.parent is not None:
            return self.parent.resolve(key)
        return Ref(self.prefix + key)

    def child_prefix(self, name: str) -> str:
        count = self.instance_names.get(name, 0) + 1
        self.instance_names[name] = count
        return f"{self.prefix}{name if count == 1 else f'{name}_{count}'}/"


def build(document: TreeDocument, tree_id: str, registry: Registry | None = None) -> LoadedTree:
    """Instantiate ``tree_id`` of a checked document as a py_trees tree.

    Raises:
        InputError: when a SubTree sets an entry to a literal that a port inside cannot take.
    """
    registry = registry or default_registry()
    problems = _Problems()
    requires: set[str] = set()

    def bind(element: Element, spec: NodeSpec, scope: _Scope) -> dict[str, Binding]:
        bindings: dict[str, Binding] = {}
        for port in spec.ports:
            text = element.attrs.get(port.name)
            if text is None:
                if port.direction.writes and isinstance(port.default, str) and parse_reference(port.default):
                    text = port.default
                else:
                    continue
            key = parse_reference(text)
            if key is None and not port.key_name:
                bindings[port.name] = Literal(port.convert(text), text)
                continue
            name = port.name if key == "=" else (key if key is not None else text.strip())
            binding = scope.resolve(name)
            if isinstance(binding, Literal):
                if port.direction.writes:
                    problems.add(
                        element,
                        f"{spec.node_id}.{port.name} writes {{{name}}}, which the SubTree sets "
                        f"to the literal {binding.text!r}; remap it to a blackboard entry",
                    )
                    continue
                try:
                    binding = Literal(port.convert(binding.text), binding.text)
                except PortError as error:
                    problems.add(
                        element, f"{spec.node_id}.{port.name} reads {{{name}}}, which the SubTree sets to {error}"
                    )
                    continue
            bindings[port.name] = binding
        return bindings

    def node(element: Element, scope: _Scope) -> py_trees.behaviour.Behaviour:
        explicit = EXPLICIT_FORMS.get(element.tag)
        node_id = element.attrs["ID"] if explicit is not None else element.tag
        name = element.attrs.get("name", node_id)
        if explicit is NodeKind.SUBTREE:
            return subtree(element, node_id, name, scope)
        spec = registry.get(node_id)
        assert spec is not None  # read_document refused unknown IDs
        requires.update(spec.requires)
        children = [node(child, scope) for child in element.children]
        bindings = bind(element, spec, scope)
        if spec.kind in (NodeKind.ACTION, NodeKind.CONDITION):
            made: PortedNode = spec.factory(name, bindings)  # type: ignore[call-arg]
        else:
            made = spec.factory(name, bindings, children)  # type: ignore[call-arg]
        made.source = element.place
        return made  # type: ignore[return-value]

    def subtree(element: Element, target: str, name: str, scope: _Scope) -> py_trees.behaviour.Behaviour:
        autoremap = element.attrs.get("_autoremap", "false").strip().lower() in ("true", "1")
        remaps: dict[str, Binding] = {}
        for attr, value in element.attrs.items():
            if attr in ("ID", "name") or attr.startswith("_"):
                continue
            key = parse_reference(value)
            if key is None:
                remaps[attr] = Literal(value, value)
            else:
                remaps[attr] = scope.resolve(attr if key == "=" else key)
        model = document.subtree_models.get(target)
        if model is not None:
            for port_name, (_direction, default) in model.ports.items():
                if port_name not in remaps and default is not None:
                    reference = parse_reference(default)
                    remaps[port_name] = (
                        Literal(default, default)
                        if reference is None
                        else scope.resolve(port_name if reference == "=" else reference)
                    )
        inner_scope = _Scope(scope.child_prefix(name), scope, remaps, autoremap)
        inner = node(document.trees[target].element.children[0], inner_scope)
        instance = SubTreeNode(name, None, [inner])
        instance.source = element.place
        instance.subtree_id = target  # type: ignore[attr-defined]
        return instance

    root_scope = _Scope("/", None, {}, autoremap=False)
    root = node(document.trees[tree_id].element.children[0], root_scope)
    problems.raise_if_any(registry, document.path)
    return LoadedTree(root, tree_id, document, requires)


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
