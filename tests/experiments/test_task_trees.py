"""The task trees CollectAll and CollectOneByOne: they load and check, compose GoTo/ClearArea/PickOne, bound every loop.

The in-world tests run `collect_all` through the trial library: metrics.json agrees with result.json's ground
truth, the same seed gives the same metrics.json apart from the wall clock, and bad pick or drop points are refused.
"""

from __future__ import annotations

import io
import json
from collections import Counter
from pathlib import Path
from types import SimpleNamespace

import pytest

from autotrans.behaviours.base import Action
from autotrans.behaviours.grasping import DetectGrasps, DetectGraspsError, ObjectsSeen, SelectGrasp
from autotrans.behaviours.hand import CheckHandState, ComputeDropPoint
from autotrans.behaviours.long_running import ReportsErrors
from autotrans.behaviours.manipulation import ArmFree, DropAt, ExecuteGrasp, MoveArm
from autotrans.behaviours.navigation import ReadjustBase
from autotrans.behaviours.perception import RegisterCloud
from autotrans.behaviours.ports import Ref
from autotrans.cli import main
from autotrans.config import Config
from autotrans.engine.decorators import Repeat, RetryUntilSuccessful
from autotrans.engine.loader import load
from autotrans.engine.registry import BUILTIN_MODULES, Registry, node_classes
from autotrans.engine.runner import PlainClock, Runner, Trace
from autotrans.experiments import TrialSpec, run_trial
from autotrans.experiments.metrics import WALL_CLOCK_FIELDS
from autotrans.experiments.trial import model_defaults

TREES = Path(__file__).resolve().parents[2] / "trees"


def subtree_instances(loaded) -> list[tuple[str, str]]:
    return [(node.subtree_id, node.name) for node in loaded.root.iterate() if getattr(node, "subtree_id", None)]


def test_collect_all_goes_to_the_pile_clears_it_into_the_basket_then_the_basket_into_the_bin():
    loaded = load(TREES / "collect_all.xml")
    assert loaded.tree_id == "CollectAll" and {"navigation", "robot"} <= loaded.requires
    top = [
        pair
        for pair in subtree_instances(loaded)
        if pair[1] in ("to_pick", "floor_to_basket", "to_drop", "basket_to_bin")
    ]
    assert top == [
        ("GoTo", "to_pick"),
        ("ClearArea", "floor_to_basket"),
        ("GoToBin", "to_drop"),
        ("ClearArea", "basket_to_bin"),
    ]
    assert model_defaults(loaded) == {"/max_picks": "30", "/max_failures": "3", "/max_rounds": "3"}


def test_collect_one_by_one_makes_round_trips_until_the_pick_point_looks_empty():
    loaded = load(TREES / "collect_one_by_one.xml")
    assert loaded.tree_id == "CollectOneByOne"
    names = ("to_pick", "nothing_left", "floor_to_basket", "to_drop", "basket_to_bin")
    assert [pair for pair in subtree_instances(loaded) if pair[1] in names] == [
        ("GoTo", "to_pick"),
        ("AreaEmpty", "nothing_left"),
        ("PickOne", "floor_to_basket"),
        ("GoToBin", "to_drop"),
        ("ClearArea", "basket_to_bin"),
    ]
    assert model_defaults(loaded) == {"/max_trips": "20", "/max_failures": "3", "/max_rounds": "3"}


@pytest.mark.parametrize(
    ("name", "targets"),
    [
        ("collect_all", {"floor_to_basket": "objects", "basket_to_bin": "bin"}),
        ("collect_one_by_one", {"basket_to_bin": "bin"}),
    ],
)
def test_each_clearing_round_readjusts_the_base_toward_its_area_before_it_looks_again(name, targets):
    loaded = load(TREES / f"{name}.xml")
    clearings = [node for node in loaded.root.iterate() if getattr(node, "subtree_id", None) == "ClearArea"]
    assert {node.name: node.remapping["readjust_target"] for node in clearings} == targets
    for clearing in clearings:
        [round_] = [
            node
            for node in clearing.iterate()
            if node.name == "Sequence"
            and node.parent.name == "RetryUntilSuccessful"
            and type(node.children[0]).__name__ == "ArmFree"
        ]
        steps = [
            type(child).__name__ if not getattr(child, "subtree_id", None) else child.subtree_id
            for child in round_.children
        ]
        # A blocked arm ends the round at once; else picks, the arm home, a best-effort readjust, the look that decides.
        assert steps == ["ArmFree", "ForceSuccess", "MoveArm", "ForceSuccess", "AreaEmpty"]
        [readjust] = [node for node in round_.children[3].iterate() if isinstance(node, ReadjustBase)]
        assert isinstance(readjust.bindings["target"], Ref)


@pytest.mark.parametrize("name", ["collect_all", "collect_one_by_one"])
def test_every_loop_of_the_task_trees_is_bounded_by_a_port_with_a_default(name):
    loaded = load(TREES / f"{name}.xml")
    loops = [node for node in loaded.root.iterate() if isinstance(node, (Repeat, RetryUntilSuccessful))]
    defaults = model_defaults(loaded)
    assert loops
    for loop in loops:
        binding = loop.bindings["num_cycles" if isinstance(loop, Repeat) else "num_attempts"]
        # Each bound reaches a root entry that the main tree's model fills with a positive default: no -1 (forever).
        assert isinstance(binding, Ref) and int(defaults[binding.key]) > 0, (loop.name, binding)


@pytest.mark.parametrize("name", ["collect_one_by_one", "pick_place"])
def test_a_blocked_arm_ends_the_task_trees_loops_within_the_first_tick_without_moving(name):
    # MoveArm wrote that its recovery did not free the arm: no drive, pick, round or trip may try again.
    loaded = load(TREES / f"{name}.xml")
    clock = PlainClock(40.0)
    stream = io.StringIO()
    runner = Runner(
        loaded,
        Config(),
        clock,
        clock.step,
        robot=SimpleNamespace(clock=clock),  # type: ignore[arg-type]
        navigation=SimpleNamespace(),  # type: ignore[arg-type]
        trace=Trace(stream),
    )
    defaults = {key.removeprefix("/"): value for key, value in model_defaults(loaded).items()}
    runner.seed_blackboard({**defaults, "@arm_blocked": True, "pick_goal": "1;0;0", "drop_goal": "2;0;0"})
    result = runner.run()
    assert result.status == "FAILURE" and runner.ticks == 1
    records = [json.loads(line) for line in stream.getvalue().splitlines()]
    ticked = {record["id"] for record in records if record["type"] == "status"}
    assert "ArmFree" in ticked and not ticked & {"MoveArm", "Navigate", "RegisterCloud", "ExecuteGrasp"}


def fake_leaves(detect_codes: list[int]) -> tuple[Registry, Counter[str]]:
    """The registry with the pick trees' leaves faked: each counts its ticks and succeeds, but DetectGrasps
    fails with ``detect_codes`` one after the other (the last one repeated) and the grasp's own steps,
    which an empty area must never reach, fail."""
    ticks: Counter[str] = Counter()
    registry = Registry()
    for cls in node_classes(BUILTIN_MODULES):
        registry.register(cls, builtin=True)
    for real in (ArmFree, ObjectsSeen):
        registry.register(real)

    def fake(real: type, update) -> type:
        def counted(self):
            ticks[real.NODE_ID] += 1
            return update(self)

        attributes = {"NODE_ID": real.NODE_ID, "PORTS": real.PORTS, "ERROR_CODES": real.ERROR_CODES}
        attributes |= {"update": counted, "initialise": lambda self: self.clear_outcome()}
        return type(f"Fake{real.NODE_ID}", (ReportsErrors, Action), attributes)

    def detect(self):
        code = detect_codes[min(ticks["DetectGrasps"], len(detect_codes)) - 1]
        return self.fail(DetectGraspsError(code), "faked") if code else self.succeed()

    for real in (MoveArm, RegisterCloud, ReadjustBase):
        registry.register(fake(real, lambda self: self.succeed()))
    registry.register(fake(DetectGrasps, detect))
    for real in (SelectGrasp, ExecuteGrasp, CheckHandState, ComputeDropPoint, DropAt):
        registry.register(fake(real, lambda self: self.fail(self.ERROR_CODES["INVALID_INPUT"], "faked")))
    return registry, ticks


def run_clear_area(registry: Registry, source: str) -> str:
    loaded = load(TREES / "pick_place.xml", tree_id="ClearArea", registry=registry)
    clock = PlainClock(40.0)
    runner = Runner(loaded, Config(), clock, clock.step, robot=SimpleNamespace(clock=clock))  # type: ignore[arg-type]
    defaults = {key.removeprefix("/"): value for key, value in model_defaults(loaded).items()}
    runner.seed_blackboard({**defaults, "source": source, "destination": "bin", "readjust_target": "bin"})
    return runner.run().status


def test_an_area_found_empty_is_looked_at_once_more_after_the_readjust_and_not_again_by_each_retry():
    # Over the basket each look is three hand-eye views: retrying the picks on an empty basket cost 9 of them.
    registry, ticks = fake_leaves([DetectGraspsError.NO_OBJECTS])
    assert run_clear_area(registry, "basket") == "SUCCESS"
    assert ticks["RegisterCloud"] == 2 and ticks["ReadjustBase"] == 1  # the pick's look, the verdict's look
    # A grasp that failed for another reason (NO_GRASP) is still tried again, three times per round.
    registry, ticks = fake_leaves([DetectGraspsError.NO_GRASP] * 9 + [DetectGraspsError.NO_OBJECTS])
    assert run_clear_area(registry, "basket") == "SUCCESS"
    assert ticks["DetectGrasps"] == 10 and ticks["ReadjustBase"] == 1


def test_autotrans_check_accepts_both_task_trees_and_list_names_them(capsys):
    assert main(["check", str(TREES / "collect_all.xml"), str(TREES / "collect_one_by_one.xml")]) == 0
    out = capsys.readouterr().out
    assert "collect_all.xml: ok" in out and "collect_one_by_one.xml: ok" in out
    assert main(["list"]) == 0
    listed = capsys.readouterr().out
    assert "* CollectAll" in listed and "* CollectOneByOne" in listed


@pytest.mark.parametrize(
    ("option", "value", "expected"),
    [
        ("--pick", "0,0", "--pick 0,0: inside an obstacle or too near one in world 'dock'"),
        ("--drop", "500,3", "--drop 500,3: off the prior map"),
        ("--pick", "1,2,3,4", "expected X,Y or X,Y,YAW"),
        ("--start", "1,2", "--start '1,2': expected auto, start, pick, drop or a pose X,Y,YAW"),
    ],
)
def test_a_bad_pick_or_drop_point_is_refused_in_one_line_before_the_world_starts(
    capsys, tmp_path, option, value, expected
):
    out = tmp_path / "run"
    assert main(["run", "collect_all", option, value, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and expected in err[0], err
    assert not out.exists()


def wall_clock_free(metrics: dict) -> dict:
    return {key: value for key, value in metrics.items() if key not in WALL_CLOCK_FIELDS}


@pytest.mark.slow
def test_the_same_seed_gives_the_same_metrics_apart_from_the_wall_clock(tmp_path):
    # A short budget at the pick point keeps it cheap: the drive, the readjust and the trace's times all count.
    runs = []
    for index in (1, 2):
        spec = TrialSpec(
            "collect_all", objects="fruits", seed=3, start="pick", time_budget_s=3.0, out=tmp_path / f"r{index}"
        )
        run_trial(spec)
        runs.append(json.loads((tmp_path / f"r{index}" / "metrics.json").read_text()))
    assert runs[0]["sim_time_s"] == pytest.approx(3.0, abs=0.05)
    assert wall_clock_free(runs[0]) == wall_clock_free(runs[1])


@pytest.mark.slow
def test_collect_all_in_the_world_writes_metrics_that_agree_with_the_ground_truth(tmp_path, capsys):
    out = tmp_path / "run"
    code = main(["run", "collect_all", "--objects", "fruits", "--start", "pick", "--budget", "45", "--out", str(out)])
    assert code in (0, 1)
    printed = capsys.readouterr()
    assert "task: " in printed.out and "what ended the run:" in printed.out and f"run folder: {out}" in printed.out
    assert "s simulated]" in printed.err  # the progress lines (a pipe under pytest: one per stage)
    for name in ("trace.jsonl", "trace.btlog", "metrics.json", "result.json", "tree.dot", "map.png"):
        assert (out / name).is_file(), name
    saved = json.loads((out / "result.json").read_text())
    metrics = json.loads((out / "metrics.json").read_text())
    world = saved["world"]
    task = metrics["task"]
    assert (metrics["tree"], metrics["objects"], metrics["status"]) == ("CollectAll", "fruits", saved["status"])
    assert task["objects_total"] == len(world["objects"]) == 6
    assert task["in_bin"] == len(world["in_bin"]) and task["in_basket"] == len(world["in_basket"])
    assert task["left_at_pick"] == len(world["left_at_pick"])
    assert task["success"] == (saved["status"] == "SUCCESS" and len(world["in_bin"]) == 6)
    goals = metrics["navigation"]["goals"]
    assert len(goals) == len(saved["navigation"]) >= 1
    assert goals[0]["stage"] == "pick" and goals[0]["goal"] == pytest.approx(saved["trial"]["pick_goal"], abs=1e-5)
    attempts = saved.get("attempts", [])
    grasping = metrics["grasping"]
    assert grasping["pick"]["attempts"] + grasping["drop"]["attempts"] == len(attempts)
    assert sum(grasping["classes"].values()) == len(attempts)
    assert metrics["stage_times_s"]["pick"]["navigate"], "the drive and readjust at the pick point were timed"
    assert saved["path"]["true"] and len(saved["path"]["true"]) == len(saved["path"]["estimated"])


@pytest.mark.parametrize("name", ["collect_all", "collect_one_by_one"])
def test_groot2s_palette_holds_every_node_the_task_trees_use(name):
    from autotrans.engine.groot import treenodes_model
    from autotrans.engine.registry import default_registry

    registry = default_registry()
    palette = treenodes_model(registry)
    ours = {spec.node_id for spec in registry if not spec.builtin}
    used = {getattr(node, "NODE_ID", "") for node in load(TREES / f"{name}.xml").root.iterate()} & ours
    assert used >= {"Navigate", "ReadjustBase", "RegisterCloud", "DetectGrasps", "ExecuteGrasp", "DropAt"}
    for node_id in used:
        assert f'ID="{node_id}"' in palette, node_id


def test_run_hands_its_options_to_the_trial(monkeypatch, tmp_path):
    import autotrans.experiments as experiments
    from autotrans.interfaces import Pose2D

    seen = {}

    def fake_run_trial(spec, on_tick=None):
        seen["spec"], seen["on_tick"] = spec, on_tick
        raise SystemExit(0)

    monkeypatch.setattr(experiments, "run_trial", fake_run_trial)
    argv = ["run", "collect_all", "--pick", "34,17.5,1.2", "--drop", "50,5.5", "--start", "6,8,0.5"]
    with pytest.raises(SystemExit):
        main([*argv, "--profile", "ideal", "--seed", "7", "--objects", "bags", "--out", str(tmp_path / "r")])
    spec = seen["spec"]
    assert spec.pick == (34.0, 17.5, 1.2) and spec.drop == (50.0, 5.5) and spec.start == Pose2D(6.0, 8.0, 0.5)
    assert spec.config.disturbances.profile == "ideal" and (spec.seed, spec.objects) == (7, "bags")
    assert type(seen["on_tick"]).__name__ == "Progress"


def test_the_work_poses_face_the_points_from_the_start_or_along_the_given_yaw():
    import dataclasses
    import math
    from types import SimpleNamespace

    from autotrans.config import Config
    from autotrans.experiments.trial import work_poses
    from autotrans.interfaces import Pose2D

    @dataclasses.dataclass
    class EmptyScene:  # what approach_pose reads of a scene: the points, the start, no objects in the way
        pick: tuple[float, float] = (34.0, 17.5)
        drop: tuple[float, float] = (50.0, 5.5)
        start: Pose2D = Pose2D(6.0, 17.5, 0.0)
        objects: tuple[str, ...] = ()

    config = Config()
    back = config.robot.camera_target[0]
    session = SimpleNamespace(scene=EmptyScene())
    poses = work_poses(session, TrialSpec("collect_all", drop=(50.0, 5.5, math.pi / 2)), config)
    assert poses["pick_goal"].yaw == pytest.approx(0.0) and poses["pick_goal"].x == pytest.approx(34.0 - back)
    drop = poses["drop_goal"]
    assert drop.yaw == pytest.approx(math.pi / 2)
    assert (drop.x, drop.y) == (pytest.approx(50.0), pytest.approx(5.5 - back))


@pytest.mark.slow
def test_a_pick_point_with_a_heading_builds_the_world(tmp_path):
    # The world takes (x, y) for the pile; the heading is the work pose's (a campaign passes all three).
    spec = TrialSpec("plan_grasp", pick=(34.0, 17.5, 1.2), start="start", time_budget_s=1.0, out=tmp_path / "r")
    result = run_trial(spec)
    assert result.world is not None and result.world["pick"] == [34.0, 17.5]
    saved = json.loads((result.folder / "result.json").read_text())
    assert saved["trial"]["pick"] == [34.0, 17.5, 1.2]
