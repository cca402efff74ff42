"""The BT.CPP v4 XML loader: document structure, node forms, ports, scopes, main tree, errors."""

from __future__ import annotations

import resource
import time
from pathlib import Path

import pytest
from py_trees.common import Status

from autotrans.behaviours.ports import Literal, Ref
from autotrans.config import Config
from autotrans.engine.loader import choose_main, load, read_document
from autotrans.engine.runner import PlainClock, Runner
from autotrans.errors import InputError
from autotrans.testing import read_blackboard

DATA = Path(__file__).resolve().parents[1] / "data" / "trees"


def doc(body: str, attrs: str = "") -> str:
    return f'<root BTCPP_format="4" {attrs}>\n{body}\n</root>\n'


def problems_of(text: str, path: Path = Path("t.xml"), tree_id: str | None = None) -> list[str]:
    with pytest.raises(InputError) as caught:
        load(path, tree_id, text=text)
    return caught.value.problems


def run_to_end(loaded, budget: float = 60.0):
    config = Config()
    clock = PlainClock(config.engine.tick_rate_hz)
    from autotrans.config_loading import set_value

    config = set_value(config, "run.time_budget_s", str(budget), "test")
    return Runner(loaded, config, clock, clock.step).run()


# --- the done-when files ---------------------------------------------------------------------------


def test_groot2_saved_file_loads_and_runs_taking_its_simulated_time():
    loaded = load(DATA / "groot2_saved.xml")
    assert loaded.tree_id == "MainTree"  # no main_tree_to_execute: the tree no other references
    result = run_to_end(loaded)
    assert result.status == "SUCCESS"
    assert result.sim_time == pytest.approx(0.2 + 0.2 + 0.3, abs=1e-9)
    assert result.ticks == 29  # 8 + 8 + 12 periods of 25 ms, and the first tick at t = 0


def test_nav2_navigator_is_refused_naming_each_unknown_id_once_with_its_line():
    with pytest.raises(InputError) as caught:
        load(DATA / "nav2_navigator.xml")
    problems = caught.value.problems
    unknown = [p for p in problems if "unknown node" in p]
    named = [p.split("unknown node '")[1].split("'")[0] for p in unknown]
    assert sorted(named) == sorted(
        [
            "PipelineSequence",
            "ControllerSelector",
            "PlannerSelector",
            "RateController",
            "ComputePathToPose",
            "RecoveryNode",
            "FollowPath",
            "ClearEntireCostmap",
        ]
    )
    assert len(named) == len(set(named))
    rate = next(p for p in unknown if "'RateController'" in p)
    assert rate.startswith(f"{DATA / 'nav2_navigator.xml'}:7:7:")
    assert "also at line 14" in rate
    assert problems[-1].endswith("(`autotrans nodes` lists their ports)")


def test_malformed_xml_reports_file_line_column():
    problems = problems_of(doc('<BehaviorTree ID="A">\n  <Sequence>\n    <AlwaysSuccess>\n  </Sequence>'))
    assert problems == ["t.xml:5:5: malformed XML: mismatched tag"]


def test_entity_expansion_is_refused_at_once_with_bounded_memory():
    # Each entity is ten of the previous one: &l11; would expand to 10**11 copies of "lol".
    lol = '<!ENTITY l0 "lol">' + "".join(f'<!ENTITY l{i} "{f"&l{i - 1};" * 10}">' for i in range(1, 12))
    bomb = f'<?xml version="1.0"?>\n<!DOCTYPE root [{lol}]>\n<root>&l11;</root>'
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    start = time.perf_counter()
    problems = problems_of(bomb)
    assert time.perf_counter() - start < 0.5
    assert resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - before < 50_000  # kB
    assert len(problems) == 1 and problems[0].startswith("t.xml:2:")
    assert "DOCTYPE" in problems[0]


def test_files_over_the_size_limit_are_not_read(tmp_path):
    big = tmp_path / "big.xml"
    big.write_text(doc('<BehaviorTree ID="A"><AlwaysSuccess/></BehaviorTree>') + " " * 2_000_000)
    with pytest.raises(InputError, match="larger than the 1048576-byte limit"):
        load(big)


# --- node forms and ports --------------------------------------------------------------------------


def test_compact_and_explicit_forms_build_the_same_nodes():
    compact = load(
        "t.xml",
        text=doc('<BehaviorTree ID="A"><Sequence><Sleep msec="5"/><AlwaysSuccess name="x"/></Sequence></BehaviorTree>'),
    )
    explicit = load(
        "t.xml",
        text=doc(
            '<BehaviorTree ID="A"><Control ID="Sequence"><Action ID="Sleep" msec="5"/>'
            '<Action ID="AlwaysSuccess" name="x"/></Control></BehaviorTree>'
        ),
    )
    for one, other in zip(compact.root.iterate(), explicit.root.iterate(), strict=True):
        assert (type(one), one.name, getattr(one, "bindings", None)) == (
            type(other),
            other.name,
            getattr(other, "bindings", None),
        )
    assert compact.root.name == "Sequence"  # name defaults to the ID


def test_literals_convert_by_port_type_and_references_bind_blackboard_keys():
    loaded = load(
        "t.xml",
        text=doc(
            '<BehaviorTree ID="A"><Parallel success_count="1" failure_count="{f}">'
            "<AlwaysSuccess/></Parallel></BehaviorTree>"
        ),
    )
    assert loaded.root.bindings == {"success_count": Literal(1, "1"), "failure_count": Ref("/f", "f", "")}


@pytest.mark.parametrize(
    ("attr", "fragment"),
    [
        ('msec="soon"', "Sleep.msec: 'soon' is not an int such as '3'"),
        ('msec="1.5"', "Sleep.msec: '1.5' is not an int"),
        ('msec="-5"', "Sleep.msec: '-5' is below 0; msec cannot be negative"),
        ('msec="\u0663"', "Sleep.msec: '\u0663' is not an int such as '3' (write the number with ASCII digits)"),
        ('msec="{@@k}"', "{@@k} is not a key"),
        ('msec="{}"', "empty blackboard reference"),
    ],
)
def test_bad_literals_are_refused(attr, fragment):
    problems = problems_of(doc(f'<BehaviorTree ID="A">\n<Sleep {attr}/>\n</BehaviorTree>'))
    assert len(problems) == 1 and problems[0].startswith("t.xml:3:1: ") and fragment in problems[0]


def test_missing_required_and_unknown_ports_are_refused():
    problems = problems_of(doc('<BehaviorTree ID="A">\n<Sleep mesc="3"/>\n</BehaviorTree>'))
    assert "t.xml:3:1: Sleep has no port 'mesc' (its ports: msec)" in problems
    assert any(p.startswith("t.xml:3:1: Sleep needs port 'msec'") for p in problems)


def test_output_port_with_literal_is_refused():
    problems = problems_of(doc('<BehaviorTree ID="A"><SetBlackboard value="1" output_key="{}"/></BehaviorTree>'))
    assert "empty blackboard reference" in problems[0]


def test_script_and_underscore_attributes_are_refused():
    problems = problems_of(
        doc(
            '<BehaviorTree ID="A">\n<Sequence _skipIf="x==1">\n<Script code="x:=1"/>\n'
            '<AlwaysSuccess _autoremap="true"/>\n</Sequence>\n</BehaviorTree>'
        )
    )
    assert problems[0].startswith("t.xml:3:1: attribute '_skipIf' is a BT.CPP pre/post-condition script")
    assert problems[1].startswith("t.xml:4:1: 'Script' is a BT.CPP node that autotrans does not support")
    assert len(problems) == 2  # _autoremap off a SubTree is not a port: BT.CPP ignores it, and so do we


def test_children_counts_and_kinds_are_checked():
    problems = problems_of(
        doc(
            '<BehaviorTree ID="A">\n<Inverter>\n<AlwaysSuccess/>\n<AlwaysFailure/>\n'
            '</Inverter>\n</BehaviorTree>\n<BehaviorTree ID="B">\n<Condition ID="Sleep" msec="1">'
            "<AlwaysSuccess/></Condition>\n</BehaviorTree>"
        ),
        tree_id="A",
    )
    assert "t.xml:3:1: Inverter takes exactly 1 child, not 2" in problems
    assert "t.xml:9:1: Sleep takes no children, not 1" in problems
    # BT.CPP looks the ID up and ignores the explicit form's kind, so <Condition ID="Sleep"> is Sleep.
    assert not any("not a Condition" in p for p in problems)


def test_all_problems_are_reported_at_once():
    problems = problems_of(
        doc(
            '<BehaviorTree ID="A">\n<Sequence>\n<Sleep/>\n<Nope/>\n<Repeat num_cycles="x">'
            "<AlwaysSuccess/></Repeat>\n</Sequence>\n</BehaviorTree>"
        )
    )
    assert len(problems) == 4  # missing msec, bad num_cycles, unknown Nope, and the list of known nodes


def test_unknown_ids_get_close_suggestions():
    problems = problems_of(doc('<BehaviorTree ID="A"><Sequnce><AlwaysSuccess/></Sequnce></BehaviorTree>'))
    assert "did you mean 'Sequence'" in problems[0]


# --- document structure ----------------------------------------------------------------------------


def test_main_tree_rules():
    two = doc(
        '<BehaviorTree ID="A"><SubTree ID="B"/></BehaviorTree><BehaviorTree ID="B"><AlwaysSuccess/></BehaviorTree>'
    )
    assert choose_main(read_document("t.xml", text=two)) == "A"  # the one no other tree references
    assert choose_main(read_document("t.xml", text=two), "B") == "B"
    marked = doc(
        '<BehaviorTree ID="A"><AlwaysSuccess/></BehaviorTree><BehaviorTree ID="B"><AlwaysSuccess/></BehaviorTree>',
        'main_tree_to_execute="B"',
    )
    assert choose_main(read_document("t.xml", text=marked)) == "B"
    ambiguous = doc(
        '<BehaviorTree ID="A"><AlwaysSuccess/></BehaviorTree><BehaviorTree ID="B"><AlwaysSuccess/></BehaviorTree>'
    )
    with pytest.raises(InputError, match="pass --tree ID or add main_tree_to_execute"):
        choose_main(read_document("t.xml", text=ambiguous))
    with pytest.raises(InputError, match="no BehaviorTree 'C'"):
        choose_main(read_document("t.xml", text=ambiguous), "C")


def test_include_is_relative_to_the_including_file():
    loaded = load(DATA / "with_include.xml")
    assert [p.name for p in loaded.document.files] == ["with_include.xml", "wait_lib.xml"]
    assert run_to_end(loaded).sim_time == pytest.approx(0.25)


def test_missing_include_and_include_cycles(tmp_path):
    (tmp_path / "a.xml").write_text(
        doc('<include path="b.xml"/><include path="gone.xml"/><BehaviorTree ID="A"><AlwaysSuccess/></BehaviorTree>')
    )
    (tmp_path / "b.xml").write_text(doc('<include path="a.xml"/>'))
    with pytest.raises(InputError) as caught:
        load(tmp_path / "a.xml")
    text = "\n".join(caught.value.problems)
    assert "includes itself again" in text
    assert f"included file {tmp_path / 'gone.xml'} does not exist" in text


def test_subtree_that_includes_itself_is_refused():
    problems = problems_of(
        doc(
            '<BehaviorTree ID="A">\n<SubTree ID="B"/>\n</BehaviorTree>\n<BehaviorTree ID="B">\n'
            '<Sequence><SubTree ID="A"/></Sequence>\n</BehaviorTree>'
        ),
        tree_id="A",
    )
    assert len([p for p in problems if "includes itself" in p]) == 1


def test_treenodes_model_is_validated_against_the_registry():
    problems = problems_of(
        doc(
            '<BehaviorTree ID="A"><AlwaysSuccess/></BehaviorTree>\n<TreeNodesModel>\n'
            '<Action ID="Sleep" editable="true"><input_port name="ms"/></Action>\n'
            '<Condition ID="Sleep"/>\n<Action ID="Teleport"/>\n</TreeNodesModel>'
        )
    )
    assert any("gives Sleep a port 'ms'" in p for p in problems)
    assert any("declares 'Sleep' as a Condition, but it is an Action" in p for p in problems)
    # A model entry for a node the tree does not use is accepted, as BT.CPP does.
    assert not any("Teleport" in p for p in problems)


def test_duplicate_tree_ids_and_bad_structure():
    problems = problems_of(
        doc(
            '<BehaviorTree ID="A"><AlwaysSuccess/></BehaviorTree>\n'
            '<BehaviorTree ID="A"><AlwaysSuccess/></BehaviorTree>\n<Sequence/>\n'
            '<BehaviorTree ID="C"><AlwaysSuccess/><AlwaysSuccess/></BehaviorTree>'
        ),
        tree_id="A",
    )
    assert any("a second BehaviorTree with ID 'A'" in p for p in problems)
    assert any("<Sequence> cannot stand under <root>" in p for p in problems)
    assert any("must hold exactly one root node, not 2" in p for p in problems)


def test_version_3_files_are_refused():
    assert (
        "only version 4"
        in problems_of('<root BTCPP_format="3"><BehaviorTree ID="A"><AlwaysSuccess/></BehaviorTree></root>')[0]
    )


# --- SubTree scopes --------------------------------------------------------------------------------


SCOPES = doc("""
<BehaviorTree ID="Main">
  <Sequence>
    <SetBlackboard value="parent" output_key="shared"/>
    <SubTree ID="Inner" name="private"/>
    <SubTree ID="Inner" name="remapped" result="{out}"/>
    <SubTree ID="Inner" name="auto" _autoremap="true"/>
    <SubTree ID="Wait" name="literal" msec="50"/>
    <SubTree ID="Wait" name="same_name" msec="{=}"/>
  </Sequence>
</BehaviorTree>
<BehaviorTree ID="Inner">
  <Sequence>
    <ForceSuccess><SetBlackboard value="{shared}" output_key="seen"/></ForceSuccess>
    <SetBlackboard value="written" output_key="result"/>
  </Sequence>
</BehaviorTree>
<BehaviorTree ID="Wait"><Sleep msec="{msec}"/></BehaviorTree>
""")


def test_subtree_scopes_remaps_literals_and_autoremap():
    loaded = load("t.xml", text=SCOPES)
    from autotrans.testing import seed_blackboard

    seed_blackboard({"msec": "25"})
    result = run_to_end(loaded)
    assert result.status == "SUCCESS"
    assert read_blackboard("result", loaded.scopes["private"]) == "written"  # private scope
    assert read_blackboard("out") == "written"  # remapped to the parent's {out}
    assert read_blackboard("result") == "written"  # autoremap writes the parent's same-named entry
    assert read_blackboard("seen") == "parent"  # and reads the parent's {shared}
    with pytest.raises(KeyError):
        read_blackboard("seen", loaded.scopes["private"])  # the private scope could not read the parent's entry
    assert read_blackboard("msec", loaded.scopes["literal"]) == "50"  # a literal is the instance's own entry
    assert result.sim_time == pytest.approx(0.05 + 0.025)


def test_a_root_key_with_a_slash_is_not_a_subtree_entry():
    # gtest_subtree's scoping, in our terms: the root's "sub/msg" and instance sub's "msg" are two entries.
    text = doc(
        '<BehaviorTree ID="M"><Sequence><SetBlackboard value="root" output_key="sub/msg"/>'
        '<SubTree ID="S" name="sub"/></Sequence></BehaviorTree>'
        '<BehaviorTree ID="S"><SetBlackboard value="inner" output_key="msg"/></BehaviorTree>'
    )
    loaded = load("t.xml", "M", text=text)
    runner_result = run_to_end(loaded)
    assert runner_result.status == "SUCCESS"
    assert read_blackboard("sub/msg") == "root"
    assert read_blackboard("msg", loaded.scopes["sub"]) == "inner"


def test_two_instances_never_share_state():
    text = doc(
        '<BehaviorTree ID="M"><Sequence><SubTree ID="S"/><SubTree ID="S"/></Sequence></BehaviorTree>'
        '<BehaviorTree ID="S"><SetBlackboard value="1" output_key="{=}"/></BehaviorTree>'
    )
    loaded = load("t.xml", text=text)
    keys = [
        node.bindings["output_key"].key
        for node in loaded.root.iterate()
        if hasattr(node, "bindings") and "output_key" in node.bindings
    ]
    assert len(set(keys)) == 2 and all(key.startswith("/@") for key in keys)
    assert sorted(loaded.scopes) == ["S::1", "S::2"]  # BT.CPP's paths of unnamed instances: ID::uid


def test_duplicate_instance_names_are_refused():
    text = doc(
        '<BehaviorTree ID="M">\n<Sequence><SubTree ID="S" name="x"/>\n<SubTree ID="S" name="x"/></Sequence>'
        '</BehaviorTree><BehaviorTree ID="S"><AlwaysSuccess/></BehaviorTree>'
    )
    problems = problems_of(text, tree_id="M")
    assert problems == [
        "t.xml:4:1: a second SubTree instance named 'x' in BehaviorTree 'M' (the first is at t.xml:3:11); "
        "give each instance its own name, or none"
    ]


def test_autoremap_keeps_private_keys_and_ignores_model_defaults():
    # blackboard.cpp: autoremapping skips keys starting with '_'; xml_parsing.cpp applies model defaults
    # only without _autoremap.
    text = doc(
        '<BehaviorTree ID="M"><Sequence><SetBlackboard value="outer" output_key="_hidden"/>'
        '<SetBlackboard value="40" output_key="msec"/>'
        '<SubTree ID="S" name="auto" _autoremap="true"/></Sequence></BehaviorTree>'
        '<BehaviorTree ID="S"><Sequence><SetBlackboard value="inner" output_key="_hidden"/>'
        '<Sleep msec="{msec}"/></Sequence></BehaviorTree>'
        '<TreeNodesModel><SubTree ID="S"><input_port name="msec" default="500"/></SubTree></TreeNodesModel>'
    )
    loaded = load("t.xml", "M", text=text)
    result = run_to_end(loaded)
    assert result.status == "SUCCESS" and result.sim_time == pytest.approx(0.05)  # 40 ms, not the default 500
    assert read_blackboard("_hidden") == "outer"
    assert read_blackboard("_hidden", loaded.scopes["auto"]) == "inner"


def test_writes_to_an_entry_set_by_a_literal_are_accepted():
    text = doc(
        '<BehaviorTree ID="A"><SubTree ID="B" name="b" out="fixed"/></BehaviorTree><BehaviorTree ID="B">'
        '<SetBlackboard value="1" output_key="out"/></BehaviorTree>'
    )
    loaded = load("t.xml", "A", text=text)
    assert read_blackboard("out", loaded.scopes["b"]) == "fixed"
    assert run_to_end(loaded).status == "SUCCESS"
    assert read_blackboard("out", loaded.scopes["b"]) == "1"


def test_subtree_literal_that_a_port_cannot_take_is_refused():
    text = doc(
        '<BehaviorTree ID="M">\n<SubTree ID="W" msec="soon"/>\n</BehaviorTree>\n'
        '<BehaviorTree ID="W"><Sleep msec="{msec}"/></BehaviorTree>'
    )
    problems = problems_of(text, tree_id="M")
    assert problems == [
        "t.xml:3:1: Sleep.msec (at t.xml:5:22) reads {msec} of SubTree instance 'W::1', which the SubTree sets "
        "to 'soon' is not an int such as '3' (not a whole number)"
    ]


def test_a_bad_model_default_names_the_model_line():
    text = doc(
        '<BehaviorTree ID="M"><SubTree ID="W"/></BehaviorTree>\n'
        '<BehaviorTree ID="W"><Sleep msec="{msec}"/></BehaviorTree>\n'
        '<TreeNodesModel><SubTree ID="W">\n<input_port name="msec" default="later"/></SubTree></TreeNodesModel>'
    )
    problems = problems_of(text, tree_id="M")
    assert len(problems) == 1 and problems[0].startswith("t.xml:5:1: Sleep.msec (at t.xml:3:22)")
    assert "which its model's default sets to 'later' is not an int" in problems[0]


def test_subtree_model_defaults_and_mandatory_ports():
    text = doc(
        '<BehaviorTree ID="M"><Sequence><SubTree ID="W"/><SubTree ID="W" wrong="1"/></Sequence>'
        '</BehaviorTree><BehaviorTree ID="W"><Sleep msec="{msec}"/></BehaviorTree>'
        '<TreeNodesModel><SubTree ID="W"><input_port name="msec" default="50"/></SubTree></TreeNodesModel>'
    )
    # A remap the model does not declare is accepted, as BT.CPP does; the default fills msec.
    assert run_to_end(load("t.xml", "M", text=text)).sim_time == pytest.approx(0.1)
    mandatory = text.replace(' default="50"', "")
    problems = problems_of(mandatory, tree_id="M")
    assert len(problems) == 2 and all("leaves port 'msec' unmapped" in p for p in problems)
    assert "and its model (t.xml:2:" in problems[0]


def test_missing_blackboard_entry_fails_the_leaf_with_a_reason():
    loaded = load("t.xml", text=doc('<BehaviorTree ID="A"><Sleep msec="{never_written}"/></BehaviorTree>'))
    result = run_to_end(loaded)
    assert result.status == Status.FAILURE.value
    assert "reads {never_written}, which nothing has written yet" in result.reason


def test_time_budget_stops_a_forever_tree():
    loaded = load(
        "t.xml", text=doc('<BehaviorTree ID="A"><Repeat num_cycles="-1"><AlwaysSuccess/></Repeat></BehaviorTree>')
    )
    result = run_to_end(loaded, budget=1.0)
    assert result.status == "BUDGET" and result.sim_time <= 1.0


def test_parallel_counts_that_can_never_be_reached_are_refused():
    problems = problems_of(
        doc(
            '<BehaviorTree ID="A">\n<Parallel success_count="3"><AlwaysSuccess/><AlwaysSuccess/>'
            "</Parallel>\n</BehaviorTree>"
        )
    )
    assert problems == ["t.xml:3:1: Parallel: success_count=3 can never be reached with 2 children"]
    # Zero and counts below -(n+1) are thresholds of 0 in BT.CPP's parallel_node.cpp: accepted.
    for count in ('success_count="0"', 'failure_count="-3"', 'success_count="-9"'):
        load("t.xml", text=doc(f'<BehaviorTree ID="A"><Parallel {count}><AlwaysSuccess/></Parallel></BehaviorTree>'))


def test_a_parallel_threshold_read_from_the_blackboard_above_the_children_is_an_error():
    from autotrans.testing import seed_blackboard

    loaded = load(
        "t.xml",
        text=doc(
            '<BehaviorTree ID="A">\n<Parallel success_count="{need}"><AlwaysSuccess/></Parallel>\n</BehaviorTree>'
        ),
    )
    seed_blackboard({"need": "2"})
    result = run_to_end(loaded)
    assert result.status == "ERROR"
    assert result.reason.startswith("t.xml:3:1: Parallel: success_count is 2, more than its 1 child")


def test_watch_draws_the_live_tree(capsys, tmp_path):
    from autotrans.cli import main

    tree = tmp_path / "t.xml"
    tree.write_text(doc('<BehaviorTree ID="T"><Sleep msec="50"/></BehaviorTree>'))
    assert main(["run", str(tree), "--watch", "--speed", "0", "--out", str(tmp_path / "r")]) == 0
    out = capsys.readouterr().out
    # Into a pipe: a line per change of the running node (with its feedback), then the final tree.
    assert "t =    0.000 s  tick 1  Sleep 'Sleep': 0 of 50 ms" in out and "Sleep msec=50" in out


TREE = '<BehaviorTree ID="A"><AlwaysSuccess/></BehaviorTree>'


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("<tree/>", 't.xml:1:1: the top element is <tree>; a tree file starts with <root BTCPP_format="4">'),
        ("", "t.xml:1:1: malformed XML: no element found"),
        (doc(""), "t.xml: the file defines no <BehaviorTree>"),
        (doc(TREE, 'color="red"'), "t.xml:1:1: <root> has no attribute 'color'"),
        (doc("<BehaviorTree><AlwaysSuccess/></BehaviorTree>" + TREE), "<BehaviorTree> needs an ID attribute"),
        (doc('<BehaviorTree ID="A"><AlwaysSuccess ID="X"/></BehaviorTree>'), "ID belongs only to the explicit form"),
        (doc('<BehaviorTree ID="A"><Action name="x"/></BehaviorTree>'), "<Action> needs an ID attribute"),
        (
            doc(
                '<BehaviorTree ID="A"><SubTree ID="B" _autoremap="yes"/></BehaviorTree><BehaviorTree ID="B">'
                "<AlwaysSuccess/></BehaviorTree>"
            ),
            '_autoremap="yes" must be true or false',
        ),
        (
            doc(
                '<BehaviorTree ID="A"><SubTree ID="B"><AlwaysSuccess/></SubTree></BehaviorTree><BehaviorTree ID="B">'
                "<AlwaysSuccess/></BehaviorTree>"
            ),
            "a <SubTree> takes no children",
        ),
        (
            doc('<BehaviorTree ID="A"><SubTree ID="Nowhere"/></BehaviorTree>'),
            "SubTree 'Nowhere' names no BehaviorTree of this file or its includes (trees: A)",
        ),
        (
            doc(
                '<BehaviorTree ID="A"><SubTree ID="B" _while="x"/></BehaviorTree><BehaviorTree ID="B"><AlwaysSuccess/>'
                "</BehaviorTree>"
            ),
            "attribute '_while' is a BT.CPP pre/post-condition script",
        ),
        (doc("<include/>" + TREE), "<include> needs a path attribute"),
        (doc('<include ros_pkg="nav2" path="x.xml"/>' + TREE), "<include ros_pkg=...> needs ROS"),
        (
            doc('<BehaviorTree ID="A"><B/></BehaviorTree><BehaviorTree ID="B"><AlwaysSuccess/></BehaviorTree>'),
            '<B> names a tree; instantiate it with <SubTree ID="B"/>',
        ),
        (doc(TREE + "<TreeNodesModel><Action/></TreeNodesModel>"), "<Action> in the TreeNodesModel needs an ID"),
        (
            doc(TREE + '<TreeNodesModel><Action ID="Sleep"><input_port/></Action></TreeNodesModel>'),
            "<input_port> needs a name",
        ),
        (
            doc(TREE + '<TreeNodesModel><Action ID="Sleep"><output_port name="msec"/></Action></TreeNodesModel>'),
            "the model declares Sleep.msec as output, but it is an input port",
        ),
        (doc(TREE + "<TreeNodesModel/><TreeNodesModel/>"), "a file may hold only one <TreeNodesModel>"),
        (doc(TREE + '<TreeNodesModel><Thing ID="x"/></TreeNodesModel>'), "<Thing> cannot stand in a TreeNodesModel"),
        (doc('<BehaviorTree ID="A"><SetBlackboard value="1" output_key=""/></BehaviorTree>'), "name the entry"),
    ],
)
def test_error_messages(text, message):
    problems = problems_of(text, tree_id="A" if 'ID="A"' in text else None)
    assert any(message in p for p in problems), problems
