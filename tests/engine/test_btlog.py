"""trace.btlog: BehaviorTree.CPP's FileLogger2 format, read back byte by byte against the trace and the tree."""

from __future__ import annotations

import io
import json
import struct
from pathlib import Path

import pytest

from autotrans.engine.btlog import MAGIC, STATUS_CODES, BtLogWriter, node_uids, preorder, read_btlog, tree_xml
from autotrans.engine.loader import load
from autotrans.engine.render import node_id
from autotrans.experiments import TrialSpec, run_trial

NESTED = """<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Main">
    <Sequence name="top">
      <SubTree ID="Outer" name="outer"/>
      <SubTree ID="Leaf"/>
      <AlwaysSuccess name="last"/>
    </Sequence>
  </BehaviorTree>
  <BehaviorTree ID="Outer">
    <Sequence><SubTree ID="Leaf" name="inner"/><AlwaysSuccess name="after"/></Sequence>
  </BehaviorTree>
  <BehaviorTree ID="Leaf"><Sleep msec="50"/></BehaviorTree>
</root>"""

MODELS = '<?xml version="1.0"?><root BTCPP_format="4"><TreeNodesModel><Action ID="X"/></TreeNodesModel></root>'


def test_the_header_is_bt_cpp_s_and_records_are_nine_bytes():
    stream = io.BytesIO()
    writer = BtLogWriter(stream, "<root/>", first_timestamp_us=1_700_000_000_000_000)
    writer.transition(1.25, 7, 3)
    data = stream.getvalue()
    assert data[:18] == b"BTCPP4-FileLogger2" and data[18] == 1
    assert struct.unpack_from("<i", data, 19) == (7,) and data[23:30] == b"<root/>"
    assert struct.unpack_from("<q", data, 30) == (1_700_000_000_000_000,)
    record = data[38:]
    assert len(record) == 9
    assert int.from_bytes(record[:6], "little") == 1_250_000 and struct.unpack("<HB", record[6:]) == (7, 3)


def test_a_cut_or_foreign_file_is_refused(tmp_path):
    (tmp_path / "a.btlog").write_bytes(b"BTCPP3-something")
    with pytest.raises(ValueError, match="not a BehaviorTree.CPP FileLogger2 log"):
        read_btlog(tmp_path / "a.btlog")
    stream = io.BytesIO()
    BtLogWriter(stream, "<root/>", 0).transition(0.5, 1, 1)
    (tmp_path / "b.btlog").write_bytes(stream.getvalue()[:-2])
    with pytest.raises(ValueError, match="bytes after the last whole transition"):
        read_btlog(tmp_path / "b.btlog")


def test_uids_are_the_creation_order_and_subtrees_get_their_own_elements(tmp_path):
    loaded = load(tmp_path / "t.xml", text=NESTED)
    root = ET_fromstring(tree_xml(loaded, MODELS))
    trees = root.findall("BehaviorTree")
    # Main first, then each instance in creation order, the nested one right after its parent's.
    assert [(t.attrib["ID"], t.attrib["_fullpath"]) for t in trees] == [
        ("Main", ""),
        ("Outer", "outer"),
        ("Leaf", "outer/inner"),
        ("Leaf", "Leaf::7"),  # BT.CPP's path of an unnamed instance: ID::uid
    ]
    main = trees[0][0]
    assert main.tag == "Sequence" and main.attrib["name"] == "top" and main.attrib["_uid"] == "1"
    instances = main.findall("SubTree")
    assert [(s.attrib["ID"], s.attrib["_uid"]) for s in instances] == [("Outer", "2"), ("Leaf", "7")]
    assert all(len(s) == 0 for s in instances)  # a SubTree node holds no children; its tree is its own element
    assert trees[2][0].tag == "Sleep" and trees[2][0].attrib == {"name": "Sleep", "_uid": "5", "msec": "50"}
    assert root.find("TreeNodesModel/Action").attrib["ID"] == "X"
    uids = node_uids(loaded.root)
    assert sorted(uids.values()) == list(range(1, len(preorder(loaded.root)) + 1))
    by_uid = {int(el.attrib["_uid"]): el for tree in trees for el in tree.iter() if "_uid" in el.attrib}
    for node in preorder(loaded.root):
        element = by_uid[uids[node.id]]
        assert element.tag == node_id(node).split(" ")[0], node.name


def ET_fromstring(text: str):
    from xml.etree import ElementTree

    return ElementTree.fromstring(text)


def test_every_transition_of_a_run_is_in_its_btlog(tmp_path):
    result = run_trial(TrialSpec("timing_demo", out=tmp_path / "run"))
    log = read_btlog(tmp_path / "run" / "trace.btlog")
    assert log.protocol == 1 and log.first_timestamp_us > 1_600_000_000_000_000
    nodes = log.nodes()
    trace = [json.loads(line) for line in (tmp_path / "run" / "trace.jsonl").read_text().splitlines()]
    status = [r for r in trace if r["type"] == "status"]
    # The trace's paths name the same nodes as the btlog's UIDs: compare the sequence of (time, status)
    # of each node, leaving out the btlog's IDLE resets of finished nodes (the trace does not record them).
    from autotrans.engine.runner import node_paths

    loaded = load(Path(result.file))
    uid_of = {path: node_uids(loaded.root)[key] for key, path in node_paths(loaded.root).items()}
    expected = [
        (round(r["t_sim"] * 1e6), uid_of[r["node"]], "IDLE" if r["to"] == "INVALID" else r["to"]) for r in status
    ]
    logged = [(round(t * 1e6), uid, name) for t, uid, name in log.transitions]
    assert [entry for entry in logged if entry[2] != "IDLE"] == [entry for entry in expected if entry[2] != "IDLE"]
    assert set(uid for _, uid, _ in logged) <= set(nodes)
    # Every node that finished went back to IDLE afterwards (BT.CPP logs transitions to idle), and the last
    # transition of each node is IDLE or the status it ended with.
    times = [t for t, _, _ in log.transitions]
    assert times == sorted(times) and times[-1] == pytest.approx(result.run.sim_time)
    resets = [entry for entry in logged if entry[2] == "IDLE"]
    assert resets and all(uid != 1 for _, uid, _ in resets)  # the root keeps its final status
    assert [name for _, uid, name in logged if uid == 1][-1] == "SUCCESS"
    assert set(STATUS_CODES) == {"INVALID", "RUNNING", "SUCCESS", "FAILURE"}
    assert (tmp_path / "run" / "trace.btlog").read_bytes().startswith(MAGIC)
