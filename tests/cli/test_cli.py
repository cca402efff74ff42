"""The command line: exit statuses, messages, and the files it writes."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from autotrans.cli import main
from autotrans.engine.loader import read_document

DATA = Path(__file__).resolve().parents[1] / "data" / "trees"


def run(capsys, *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_list_shows_named_trees_with_files_and_descriptions(capsys):
    code, out, _ = run(capsys, "list")
    assert code == 0
    line = next(line for line in out.splitlines() if "TimingDemo" in line)
    assert line.startswith("* TimingDemo") and "timing_demo.xml" in line and "Built-ins only" in line


def test_check_accepts_the_named_trees_and_refuses_bad_files_with_exit_2(capsys):
    code, out, _ = run(capsys, "check")
    assert code == 0 and "timing_demo.xml: ok" in out
    code, _, err = run(capsys, "check", str(DATA / "nav2_navigator.xml"))
    assert code == 2
    assert err.count("unknown node 'RateController'") == 1
    assert all(line.startswith("autotrans: ") for line in err.splitlines())
    assert "Traceback" not in err


def test_render_formats(capsys, tmp_path):
    code, out, _ = run(capsys, "render", "timing_demo", "--format", "text")
    assert code == 0 and 'SubTree Wait "first_wait"' in out and "Sleep msec={short_wait}" in out
    code, out, _ = run(capsys, "render", "TimingDemo", "--format", "dot")
    assert code == 0 and out.startswith("digraph TimingDemo {") and "msec=600" in out
    target = tmp_path / "tree.dot"
    code, _, _ = run(capsys, "render", str(DATA / "groot2_saved.xml"), "--format", "dot", "-o", str(target))
    assert code == 0 and target.read_text().startswith("digraph MainTree")


def test_render_svg_without_graphviz_says_how_to_get_it(capsys, monkeypatch):
    monkeypatch.setattr(shutil, "which", lambda name: None)
    code, _, err = run(capsys, "render", "timing_demo", "--format", "svg", "-o", "x.svg")
    assert code == 2 and "needs Graphviz's `dot` program" in err and not Path("x.svg").exists()


@pytest.mark.skipif(shutil.which("dot") is None, reason="Graphviz's dot program is not installed")
def test_render_svg_with_graphviz(capsys, tmp_path):
    code, _, _ = run(capsys, "render", "timing_demo", "--format", "svg", "-o", str(tmp_path / "t.svg"))
    assert code == 0 and b"<svg" in (tmp_path / "t.svg").read_bytes()


def test_run_writes_the_run_folder_and_exits_0_on_success(capsys, tmp_path):
    out_dir = tmp_path / "run"
    code, out, _ = run(capsys, "run", "timing_demo", "--out", str(out_dir))
    assert code == 0 and "TimingDemo: SUCCESS after 1.550 s simulated" in out
    result = json.loads((out_dir / "result.json").read_text())
    assert result["status"] == "SUCCESS" and result["sim_time_s"] == pytest.approx(1.55)
    records = [json.loads(line) for line in (out_dir / "trace.jsonl").read_text().splitlines()]
    assert records[0]["type"] == "start" and records[-1]["type"] == "end"
    sleeps = [r for r in records if r["type"] == "status" and r["id"] == "Sleep" and r["to"] == "SUCCESS"]
    assert [round(r["t_sim"], 3) for r in sleeps] == [0.4, 1.0]
    writes = [r for r in records if r["type"] == "blackboard"]
    assert writes[0]["key"] == "short_wait" and writes[0]["value"] == "400"
    assert (out_dir / "tree.dot").read_text().startswith("digraph TimingDemo")


def test_run_exits_1_on_failure_and_seeds_the_blackboard(capsys, tmp_path):
    tree = tmp_path / "t.xml"
    tree.write_text(
        '<root BTCPP_format="4"><BehaviorTree ID="T"><Sequence><Sleep msec="{wait}"/>'
        "<AlwaysFailure/></Sequence></BehaviorTree></root>"
    )
    code, out, _ = run(capsys, "run", str(tree), "--bb", "wait=100", "--out", str(tmp_path / "r"))
    assert code == 1 and "T: FAILURE after 0.100 s" in out


def test_run_budget_exhaustion_exits_1(capsys, tmp_path):
    tree = tmp_path / "t.xml"
    tree.write_text('<root BTCPP_format="4"><BehaviorTree ID="T"><Sleep msec="5000"/></BehaviorTree></root>')
    code, out, _ = run(capsys, "run", str(tree), "--budget", "1", "--out", str(tmp_path / "r"))
    assert code == 1 and "BUDGET" in out


def test_run_bad_input_exits_2_and_writes_nothing(capsys, tmp_path):
    out_dir = tmp_path / "never"
    code, _, err = run(capsys, "run", str(DATA / "nav2_navigator.xml"), "--out", str(out_dir))
    assert code == 2 and not out_dir.exists()
    code, _, err = run(capsys, "run", "no_such_tree")
    assert code == 2 and "no_such_tree: not a tree file, nor a named tree" in err
    code, _, err = run(capsys, "run", "timing_demo", "--bb", "oops", "--out", str(out_dir))
    assert code == 2 and "expected key=value" in err and not out_dir.exists()


def test_config_overrides_and_refusals(capsys, tmp_path):
    code, out, _ = run(capsys, "config", "--set", "engine.tick_rate_hz=20")
    assert code == 0 and "tick_rate_hz = 20.0" in out
    code, _, err = run(capsys, "config", "--set", "engine.tick_rate=20")
    assert code == 2 and "unknown key 'engine.tick_rate'" in err
    bad = tmp_path / "bad.toml"
    bad.write_text("[engine]\ntick_rate_hz = 'fast'\n")
    code, _, err = run(capsys, "config", "--config", str(bad))
    assert code == 2 and f"{bad}: engine.tick_rate_hz must be a number" in err


def test_tick_rate_changes_the_quantisation_of_waits(capsys, tmp_path):
    tree = tmp_path / "t.xml"
    tree.write_text('<root BTCPP_format="4"><BehaviorTree ID="T"><Sleep msec="110"/></BehaviorTree></root>')
    code, out, _ = run(capsys, "run", str(tree), "--set", "engine.tick_rate_hz=10", "--out", str(tmp_path / "r"))
    assert code == 0 and "after 0.200 s simulated" in out


def test_nodes_lists_ports_and_exports_a_groot_palette(capsys, tmp_path):
    code, out, _ = run(capsys, "nodes")
    assert code == 0 and "Sleep  [Action, built-in]" in out and "input  msec (int, required)" in out
    palette = tmp_path / "palette.xml"
    code, _, _ = run(capsys, "nodes", "--groot", str(palette), "--with-builtins")
    assert code == 0
    text = palette.read_text()
    assert '<Action ID="Sleep">' in text and '<input_port name="msec" type="int">' in text
    # The palette is itself a valid model: a tree file carrying it loads.
    combined = text.replace("<TreeNodesModel>", '<BehaviorTree ID="T"><AlwaysSuccess/></BehaviorTree><TreeNodesModel>')
    read_document("palette.xml", text=combined)


def test_python_dash_m_runs_the_cli():
    import subprocess
    import sys

    done = subprocess.run([sys.executable, "-m", "autotrans", "--version"], capture_output=True, text=True, check=False)
    assert done.returncode == 0 and done.stdout.startswith("autotrans ")
