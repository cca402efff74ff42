"""The attempt log: snapshots at the stage points, classes as soon as they are decided, open attempts closed."""

from __future__ import annotations

import numpy as np
from robot_fakes import FakeGroundTruth

from autotrans.config import AttemptConfig
from autotrans.skills.manipulation.attempts import AttemptClass, AttemptLog


def at(x: float, y: float = 0.0, z: float = 0.05) -> np.ndarray:
    pose = np.eye(4)
    pose[:3, 3] = (x, y, z)
    return pose


def can_and_cup(**state: set[str]) -> FakeGroundTruth:
    """A can and a cup on the floor, 0.4 m apart, with what the test says the fingers and containers hold."""
    return FakeGroundTruth({"can": at(11.0), "cup": at(11.4)}, **state)


BASE = at(10.0, z=0.0)  # the robot's base 10 m along x: the grasp (1, 0, 0.05) lies at the can


def attached(world: FakeGroundTruth) -> AttemptLog:
    log = AttemptLog()
    log.attach(world, lambda: BASE, AttemptConfig())
    return log


def test_a_detached_log_records_nothing():
    log = AttemptLog()
    log.begin((1.0, 0.0, 0.05), "floor", 0.0)
    assert log.closed(1.0) is None and log.finish(2.0, "end") is None
    assert log.records == [] and not log.recording and log.open_attempt is None


def test_the_grasp_goes_to_the_world_frame_and_names_the_nearest_object():
    log = attached(can_and_cup())
    log.begin((1.0, 0.0, 0.05), "floor", 0.5)
    record = log.open_attempt
    assert record is not None and record.target == "can"
    assert record.grasp_position == (11.0, 0.0, 0.05) and record.times == {"perception": 0.5}


def test_success_needs_every_snapshot_and_is_decided_at_the_drop():
    truth = can_and_cup()
    log = attached(truth)
    log.begin((1.0, 0.0, 0.05), "floor", 0.0)
    truth.held = {"can"}
    assert log.closed(1.0) is None  # held: the lift decides whether it slips
    truth.poses["can"] = at(11.0, z=0.4)
    assert log.lifted(2.0) is None  # still held: the drop decides
    truth.held, truth.basket = set(), {"can"}
    assert log.released("basket", 3.0) is AttemptClass.SUCCESS
    [record] = log.records
    assert record.as_dict()["class"] == "success" and record.destination == "basket"
    assert record.times == {"perception": 0.0, "close": 1.0, "lift": 2.0, "drop": 3.0, "end": 3.0}
    assert log.open_attempt is None and log.released("basket", 4.0) is None


def test_fingers_that_met_hold_nothing_whatever_touches_them():
    truth = can_and_cup(held={"can"})
    log = attached(truth)
    log.begin((1.0, 0.0, 0.05), "floor", 0.0)
    assert log.closed(1.0, fingers_met=True) is AttemptClass.NO_GRIP


def test_two_objects_are_decided_after_the_lift_not_the_close():
    truth = can_and_cup(held={"can", "cup"})
    log = attached(truth)
    log.begin((1.0, 0.0, 0.05), "floor", 0.0)
    assert log.closed(1.0) is None
    truth.held = {"can"}  # one slid out on the way up
    assert log.lifted(2.0) is None
    log.begin((1.4, 0.0, 0.05), "floor", 3.0)  # never released: the next attempt closes this one
    assert log.records[0].attempt_class is AttemptClass.DROPPED_OUTSIDE_CONTAINER
    assert log.records[0].ended_by == "the next attempt started" and log.open_attempt is log.records[1]


def test_an_attempt_stopped_holding_its_object_before_the_lift_is_no_grip():
    truth = can_and_cup()
    log = attached(truth)
    log.begin((1.0, 0.0, 0.05), "floor", 0.0)
    truth.held = {"can"}
    assert log.finish(1.0, "the gripper did not stop") is AttemptClass.NO_GRIP


def test_an_unreleased_object_that_lies_in_a_container_anyway_is_a_success():
    truth = can_and_cup()
    log = attached(truth)
    log.begin((1.0, 0.0, 0.05), "floor", 0.0)
    truth.held = {"can"}
    log.closed(1.0)
    log.lifted(2.0)
    truth.held, truth.basket = set(), {"can"}  # the hand-state check failed, but it had fallen in
    assert log.finish(5.0, "the run ended") is AttemptClass.SUCCESS


def test_a_motion_failure_is_no_trajectory_and_a_far_grasp_names_the_held_object():
    truth = can_and_cup()
    log = attached(truth)
    log.begin((1.0, 0.0, 0.05), "floor", 0.0)
    assert log.motion_failed(0.5, "no IK") is AttemptClass.NO_TRAJECTORY
    log.begin((1.2, 0.0, 0.30), "floor", 1.0)  # 0.3 m from both centres: no object near
    assert log.open_attempt is not None and log.open_attempt.target is None
    truth.held = {"cup"}
    log.closed(2.0)
    assert log.records[1].target == "cup"
