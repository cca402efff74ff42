"""Navigate and ReadjustBase on a mocked blackboard with a fake navigation resource; trees/goto.xml loads."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from py_trees.common import Status

from autotrans.behaviours.navigation import Navigate, NavigateError, ReadjustBase, ReadjustBaseError
from autotrans.config import Config, NavigationStackConfig
from autotrans.engine.loader import load
from autotrans.engine.runner import PlainClock, Runner
from autotrans.errors import InputError
from autotrans.experiments import TrialSpec, run_trial
from autotrans.interfaces import Pose2D
from autotrans.skills.navigation.executive import NavigationError, NavigationStatus, PlanReason
from autotrans.skills.navigation.navigation_stack import CANCELLED, RUNNING, ReadjustState
from autotrans.testing import F, FakeClock, R, S, make_node, read_blackboard, seed_blackboard, tick

GOTO = Path(__file__).resolve().parents[2] / "trees" / "goto.xml"


@dataclass
class FakeNavigation:
    """The navigation resource with a scripted goal: the test sets its status, plans and readjust state."""

    goals: list[Pose2D] = field(default_factory=list)
    state: NavigationStatus = NavigationStatus.IDLE
    reasons: tuple[PlanReason, ...] = ()
    abort: tuple[NavigationError, str] = (NavigationError.NONE, "")
    cancels: int = 0
    targets: list[str] = field(default_factory=list)
    readjust: ReadjustState = ReadjustState(CANCELLED, "none")
    readjust_cancels: int = 0
    faced: list[str | None] = field(default_factory=list)

    def start(self, goal: Pose2D, target: str | None = None) -> None:
        self.goals.append(goal)
        self.faced.append(target)
        self.state = NavigationStatus.ACTIVE
        self.reasons = ()

    def status(self) -> NavigationStatus:
        return self.state

    def cancel(self) -> None:
        self.cancels += 1
        if self.state == NavigationStatus.ACTIVE:
            self.state = NavigationStatus.PREEMPTED

    def pose(self) -> Pose2D:
        return Pose2D(1.0, 2.0, 0.5)

    def plans(self) -> int:
        return len(self.reasons)

    def plan_reasons(self) -> tuple[PlanReason, ...]:
        return self.reasons

    def error(self) -> tuple[NavigationError, str]:
        return self.abort

    def start_readjust(self, target: str) -> None:
        self.targets.append(target)
        self.readjust = ReadjustState(RUNNING, f"readjusting toward the {target}")

    def readjust_state(self) -> ReadjustState:
        return self.readjust

    def cancel_readjust(self) -> None:
        self.readjust_cancels += 1
        self.readjust = ReadjustState(CANCELLED, "cancelled")


def navigate(navigation: FakeNavigation, clock: FakeClock | None = None, **ports: str):
    bound = {
        "goal": "{goal}",
        "plans": "{plans}",
        "plan_reasons": "{reasons}",
        "error_code": "{code}",
        "error_msg": "{msg}",
        **ports,
    }
    return make_node("Navigate", ports=bound, resources={"clock": clock or FakeClock(), "navigation": navigation})


def readjust(navigation: FakeNavigation, target: str = "objects", **ports: str):
    bound = {"target": target, "error_code": "{code}", "error_msg": "{msg}", **ports}
    return make_node("ReadjustBase", ports=bound, resources={"clock": FakeClock(), "navigation": navigation})


def test_navigate_runs_while_the_goal_is_active_and_succeeds_at_it_with_the_plan_count():
    navigation = FakeNavigation()
    clock = FakeClock()
    node = navigate(navigation, clock)
    seed_blackboard({"goal": "3;-1.5;0.25"})
    assert tick(node) == R and navigation.goals == [Pose2D(3.0, -1.5, 0.25)]
    navigation.reasons = (PlanReason.INITIAL,)
    clock.advance(10.0)
    assert tick(node) == R and read_blackboard("plans") == 1 and read_blackboard("reasons") == "initial"
    navigation.reasons = (PlanReason.INITIAL, PlanReason.BLOCKED_PATH)
    navigation.state = NavigationStatus.SUCCEEDED
    clock.advance(5.0)
    assert tick(node) == S
    assert read_blackboard("plans") == 2 and read_blackboard("reasons") == "initial;blocked path"
    assert read_blackboard("code") == 0 and navigation.goals == [Pose2D(3.0, -1.5, 0.25)]
    summary = node.summary()
    assert "reached 3;-1.5;0.25 with 2 plan(s) (initial;blocked path) in 15.0 s" in summary
    assert "estimated pose 1;2;0.5" in summary
    assert navigation.cancels == 0


@pytest.mark.parametrize(
    ("code", "expected"),
    [
        (NavigationError.GOAL_IN_OBSTACLE, NavigateError.GOAL_IN_OBSTACLE),
        (NavigationError.CONTROLLER_FAILED, NavigateError.CONTROLLER_FAILED),
        (NavigationError.NO_PLAN, NavigateError.NO_PLAN),
        (NavigationError.OSCILLATING, NavigateError.OSCILLATING),
    ],
)
def test_navigate_fails_with_the_executives_abort_code_and_the_plan_count(code, expected):
    navigation = FakeNavigation()
    node = navigate(navigation, goal="1;1;0")
    assert tick(node) == R
    navigation.reasons = (PlanReason.INITIAL, PlanReason.CONTROLLER_FAILED, PlanReason.AFTER_RECOVERY)
    navigation.state = NavigationStatus.ABORTED
    navigation.abort = (code, "failed to find a valid control, even after 4 recovery behaviour(s)")
    assert tick(node) == F
    assert read_blackboard("code") == expected and read_blackboard("plans") == 3
    assert read_blackboard("msg") == "failed to find a valid control, even after 4 recovery behaviour(s) (3 plan(s))"
    assert read_blackboard("reasons") == "initial;controller failed;after recovery"
    assert node.summary() == ""


def test_navigate_fails_as_preempted_when_the_goal_is_cancelled_elsewhere():
    navigation = FakeNavigation()
    node = navigate(navigation, goal="1;1;0")
    assert tick(node) == R
    navigation.state = NavigationStatus.PREEMPTED
    assert tick(node) == F and read_blackboard("code") == NavigateError.PREEMPTED == 510


def test_halting_navigate_cancels_the_goal_once():
    navigation = FakeNavigation()
    node = navigate(navigation, goal="1;1;0")
    assert tick(node) == R
    node.stop(Status.INVALID)
    assert navigation.cancels == 1 and navigation.state == NavigationStatus.PREEMPTED


def test_navigate_without_a_goal_fails_with_invalid_input_and_starts_nothing():
    navigation = FakeNavigation()
    node = navigate(navigation)
    assert tick(node) == F
    assert read_blackboard("code") == NavigateError.INVALID_INPUT and navigation.goals == []


def test_navigate_times_out_on_the_simulated_clock_and_cancels():
    navigation = FakeNavigation()
    clock = FakeClock()
    node = navigate(navigation, clock, goal="1;1;0", timeout_msec="2000")
    assert tick(node) == R
    clock.advance(2.0)
    assert tick(node) == F and read_blackboard("code") == NavigateError.TIMEOUT and navigation.cancels == 1


def test_readjust_succeeds_when_the_rule_holds():
    navigation = FakeNavigation()
    node = readjust(navigation, "bin")
    assert tick(node) == R and navigation.targets == ["bin"]
    assert node.feedback_message == "readjusting toward the bin"
    navigation.readjust = ReadjustState("SATISFIED", "satisfied (mu_l 0.80 m, mu_r 0.85 m)", 0.8, 0.85)
    assert tick(node) == S and read_blackboard("code") == 0
    assert node.summary() == "readjusted toward the bin in 0.0 s: satisfied (mu_l 0.80 m, mu_r 0.85 m)"


def test_readjust_stopped_with_the_objects_within_reach_succeeds():
    navigation = FakeNavigation()
    node = readjust(navigation)
    assert tick(node) == R
    navigation.readjust = ReadjustState("WITHIN_REACH", "within reach (mu_l 1.05 m, mu_r 0.95 m)", 1.05, 0.95)
    assert tick(node) == S and read_blackboard("code") == 0
    assert node.summary().endswith(": within reach (mu_l 1.05 m, mu_r 0.95 m)")


@pytest.mark.parametrize(
    ("outcome", "code"),
    [
        ("TIME_LIMIT", ReadjustBaseError.TIME_LIMIT),
        ("DISTANCE_LIMIT", ReadjustBaseError.DISTANCE_LIMIT),
        ("ANGLE_LIMIT", ReadjustBaseError.ANGLE_LIMIT),
        ("BLOCKED", ReadjustBaseError.BLOCKED),
        (CANCELLED, ReadjustBaseError.CANCELLED),
        ("SOMETHING_NEW", ReadjustBaseError.CANCELLED),
    ],
)
def test_readjust_fails_with_the_bound_that_stopped_it(outcome, code):
    navigation = FakeNavigation()
    node = readjust(navigation)
    assert tick(node) == R
    navigation.readjust = ReadjustState(outcome, "distance limit (mu_l 2.00 m, mu_r 2.10 m)")
    assert tick(node) == F and read_blackboard("code") == code
    assert read_blackboard("msg").startswith("readjust toward the objects stopped: ")


def test_halting_readjust_cancels_it():
    navigation = FakeNavigation()
    node = readjust(navigation)
    assert tick(node) == R
    node.stop(Status.INVALID)
    assert navigation.readjust_cancels == 1


def test_a_target_other_than_objects_or_bin_is_refused():
    assert ReadjustBase.check({"target": "shelf"}, 0) == ["target='shelf' must be one of objects, bin"]
    assert ReadjustBase.check({"target": "bin"}, 0) == []
    navigation = FakeNavigation()
    node = readjust(navigation, "{target}")
    seed_blackboard({"target": "shelf"})
    assert tick(node) == F and read_blackboard("code") == ReadjustBaseError.BAD_TARGET
    assert navigation.targets == []


def test_both_nodes_need_the_navigation_resource():
    assert set(Navigate.REQUIRES) == set(ReadjustBase.REQUIRES) == {"clock", "navigation"}
    loaded = load(GOTO)
    assert loaded.tree_id == "GoToGoal" and "navigation" in loaded.requires
    clock = PlainClock(40.0)
    with pytest.raises(InputError, match="needs navigation, which a run without a world lacks"):
        Runner(loaded, Config(), clock, clock.step)


def test_goto_xml_defines_goto_and_gotobin_with_navigate_then_readjust():
    for tree_id, target in (("GoTo", "objects"), ("GoToBin", "bin")):
        loaded = load(GOTO, tree_id)
        leaves = [node for node in loaded.root.iterate() if isinstance(node, (Navigate, ReadjustBase))]
        assert [type(node) for node in leaves] == [Navigate, ReadjustBase]
        assert leaves[0].get_input("target") == leaves[1].get_input("target") == target


def test_navigate_tells_the_stack_what_its_goal_faces_and_refuses_an_unknown_target():
    navigation = FakeNavigation()
    node = navigate(navigation, target="bin")
    seed_blackboard({"goal": "3;-1.5;0.25"})
    assert tick(node) == R and navigation.faced == ["bin"]
    plain = FakeNavigation()
    seed_blackboard({"goal": "3;-1.5;0.25"})
    assert tick(navigate(plain)) == R and plain.faced == [None]  # no target: nothing known
    assert Navigate.check({"target": "shelf"}, 0) == ["target='shelf' must be empty or one of objects, bin"]
    wrong = FakeNavigation()
    seed_blackboard({"goal": "3;-1.5;0.25", "target": "shelf"})
    assert tick(navigate(wrong, target="{target}")) == F and read_blackboard("code") == NavigateError.INVALID_INPUT
    assert wrong.goals == []


def test_a_trial_that_navigates_without_its_map_is_refused_naming_the_file_and_how_to_build_it(tmp_path):
    missing = tmp_path / "none.yaml"
    config = dataclasses.replace(Config(), navigation=NavigationStackConfig(map_file=str(missing)))
    out = tmp_path / "run"
    with pytest.raises(InputError) as refused:
        run_trial(TrialSpec(str(GOTO), tree_id="GoTo", config=config, blackboard=(("goal", "1;2;0"),), out=out))
    assert len(refused.value.problems) == 1
    line = refused.value.problems[0]
    assert str(missing) in line and "autotrans map build" in line and "navigation.map_file" in line
    assert not out.exists()


def test_the_trial_finds_the_map_as_given_or_in_the_assets(tmp_path, monkeypatch):
    from autotrans.experiments import trial
    from autotrans.skills.navigation.grid import GridGeometry, OccupancyGrid
    from autotrans.skills.navigation.map_io import save_map

    grid = OccupancyGrid(GridGeometry(4, 3, 0.5, Pose2D(1.0, 2.0, 0.0)), [[0, 0, 100, -1]] * 3)
    save_map(grid, tmp_path / "maps" / "tiny.yaml")
    as_given = dataclasses.replace(
        Config(), navigation=NavigationStackConfig(map_file=str(tmp_path / "maps/tiny.yaml"))
    )
    assert trial._navigation_map(as_given).geometry == grid.geometry
    monkeypatch.setattr("autotrans.package_data.assets_dir", lambda: tmp_path)
    in_assets = dataclasses.replace(Config(), navigation=NavigationStackConfig(map_file="maps/tiny.yaml"))
    assert np.array_equal(trial._navigation_map(in_assets).data, grid.data)


def test_the_trial_localises_the_stack_at_the_start_pose_and_updates_it_before_each_world_step(monkeypatch):
    from autotrans.experiments import trial
    from autotrans.randomness import RandomStreams

    events: list[tuple] = []

    class Stack:
        def initialise(self, pose: Pose2D) -> None:
            events.append(("initialise", pose))

        def update(self, now: float) -> None:
            events.append(("update", now))

    class Clock:
        time = 2.5

        def now(self) -> float:
            return self.time

    class Session:
        world = SimpleNamespace(clock=Clock())
        robot = SimpleNamespace(base_pose=lambda: Pose2D(6.0, 8.0, 0.0))

    built: list[tuple] = []

    def build(robot, grid, config, rng):
        built.append((robot, grid, rng))
        return Stack()

    monkeypatch.setattr("autotrans.skills.navigation.assembly.build_navigation_stack", build)
    stack, step = trial._with_navigation(
        Session(), Config(), "the map", RandomStreams(3), lambda: events.append(("world",))
    )
    assert built[0][1] == "the map" and events == [("initialise", Pose2D(6.0, 8.0, 0.0))]
    step()
    assert events[1:] == [("update", 2.5), ("world",)]


def test_plan_reasons_write_a_run_of_one_reason_once_with_its_count():
    from autotrans.behaviours.navigation import describe_reasons

    reasons = (PlanReason.INITIAL,) + (PlanReason.CONTROLLER_FAILED,) * 12 + (PlanReason.BLOCKED_PATH,)
    assert describe_reasons(reasons) == "initial;controller failed x12;blocked path"
    assert describe_reasons((PlanReason.INITIAL, PlanReason.BLOCKED_PATH)) == "initial;blocked path"
    assert describe_reasons(()) == ""


def test_navigate_records_every_goal_it_gets_in_the_runs_goal_log():
    from autotrans.behaviours.resources import GoalLog

    navigation, clock, goals = FakeNavigation(), FakeClock(), GoalLog()
    resources = {"clock": clock, "navigation": navigation, "goals": goals}
    node = make_node("Navigate", ports={"goal": "{goal}"}, name="to_pick", resources=resources)
    seed_blackboard({"goal": "3;1;0"})
    assert tick(node) == R
    assert goals.open_goal is not None and goals.open_goal.goal == Pose2D(3.0, 1.0, 0.0)
    navigation.reasons = (PlanReason.INITIAL, PlanReason.BLOCKED_PATH)
    navigation.state = NavigationStatus.SUCCEEDED
    clock.advance(4.0)
    assert tick(node) == S
    # A second goal, aborted with a code.
    seed_blackboard({"goal": "9;9;1"})
    node.stop(Status.INVALID)
    assert tick(node) == R
    navigation.reasons = (PlanReason.INITIAL,)
    navigation.state = NavigationStatus.ABORTED
    navigation.abort = (NavigationError.NO_PLAN, "no path")
    clock.advance(2.0)
    assert tick(node) == F
    # A third one, halted while driving.
    node.stop(Status.INVALID)
    assert tick(node) == R
    clock.advance(1.0)
    node.stop(Status.INVALID)
    records = [record.as_dict() for record in goals.records]
    assert [(r["reached"], r["plans"], r["error"], r["start_s"], r["end_s"]) for r in records] == [
        (True, 2, "", 0.0, 4.0),
        (False, 1, "NO_PLAN", 4.0, 6.0),
        (False, 0, "HALTED", 6.0, 7.0),
    ]
    assert records[0]["reasons"] == ["initial", "blocked path"] and records[0]["node"] == "to_pick"
    assert goals.open_goal is None


def test_the_goal_log_ends_an_open_goal_when_the_next_begins_or_the_run_ends():
    from autotrans.behaviours.resources import GoalLog

    goals = GoalLog()
    goals.begin(Pose2D(1.0, 0.0, 0.0), "a", 0.0)
    goals.begin(Pose2D(2.0, 0.0, 0.0), "b", 3.0)
    goals.finish(5.0)
    goals.end(6.0, True, 1, ("initial",), "")  # nothing open: ignored
    assert [(r.error, r.end_s, r.reached) for r in goals.records] == [
        ("PREEMPTED", 3.0, False),
        ("RUN_ENDED", 5.0, False),
    ]
