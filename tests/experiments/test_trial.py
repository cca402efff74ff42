"""A trial as a library call: TrialSpec in, TrialResult out, the run folder written, without the CLI."""

from __future__ import annotations

import json
import pickle
from pathlib import Path

import pytest

from autotrans.config import Config
from autotrans.errors import InputError
from autotrans.experiments import TrialInterrupted, TrialResult, TrialSpec, run_trial
from autotrans.experiments import trial as trial_module

WALL_CLOCK_FIELDS = {"wall_time_s"}


def tree_file(tmp_path: Path, body: str, name: str = "t.xml") -> str:
    path = tmp_path / name
    path.write_text(f'<root BTCPP_format="4"><BehaviorTree ID="T">{body}</BehaviorTree></root>')
    return str(path)


def records(folder: Path) -> list[dict]:
    return [json.loads(line) for line in (folder / "trace.jsonl").read_text().splitlines()]


def without_wall_clock(result: dict) -> dict:
    return {key: value for key, value in result.items() if key not in WALL_CLOCK_FIELDS}


def test_a_trial_without_a_world_returns_its_result_and_writes_the_folder(tmp_path):
    spec = TrialSpec("timing_demo", out=tmp_path / "run", seed=4)
    result = run_trial(spec)
    assert isinstance(result, TrialResult) and result.succeeded and result.status == "SUCCESS"
    assert result.tree_id == "TimingDemo" and result.world is None and result.folder == tmp_path / "run"
    assert result.run.sim_time == pytest.approx(1.55) and result.run.ticks == 63
    written = json.loads((tmp_path / "run" / "result.json").read_text())
    assert written == json.loads(json.dumps(result.as_dict(), default=str))
    assert written["seed"] == 4 and written["blackboard"]["short_wait"] == "400"
    trace = records(tmp_path / "run")
    assert trace[0]["type"] == "start" and trace[-1]["type"] == "end" and trace[-1]["status"] == "SUCCESS"
    assert (tmp_path / "run" / "tree.dot").read_text().startswith("digraph TimingDemo")


def test_the_spec_is_picklable_and_the_result_a_function_of_it(tmp_path):
    spec = TrialSpec(
        tree_file(tmp_path, '<Sequence><Sleep msec="{wait}"/><AlwaysSuccess/></Sequence>'),
        blackboard=(("wait", "150"),),
        time_budget_s=5.0,
        config=Config(),
    )
    again = pickle.loads(pickle.dumps(spec))
    assert again == spec
    first = run_trial(spec)
    second = run_trial(again)  # same process: nothing of the first trial leaks into the second
    assert first.folder != second.folder  # two runs in the same second get two folders
    assert first.folder.parent == second.folder.parent == Path(Config().run.runs_dir)
    a, b = (json.loads((r.folder / "result.json").read_text()) for r in (first, second))
    assert without_wall_clock(a) == without_wall_clock(b)
    assert a["sim_time_s"] == pytest.approx(0.15) and a["trial"]["time_budget_s"] == 5.0


@pytest.fixture(autouse=True)
def _runs_in_tmp(tmp_path, monkeypatch):
    # Default run folders go under run.runs_dir, relative to the working directory.
    monkeypatch.chdir(tmp_path)


def test_unique_run_folders_in_the_same_second(tmp_path):
    folders = {trial_module.make_unique_run_folder(tmp_path / "runs", "T") for _ in range(3)}
    assert len(folders) == 3 and all(folder.is_dir() for folder in folders)
    names = sorted(folder.name for folder in folders)
    assert names[1] == names[0] + "-2" and names[2] == names[0] + "-3"


def test_a_non_empty_out_folder_is_refused_unless_forced(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "keep.txt").write_text("mine")
    spec = TrialSpec("timing_demo", out=out)
    with pytest.raises(InputError, match="not empty; give a new folder, or --force"):
        run_trial(spec)
    assert sorted(p.name for p in out.iterdir()) == ["keep.txt"]
    result = run_trial(TrialSpec("timing_demo", out=out, force=True))
    assert result.succeeded and (out / "keep.txt").read_text() == "mine" and (out / "result.json").is_file()


def test_ctrl_c_during_the_run_writes_INTERRUPTED_and_closes_the_trace(tmp_path):
    def interrupt(runner):
        if runner.ticks == 5:
            raise KeyboardInterrupt

    spec = TrialSpec(tree_file(tmp_path, '<Sleep msec="10000"/>'), out=tmp_path / "run")
    with pytest.raises(TrialInterrupted) as caught:
        run_trial(spec, on_tick=interrupt)
    result = caught.value.result
    assert result.status == "INTERRUPTED" and result.run.ticks == 5
    written = json.loads((tmp_path / "run" / "result.json").read_text())
    assert written["status"] == "INTERRUPTED" and written["reason"] == "interrupted (Ctrl-C) at tick 5"
    trace = records(tmp_path / "run")
    assert trace[-1]["type"] == "end" and trace[-1]["status"] == "INTERRUPTED"
    halted = [r for r in trace if r["type"] == "status" and r["id"] == "Sleep"]
    assert [(r["from"], r["to"]) for r in halted] == [("INVALID", "RUNNING"), ("RUNNING", "INVALID")]


def test_ctrl_c_while_building_the_world_still_writes_the_result(tmp_path, monkeypatch):
    def interrupted_build(spec, config):
        raise KeyboardInterrupt

    monkeypatch.setattr(trial_module, "_open_session", interrupted_build)
    spec = TrialSpec("timing_demo", world="dock", out=tmp_path / "run")
    with pytest.raises(TrialInterrupted):
        run_trial(spec)
    written = json.loads((tmp_path / "run" / "result.json").read_text())
    assert written["status"] == "INTERRUPTED" and "while building the world" in written["reason"]
    assert [r["type"] for r in records(tmp_path / "run")] == ["start", "end"]


def test_bad_world_input_after_the_folder_was_made_leaves_nothing_behind(tmp_path, monkeypatch):
    def refused_build(spec, config):
        raise InputError("--pick 0,0: inside a wall; choose a free spot")

    monkeypatch.setattr(trial_module, "_open_session", refused_build)
    with pytest.raises(InputError, match="inside a wall"):
        run_trial(TrialSpec("timing_demo", world="dock", out=tmp_path / "run"))
    assert not (tmp_path / "run").exists()


def test_a_tree_that_needs_the_robot_asks_for_the_world_and_nodes_lacking_resources_are_named(tmp_path):
    needs_robot = tree_file(tmp_path, '<RegisterCloud name="look" cloud="{c}"/>')
    loaded = trial_module._load(TrialSpec(needs_robot), Config())
    assert "robot" in loaded.requires
    problems = trial_module.unmet_requirements(loaded.root, trial_module.PLAIN_RESOURCES, "a run without a world")
    assert problems == [f"{needs_robot}:1:45: RegisterCloud 'look' needs robot, which a run without a world lacks"]


def test_blackboard_values_are_checked_against_the_ports_that_read_them(tmp_path):
    tree = tree_file(
        tmp_path,
        '<Sequence><Sleep name="pause" msec="{wait}"/><SetBlackboard value="{wait}" output_key="copy"/></Sequence>',
    )
    with pytest.raises(InputError) as caught:
        run_trial(TrialSpec(tree, blackboard=(("wait", "soon"),), out=tmp_path / "run"))
    (problem,) = caught.value.problems
    assert problem.startswith(f"--bb wait=soon: {tree}:1:")
    assert "Sleep 'pause' reads it as msec, and 'soon' is not" in problem and "(not a whole number)" in problem
    with pytest.raises(InputError, match="'my key' is not a blackboard name"):
        run_trial(TrialSpec(tree, blackboard=(("my key", "1"),)))
    assert not (tmp_path / "run").exists()


@pytest.mark.parametrize("budget", [float("nan"), float("inf"), -1.0])
def test_a_budget_that_is_not_a_finite_positive_number_is_refused(budget):
    with pytest.raises(InputError, match="give a finite number of simulated seconds above 0"):
        run_trial(TrialSpec("timing_demo", time_budget_s=budget))


@pytest.mark.slow
def test_a_trial_in_the_dock_world_is_the_same_for_the_same_seed(tmp_path):
    spec = TrialSpec("plan_grasp", start="pick", objects="tools", seed=2)
    first, second = run_trial(spec), run_trial(spec)
    assert first.succeeded and first.world is not None and first.world["name"] == "dock"
    summaries = dict(first.run.summaries)
    assert "of 50 grasps reachable" in summaries["Sequence/SelectGrasp"]
    a, b = (json.loads((r.folder / "result.json").read_text()) for r in (first, second))
    assert without_wall_clock(a) == without_wall_clock(b)
    assert a["blackboard"]["grasp"]["type"] == "FeasibleGrasp" and len(a["world"]["objects"]) == 4


def test_the_main_trees_model_defaults_seed_its_entries_and_bb_overrides_them(tmp_path):
    path = tmp_path / "m.xml"
    path.write_text(
        '<root BTCPP_format="4"><BehaviorTree ID="T"><Sleep msec="{wait}"/></BehaviorTree>'
        '<TreeNodesModel><SubTree ID="T"><input_port name="wait" default="200"/>'
        '<output_port name="done" default="{x}"/></SubTree></TreeNodesModel></root>'
    )
    by_default = run_trial(TrialSpec(str(path), out=tmp_path / "a"))
    assert by_default.succeeded and by_default.run.sim_time == pytest.approx(0.2)
    assert by_default.blackboard["wait"] == "200" and "done" not in by_default.blackboard
    given = run_trial(TrialSpec(str(path), out=tmp_path / "b", blackboard=(("wait", "100"),)))
    assert given.run.sim_time == pytest.approx(0.1)
    assert "attempts" not in json.loads((tmp_path / "b" / "result.json").read_text())  # no world: none classified


@pytest.mark.parametrize(
    ("requires", "start", "place"),
    [
        ({"robot", "config"}, "auto", "pick"),  # cannot drive there itself
        ({"robot", "navigation"}, "auto", "start"),
        ({"clock"}, "auto", "start"),
        ({"robot"}, "drop", "drop"),
    ],
)
def test_auto_starts_a_tree_that_uses_the_robot_without_navigating_at_the_pick_point(requires, start, place):
    from types import SimpleNamespace

    loaded = SimpleNamespace(requires=requires)
    assert trial_module.start_place(TrialSpec("t", start=start), loaded) == place  # type: ignore[arg-type]
