"""What BT.CPP 4.10's XML parser accepts and refuses (xml_parsing.cpp), and autotrans with it."""

from __future__ import annotations

from pathlib import Path

import pytest

from autotrans.config import Config
from autotrans.config_loading import set_value
from autotrans.engine.loader import MAX_DEPTH, load, read_document
from autotrans.engine.render import to_dot, to_text
from autotrans.engine.runner import PlainClock, Runner
from autotrans.errors import InputError


def doc(body: str, attrs: str = "") -> str:
    return f'<root BTCPP_format="4" {attrs}>\n{body}\n</root>\n'


def problems_of(text: str, tree_id: str | None = None) -> list[str]:
    with pytest.raises(InputError) as caught:
        load(Path("t.xml"), tree_id, text=text)
    return caught.value.problems


def run(text: str) -> str:
    config = set_value(Config(), "run.time_budget_s", "5", "test")
    clock = PlainClock(config.engine.tick_rate_hz)
    return Runner(load("t.xml", text=text), config, clock, clock.step).run().status


def test_a_single_behavior_tree_without_id_is_accepted():
    loaded = load("t.xml", text=doc("<BehaviorTree><AlwaysSuccess/></BehaviorTree>"))
    assert loaded.tree_id == "BehaviorTree_0" and run(doc("<BehaviorTree><AlwaysSuccess/></BehaviorTree>")) == "SUCCESS"
    problems = problems_of(
        doc('<BehaviorTree><AlwaysSuccess/></BehaviorTree><BehaviorTree ID="B"><AlwaysSuccess/></BehaviorTree>')
    )
    assert any("needs an ID attribute when a file holds several trees" in p for p in problems)


def test_metadata_attributes_that_bt_cpp_ignores_are_accepted():
    # Groot2 and BT.CPP's own writer add _uid and _fullpath; xmlns:xsi comes with its XSD.
    text = doc(
        '<BehaviorTree ID="A" _fullpath=""><Sequence _uid="1"><Sleep msec="1" _uid="2"/>'
        '<SubTree ID="B" _fullpath="B::3" _uid="3"/></Sequence></BehaviorTree>'
        '<BehaviorTree ID="B"><AlwaysSuccess _uid="4"/></BehaviorTree>',
        attrs='xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"',
    )
    assert run(text) == "SUCCESS"


def test_scripts_stay_refused_among_ignored_attributes():
    problems = problems_of(doc('<BehaviorTree ID="A"><AlwaysSuccess _uid="1" _onSuccess="x:=1"/></BehaviorTree>'))
    assert len(problems) == 1 and "'_onSuccess' is a BT.CPP pre/post-condition script" in problems[0]


def test_the_explicit_kind_is_not_checked_as_bt_cpp_does_not():
    assert run(doc('<BehaviorTree ID="A"><Condition ID="AlwaysSuccess"/></BehaviorTree>')) == "SUCCESS"


BT_CPP_MODEL = """
<TreeNodesModel>
  <Action ID="AlwaysSuccess"/>
  <Action ID="SetBlackboard">
    <input_port name="value" type="std::string">Value to be written into the output_key</input_port>
    <inout_port name="output_key" type="std::string">Name of the blackboard entry to write</inout_port>
  </Action>
  <Action ID="Sleep"><input_port name="msec" type="unsigned int"/></Action>
  <Action ID="Script"><input_port name="code" type="std::string"/></Action>
  <Control ID="Parallel">
    <input_port name="success_count" type="int" default="-1"/>
    <input_port name="failure_count" type="int" default="1"/>
  </Control>
  <Control ID="TryCatch"><input_port name="catch_on_halt" type="bool" default="false"/></Control>
  <Decorator ID="RetryUntilSuccessful"><input_port name="num_attempts" type="int"/></Decorator>
  <Decorator ID="Timeout"><input_port name="msec" type="unsigned int"/></Decorator>
</TreeNodesModel>
"""


def test_bt_cpp_own_model_of_its_built_ins_is_accepted():
    text = doc('<BehaviorTree ID="A"><SetBlackboard value="1" output_key="k"/></BehaviorTree>' + BT_CPP_MODEL)
    assert run(text) == "SUCCESS"


def test_a_tree_id_equal_to_a_node_id_is_refused():
    problems = problems_of(doc('<BehaviorTree ID="Sleep"><AlwaysSuccess/></BehaviorTree>'))
    assert problems == [
        "t.xml:2:1: BehaviorTree ID 'Sleep' is the name of a node; BT.CPP refuses that too, so give the tree another ID"
    ]


def test_try_catch_is_named_as_not_supported_with_its_reason():
    problems = problems_of(
        doc('<BehaviorTree ID="A"><TryCatch><AlwaysSuccess/><AlwaysSuccess/></TryCatch></BehaviorTree>')
    )
    assert problems[0].startswith("t.xml:2:22: 'TryCatch' is a BT.CPP node that autotrans does not support: ")


def nested(levels: int, leaf: str = "<AlwaysSuccess/>") -> str:
    """``levels`` nodes nested one in the other: Inverters around a leaf."""
    return "<Inverter>" * (levels - 1) + leaf + "</Inverter>" * (levels - 1)


def test_trees_as_deep_as_bt_cpp_allows_load_run_and_render():
    text = doc(f'<BehaviorTree ID="A">{nested(MAX_DEPTH)}</BehaviorTree>')
    loaded = load("t.xml", text=text)
    assert run(text) in ("SUCCESS", "FAILURE")
    assert to_text(loaded.root).count("\n") == MAX_DEPTH
    assert to_dot(loaded.root).startswith("digraph")


@pytest.mark.parametrize("levels", [MAX_DEPTH + 1, 340, 5000])
def test_deeper_trees_are_refused_in_check_and_run_alike(levels):
    text = doc(f'<BehaviorTree ID="A">{nested(levels)}</BehaviorTree>')
    for attempt in (lambda: read_document("t.xml", text=text), lambda: load("t.xml", text=text)):
        with pytest.raises(InputError) as caught:
            attempt()
        assert len(caught.value.problems) == 1
        assert (
            "BehaviorTree 'A' nests nodes more than 256 deep (BT.CPP's limit); split it into SubTrees"
            in (caught.value.problems[0])
        )


def test_depth_counts_through_subtree_instances():
    subtree = '<SubTree ID="B"/>'
    text = doc(
        f'<BehaviorTree ID="A">{nested(200, subtree)}</BehaviorTree><BehaviorTree ID="B">{nested(100)}</BehaviorTree>'
    )
    problems = problems_of(text, tree_id="A")
    assert len(problems) == 1 and "BehaviorTree 'A' nests nodes 300 deep counting its SubTrees" in problems[0]


def test_a_long_chain_of_subtrees_is_refused_in_one_line_without_recursion():
    count = 1500  # deeper than Python's recursion limit, were any check recursive
    trees = "".join(f'<BehaviorTree ID="T{i}"><SubTree ID="T{i + 1}"/></BehaviorTree>' for i in range(count))
    text = doc(
        trees + f'<BehaviorTree ID="T{count}"><AlwaysSuccess/></BehaviorTree>', attrs='main_tree_to_execute="T0"'
    )
    with pytest.raises(InputError) as caught:
        read_document("t.xml", text=text)
    assert len(caught.value.problems) == 1 and "nests nodes 257 deep counting its SubTrees" in caught.value.problems[0]


def test_trace_and_snapshot_show_user_keys_never_scope_keys(tmp_path):
    import io
    import json

    from autotrans.engine.runner import Trace

    text = doc(
        '<BehaviorTree ID="M"><Sequence><SetBlackboard value="root" output_key="msg"/>'
        '<SubTree ID="S" name="sub"/></Sequence></BehaviorTree>'
        '<BehaviorTree ID="S"><SetBlackboard value="inner" output_key="msg"/></BehaviorTree>'
    )
    config = set_value(Config(), "run.time_budget_s", "5", "test")
    clock = PlainClock(config.engine.tick_rate_hz)
    stream = io.StringIO()
    runner = Runner(load("t.xml", "M", text=text), config, clock, clock.step, trace=Trace(stream))
    assert runner.run().status == "SUCCESS"
    keys = [json.loads(line)["key"] for line in stream.getvalue().splitlines() if '"blackboard"' in line]
    assert keys == ["msg", "sub:msg"]
    assert runner.blackboard_snapshot() == {"msg": "root", "sub:msg": "inner"}


def test_runtime_messages_name_the_users_key_and_its_instance():
    text = doc(
        '<BehaviorTree ID="M"><SubTree ID="S" name="sub"/></BehaviorTree>'
        '<BehaviorTree ID="S"><Sleep msec="{wait}"/></BehaviorTree>'
    )
    config = set_value(Config(), "run.time_budget_s", "5", "test")
    clock = PlainClock(config.engine.tick_rate_hz)
    result = Runner(load("t.xml", "M", text=text), config, clock, clock.step).run()
    assert result.status == "FAILURE"
    assert "input 'msec' reads {wait} of SubTree instance 'sub', which nothing has written yet" in result.reason
    assert "@" not in result.reason


def test_the_exported_groot_palette_with_built_ins_loads_as_a_model():
    from autotrans.engine.groot import treenodes_model
    from autotrans.engine.registry import default_registry

    palette = treenodes_model(default_registry(), include_builtins=True)
    model = palette.split('<root BTCPP_format="4">')[1].split("</root>")[0]
    assert '<inout_port name="output_key"' in model
    assert run(doc('<BehaviorTree ID="A"><AlwaysSuccess/></BehaviorTree>' + model)) == "SUCCESS"


def test_root_references_inside_a_subtree_and_seeded_keys_reach_the_root_only():
    from autotrans.testing import read_blackboard, seed_blackboard

    text = doc(
        '<BehaviorTree ID="M"><SubTree ID="S" name="sub"/></BehaviorTree>'
        '<BehaviorTree ID="S"><SetBlackboard value="{@source}" output_key="@copied"/></BehaviorTree>'
    )
    loaded = load("t.xml", "M", text=text)
    seed_blackboard({"@source": "from the root"})  # '@' names the root: it cannot reach a scope
    config = set_value(Config(), "run.time_budget_s", "5", "test")
    clock = PlainClock(config.engine.tick_rate_hz)
    assert Runner(loaded, config, clock, clock.step).run().status == "SUCCESS"
    assert read_blackboard("copied") == "from the root"
    with pytest.raises(KeyError):
        read_blackboard("copied", loaded.scopes["sub"])
