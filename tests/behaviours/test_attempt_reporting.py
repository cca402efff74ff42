"""ExecuteGrasp and DropAt report an attempt's stage points to the run's attempt log (fake arm, fake ground truth)."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest
from robot_fakes import FakeArm, FakeGripper, FakeGroundTruth

from autotrans.config import AttemptConfig, Config
from autotrans.interfaces import Grasp
from autotrans.skills.manipulation.attempts import AttemptClass, AttemptLog
from autotrans.testing import F, FakeClock, R, S, make_node, read_blackboard, seed_blackboard, tick

CONFIG = Config()
CAN_AT = np.array([1.3, 0.1, 0.05])  # robot base frame = world frame here


class ScriptedGripper(FakeGripper):
    """A gripper that calls ``on_close`` / ``on_open`` so the test can change the world as fingers move."""

    def __init__(self, on_close=None, on_open=lambda: None) -> None:
        super().__init__()
        self.on_close, self.on_open = on_close, on_open

    def close(self, force: float) -> None:
        super().close(force)
        if self.on_close is not None:
            self.on_close()
            self.opening = 0.06  # stopped on the object; the fingers meet on nothing

    def open(self, width: float | None = None) -> None:
        super().open(width)
        self.on_open()


def pose_at(xyz) -> np.ndarray:
    pose = np.eye(4)
    pose[:3, 3] = xyz
    return pose


def floor_grasp(x: float = 1.3) -> Grasp:
    """Straight down on the can (the hand base a finger's length above the grasp point)."""
    rotation = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])
    return Grasp(np.array([x, 0.1, 0.08]), rotation, width=0.06)


def world(truth: FakeGroundTruth | None, gripper: ScriptedGripper):
    clock = FakeClock()
    robot = SimpleNamespace(clock=clock, arm=FakeArm(steps=1), gripper=gripper)
    log = AttemptLog()
    resources = {"clock": clock, "robot": robot, "config": CONFIG, "attempts": log}
    if truth is not None:
        resources["ground_truth"] = truth
        log.attach(truth, lambda: np.eye(4), AttemptConfig())
    return robot, resources, log


def run(node, clock, limit: int = 40):
    status = tick(node)
    for _ in range(limit):
        if status != R:
            break
        clock.advance(0.5)
        status = tick(node)
    return status


def grasp_then_drop(truth, gripper, drop: str = "-0.18;0.1;1.25"):
    robot, resources, log = world(truth, gripper)
    ports = {"error_code": "{code}", "error_msg": "{msg}", "attempt": "{attempt}"}
    grasper = make_node("ExecuteGrasp", ports={"grasp": "{grasp}", "source": "floor", **ports}, resources=resources)
    seed_blackboard({"grasp": floor_grasp()})
    assert run(grasper, robot.clock) == S, read_blackboard("msg")
    after_grasp = read_blackboard("attempt") if log.records and log.open_attempt is None else None
    dropper = make_node("DropAt", ports={"pose": drop, **ports}, resources=resources)
    assert run(dropper, robot.clock) == S, read_blackboard("msg")
    return log, after_grasp


def test_a_delivered_object_is_a_success_written_by_drop_at():
    truth = FakeGroundTruth({"can": pose_at(CAN_AT), "cup": pose_at((1.6, -0.3, 0.05))})

    def release() -> None:
        if truth.held:
            truth.basket, truth.held = set(truth.held), set()

    gripper = ScriptedGripper(on_close=lambda: truth.held.add("can"), on_open=release)
    log, after_grasp = grasp_then_drop(truth, gripper)
    assert after_grasp is None  # held after the lift: the drop decides
    assert read_blackboard("attempt") == "success"
    [record] = log.records
    assert record.attempt_class is AttemptClass.SUCCESS and record.target == "can"
    assert (record.source, record.destination) == ("floor", "basket")
    assert list(record.times) == ["perception", "close", "lift", "drop", "end"]
    assert [s["name"] for s in record.stages] == [
        *("open", "pregrasp", "look", "approach", "close", "lift"),
        *("over", "open", "retreat", "home"),
    ]
    assert record.as_dict()["class"] == "success"


def test_a_miss_is_decided_after_the_close_and_the_drop_records_nothing_more():
    truth = FakeGroundTruth({"can": pose_at(CAN_AT)})
    log, after_grasp = grasp_then_drop(truth, ScriptedGripper())
    assert after_grasp == "no_grip" and read_blackboard("attempt") == "no_grip"
    [record] = log.records
    assert record.ended_by == "after the close" and record.destination is None
    assert len(record.stages) == 6  # DropAt had no attempt to report to


def test_an_object_pushed_away_before_the_close_moved_before_the_grasp():
    truth = FakeGroundTruth({"can": pose_at(CAN_AT)})

    def pushed() -> None:
        truth.poses["can"] = pose_at(CAN_AT + [0.2, 0.0, 0.0])

    log, after_grasp = grasp_then_drop(truth, ScriptedGripper(on_close=pushed))
    assert after_grasp == AttemptClass.OBJECT_MOVED_BEFORE_GRASP.value


def test_touching_both_fingers_once_they_met_is_no_grip():
    truth = FakeGroundTruth({"can": pose_at(CAN_AT)})
    gripper = ScriptedGripper()
    gripper.close = lambda force: (truth.held.add("can"), setattr(gripper, "opening", 0.0))  # pressed by the tips
    log, after_grasp = grasp_then_drop(truth, gripper)
    assert after_grasp == "no_grip"


def test_a_slip_while_lifting_and_an_object_dropped_beside_the_basket():
    truth = FakeGroundTruth({"can": pose_at(CAN_AT)})
    robot, resources, log = world(truth, ScriptedGripper(on_close=lambda: truth.held.add("can")))
    follow = robot.arm.follow

    def lift_drops_it(trajectory) -> None:
        if len(robot.arm.followed) == 2:  # pre-grasp and approach done: this is the lift
            truth.held.clear()
        follow(trajectory)

    robot.arm.follow = lift_drops_it
    grasper = make_node("ExecuteGrasp", ports={"grasp": "{grasp}", "attempt": "{attempt}"}, resources=resources)
    seed_blackboard({"grasp": floor_grasp()})
    assert run(grasper, robot.clock) == S and read_blackboard("attempt") == "slip_while_lifting"

    robot.arm.follow = follow
    seed_blackboard({"attempt": ""})
    assert run(grasper, robot.clock) == S and read_blackboard("attempt") == ""  # held: the drop decides
    dropper = make_node("DropAt", ports={"pose": "-0.18;0.1;1.25", "attempt": "{attempt}"}, resources=resources)
    robot.gripper.on_open = truth.held.clear  # falls beside the basket
    assert run(dropper, robot.clock) == S and read_blackboard("attempt") == "dropped_outside_container"
    assert [r.attempt_class for r in log.records] == [
        AttemptClass.SLIP_WHILE_LIFTING,
        AttemptClass.DROPPED_OUTSIDE_CONTAINER,
    ]


def test_a_grasp_out_of_reach_is_no_trajectory():
    truth = FakeGroundTruth({"can": pose_at((3.0, 0.1, 0.05))})
    robot, resources, log = world(truth, ScriptedGripper())
    ports = {"grasp": "{grasp}", "attempt": "{attempt}", "error_code": "{code}"}
    grasper = make_node("ExecuteGrasp", ports=ports, resources=resources)
    seed_blackboard({"grasp": floor_grasp(x=3.0)})
    assert run(grasper, robot.clock) == F and read_blackboard("attempt") == "no_trajectory"
    assert log.records[0].target == "can" and log.records[0].stages[-1]["name"] == "pregrasp"


def test_a_halted_grasp_that_held_nothing_is_classified_when_it_stops():
    truth = FakeGroundTruth({"can": pose_at(CAN_AT)})
    robot, resources, log = world(truth, ScriptedGripper())
    robot.arm.steps = 3
    grasper = make_node("ExecuteGrasp", ports={"grasp": "{grasp}", "attempt": "{attempt}"}, resources=resources)
    seed_blackboard({"grasp": floor_grasp()})
    assert tick(grasper) == R
    # Halted on the way to the pre-grasp, before the look: the hand never went in, no attempt.
    grasper.stop(R.__class__.INVALID)
    assert log.records == []
    # Halted during the approach, after the look began the attempt: classified as the world is then.
    assert tick(grasper) == R
    while grasper.feedback_message != "stage approach":
        assert tick(grasper) == R
    grasper.stop(R.__class__.INVALID)
    assert read_blackboard("attempt") == "no_grip" and log.records[0].ended_by == "cancelled"
    assert log.records[0].times["perception"] == 0.0  # the attempt's perception: ExecuteGrasp's start


@pytest.mark.parametrize("container", ["basket", "bin"])
def test_drop_at_reports_the_container_it_was_given_or_the_one_under_the_point(container):
    truth = FakeGroundTruth({"can": pose_at(CAN_AT)})
    gripper = ScriptedGripper(on_close=lambda: truth.held.add("can"))
    robot, resources, log = world(truth, gripper)

    def release() -> None:
        truth.held.clear()
        (truth.basket if container == "basket" else truth.bin).add("can")

    gripper.on_open = lambda: None
    grasper = make_node("ExecuteGrasp", ports={"grasp": "{grasp}"}, resources=resources)
    seed_blackboard({"grasp": floor_grasp()})
    assert run(grasper, robot.clock) == S
    gripper.on_open = release
    drop = "-0.18;0.1;1.25" if container == "basket" else "1.2;0.3;0.9"
    ports = {"pose": drop, "attempt": "{attempt}", "error_msg": "{msg}"}
    dropper = make_node("DropAt", ports=ports, resources=resources)
    assert run(dropper, robot.clock) == S, read_blackboard("msg")
    assert read_blackboard("attempt") == "success"
    assert log.records[0].destination == container


def test_without_a_ground_truth_the_nodes_work_and_record_nothing():
    robot, resources, log = world(None, ScriptedGripper())
    grasper = make_node("ExecuteGrasp", ports={"grasp": "{grasp}", "attempt": "{attempt}"}, resources=resources)
    seed_blackboard({"grasp": floor_grasp()})
    assert run(grasper, robot.clock) == S
    dropper = make_node("DropAt", ports={"pose": "-0.18;0.1;1.25", "attempt": "{attempt}"}, resources=resources)
    assert run(dropper, robot.clock) == S
    assert log.records == [] and not log.recording
    with pytest.raises(KeyError):
        read_blackboard("attempt")


def test_drop_at_takes_compute_drop_points_point_and_checks_its_container_literal():
    from autotrans.behaviours.manipulation import DropAt, parse_drop_pose
    from autotrans.skills.manipulation.drop_point import DropPoint

    point = DropPoint(np.array([-0.18, 0.1, 1.25]), False, "basket spot 1")
    assert parse_drop_pose(point) == pytest.approx([-0.18, 0.1, 1.25])
    with pytest.raises(ValueError, match="frame 'world'"):
        parse_drop_pose(DropPoint(np.zeros(3), False, "", frame="world"))
    assert DropAt.check({"pose": "1;2;3", "container": "table"}, 0)
    assert DropAt.check({"pose": "1;2;3", "container": "bin"}, 0) == []
