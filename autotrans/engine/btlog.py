"""BehaviorTree.CPP's ``FileLogger2`` log (``.btlog``), which Groot2 replays: written beside every run's trace.

The format is what BT.CPP 4.x's ``src/loggers/bt_file_logger_v2.cpp`` writes, all numbers little-endian:

1. the 18 ASCII bytes ``BTCPP4-FileLogger2`` and one byte, the protocol version (1);
2. a 4-byte signed length N, then N bytes of XML: the tree as ``WriteTreeToXML(tree, true, true)``
   writes it (``xml_parsing.cpp``): one ``<BehaviorTree ID=.. _fullpath=..>`` per subtree instance, the
   main tree's first (``_fullpath=""``), each node as ``<RegistrationID name=.. _uid=.. ports../>``, a
   SubTree node as ``<SubTree ID=.. _fullpath=.. _uid=../>`` whose nodes are in its own element, then
   the ``<TreeNodesModel>`` of every node type (built-ins too);
3. an 8-byte signed timestamp, microseconds since the Unix epoch, when the log began;
4. one 9-byte record per status transition: 6 bytes of microseconds since that timestamp, the node's
   2-byte UID, one byte of status (IDLE 0, RUNNING 1, SUCCESS 2, FAILURE 3, SKIPPED 4).

UIDs are BT.CPP's: numbered from 1 in the order the factory creates the nodes, a node before its
children and a SubTree node before its subtree's nodes (``Tree::getUID``), which is the pre-order of the
built tree. Transition times are the run's simulated time, so a replay in Groot2 runs at simulated
speed. As BT.CPP's logger (``enableTransitionToIdle(true)``), a node that finished and was reset (py_trees'
INVALID) is logged as going back to IDLE.

:class:`BtLogTrace` is a :class:`~autotrans.engine.runner.Trace` that also writes the btlog from the
trace's status records, so the runner needs no second listener; :func:`read_btlog` reads a file back.
"""

from __future__ import annotations

import struct
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any
from xml.etree import ElementTree

import py_trees
from py_trees.common import Status

from autotrans.engine.loader import LoadedTree
from autotrans.engine.render import node_id
from autotrans.engine.runner import Trace, node_paths

MAGIC = b"BTCPP4-FileLogger2"
PROTOCOL = 1
#: BT.CPP's NodeStatus values; py_trees' INVALID is BT.CPP's IDLE.
STATUS_CODES = {"INVALID": 0, "RUNNING": 1, "SUCCESS": 2, "FAILURE": 3}
STATUS_NAMES = {0: "IDLE", 1: "RUNNING", 2: "SUCCESS", 3: "FAILURE", 4: "SKIPPED"}
_RECORD = 9
_TIME_LIMIT_US = 1 << 48


def preorder(root: py_trees.behaviour.Behaviour) -> list[py_trees.behaviour.Behaviour]:
    """Every node of a built tree, a node before its children (iterative: no depth limit)."""
    order: list[py_trees.behaviour.Behaviour] = []
    stack = [root]
    while stack:
        node = stack.pop()
        order.append(node)
        stack.extend(reversed(node.children))
    return order


def node_uids(root: py_trees.behaviour.Behaviour) -> dict[Any, int]:
    """BT.CPP's UID of every node (by py_trees id): 1, 2, ... in creation order, the pre-order."""
    return {node.id: index for index, node in enumerate(preorder(root), start=1)}


def _is_subtree(node: py_trees.behaviour.Behaviour) -> bool:
    return getattr(node, "subtree_id", None) is not None


def _port_attributes(node: py_trees.behaviour.Behaviour) -> dict[str, str]:
    ports = {name: str(binding) for name, binding in getattr(node, "bindings", {}).items()}
    ports.update({name: str(text) for name, text in getattr(node, "remapping", {}).items()})
    return ports


def tree_xml(loaded: LoadedTree, models: str) -> str:
    """The tree as BT.CPP's ``WriteTreeToXML(tree, add_metadata=true, ...)`` writes it, with ``models`` appended.

    Args:
        loaded: the built tree.
        models: a document holding a ``<TreeNodesModel>`` (:func:`autotrans.engine.groot.treenodes_model`).
    """
    uids = node_uids(loaded.root)
    document = ElementTree.Element("root", {"BTCPP_format": "4"})
    # (BehaviorTree element's ID, instance path, the subtree's root node), main tree first, in creation order.
    pending: list[tuple[str, str, py_trees.behaviour.Behaviour]] = [(loaded.tree_id, "", loaded.root)]
    index = 0
    while index < len(pending):
        tree_id, path, top = pending[index]
        index += 1
        holder = ElementTree.SubElement(document, "BehaviorTree", {"ID": tree_id, "_fullpath": path})
        stack: list[tuple[py_trees.behaviour.Behaviour, ElementTree.Element]] = [(top, holder)]
        found: list[tuple[str, str, py_trees.behaviour.Behaviour]] = []
        while stack:
            node, parent = stack.pop()
            uid = uids[node.id]
            if _is_subtree(node):
                target = str(node.subtree_id)  # type: ignore[attr-defined]
                # BT.CPP's instance path: the name, or ID::uid when the instance has none of its own.
                own = f"{target}::{uid}" if node.name == target else node.name
                full = f"{path}/{own}" if path else own
                attrs = {"ID": target, "_fullpath": full, "_uid": str(uid), **_port_attributes(node)}
                ElementTree.SubElement(parent, "SubTree", attrs)
                found.append((target, full, node.children[0]))
                continue
            attrs = {"name": node.name, "_uid": str(uid), **_port_attributes(node)}
            element = ElementTree.SubElement(parent, node_id(node), attrs)
            stack.extend((child, element) for child in reversed(node.children))
        # Subtrees in creation order: an instance's subtree before those of later siblings.
        pending[index:index] = found
    model = ElementTree.fromstring(models.split("?>", 1)[-1]).find("TreeNodesModel")
    if model is not None:
        for element in model.iter():  # the layout of the models' own text goes; indent() lays it out anew
            element.tail = None
            if element.text is not None and not element.text.strip():
                element.text = None
        document.append(model)
    ElementTree.indent(document, "    ")
    return ElementTree.tostring(document, encoding="unicode") + "\n"


class BtLogWriter:
    """Writes one ``.btlog``: the header at once, then each transition as it comes (flushed per tick)."""

    def __init__(self, stream: IO[bytes], xml: str, first_timestamp_us: int | None = None) -> None:
        self._stream = stream
        body = xml.encode("utf-8")
        stamp = int(time.time() * 1e6) if first_timestamp_us is None else first_timestamp_us
        stream.write(MAGIC + bytes([PROTOCOL]) + struct.pack("<i", len(body)) + body + struct.pack("<q", stamp))
        stream.flush()
        self.transitions = 0

    def transition(self, t_s: float, uid: int, status: int) -> None:
        """One status change of node ``uid`` at ``t_s`` seconds after the log began."""
        micros = max(0, min(int(round(t_s * 1e6)), _TIME_LIMIT_US - 1))
        self._stream.write(micros.to_bytes(6, "little") + struct.pack("<HB", uid, status))
        self.transitions += 1

    def flush(self) -> None:
        """Push what was written to the file (a killed run keeps its log up to here)."""
        self._stream.flush()


class BtLogTrace(Trace):
    """The run's JSONL trace, also writing every status transition to a btlog.

    Args:
        stream: the JSONL trace's stream.
        loaded: the tree being run (its nodes give the UIDs).
        btlog: the btlog's binary stream.
        models: the TreeNodesModel document to embed (every registered node type).
    """

    def __init__(self, stream: IO[str] | None, loaded: LoadedTree, btlog: IO[bytes], models: str) -> None:
        super().__init__(stream)
        self.root = loaded.root
        uids = node_uids(loaded.root)
        self._uid_by_path = {path: uids[key] for key, path in node_paths(loaded.root).items()}
        self._nodes = [(uids[node.id], node) for node in preorder(loaded.root)]
        self._logged: dict[int, int] = {}
        self.writer = BtLogWriter(btlog, tree_xml(loaded, models))

    def write(self, record: dict[str, Any]) -> None:
        """Append one trace record; a status record is also a btlog transition."""
        super().write(record)
        if record.get("type") != "status":
            if record.get("type") == "end":
                self.writer.flush()
            return
        uid = self._uid_by_path.get(str(record.get("node")))
        code = STATUS_CODES.get(str(record.get("to")))
        if uid is None or code is None:
            return
        t_sim = float(record.get("t_sim", 0.0))
        if record.get("from") == "INVALID" and self._logged.get(uid, 0) != 0:
            # Finished, reset and run again within one tick (a retry): the reset is a transition too.
            self._log(t_sim, uid, 0)
        if self._logged.get(uid, 0) != code:
            self._log(t_sim, uid, code)

    def _log(self, t_sim: float, uid: int, code: int) -> None:
        self.writer.transition(t_sim, uid, code)
        self._logged[uid] = code

    def note_resets(self, t_sim: float) -> None:
        """Log IDLE for each node that finished and has been reset since (BT.CPP's transition to idle)."""
        for uid, node in self._nodes:
            if node.status == Status.INVALID and self._logged.get(uid, 0) != 0:
                self._log(t_sim, uid, 0)

    def after_tick(self, t_sim: float) -> None:
        """The resets of the tick just done, then the file flushed."""
        self.note_resets(t_sim)
        self.writer.flush()


@dataclass(frozen=True)
class BtLog:
    """A btlog read back: the tree's XML, when it began, and every transition (seconds, UID, status name)."""

    protocol: int
    xml: str
    first_timestamp_us: int
    transitions: tuple[tuple[float, int, str], ...]

    def nodes(self) -> dict[int, ElementTree.Element]:
        """Every node element of the XML by its ``_uid``."""
        root = ElementTree.fromstring(self.xml)
        return {int(el.attrib["_uid"]): el for el in _tree_elements(root) if "_uid" in el.attrib}


def _tree_elements(root: ElementTree.Element) -> Iterator[ElementTree.Element]:
    for tree in root.findall("BehaviorTree"):
        yield from tree.iter()


def read_btlog(path: str | Path) -> BtLog:
    """Read a ``.btlog`` as Groot2 does.

    Raises:
        ValueError: the file is not a FileLogger2 log, or is cut inside its header or a record.
    """
    data = Path(path).read_bytes()
    if not data.startswith(MAGIC) or len(data) < len(MAGIC) + 5:
        raise ValueError(f"{path}: not a BehaviorTree.CPP FileLogger2 log (no {MAGIC.decode()} header)")
    at = len(MAGIC)
    protocol = data[at]
    (size,) = struct.unpack_from("<i", data, at + 1)
    at += 5
    if size < 0 or len(data) < at + size + 8:
        raise ValueError(f"{path}: the header is cut short")
    xml = data[at : at + size].decode("utf-8")
    at += size
    (first,) = struct.unpack_from("<q", data, at)
    at += 8
    body = data[at:]
    if len(body) % _RECORD:
        raise ValueError(f"{path}: {len(body) % _RECORD} bytes after the last whole transition")
    transitions = []
    for offset in range(0, len(body), _RECORD):
        micros = int.from_bytes(body[offset : offset + 6], "little")
        uid, status = struct.unpack_from("<HB", body, offset + 6)
        transitions.append((micros / 1e6, uid, STATUS_NAMES.get(status, str(status))))
    return BtLog(protocol, xml, first, tuple(transitions))
