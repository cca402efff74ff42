"""Grasp attempts classified from hand-made ground-truth snapshots: one case per class, and the rules' order."""

from __future__ import annotations

import numpy as np
import pytest

from autotrans.config import AttemptConfig
from autotrans.skills.manipulation.attempts import (
    AttemptClass,
    AttemptSnapshot,
    AttemptSnapshots,
    attempt_target,
    classify_attempt,
    take_snapshot,
)

GRASP = (1.0, 0.0, 0.05)
THRESHOLDS = AttemptConfig()


def at(x: float, y: float = 0.0, z: float = 0.05) -> np.ndarray:
    pose = np.eye(4)
    pose[:3, 3] = (x, y, z)
    return pose


def snap(poses=None, held=(), basket=(), bin_=()) -> AttemptSnapshot:
    poses = poses if poses is not None else {"can": at(1.0), "cup": at(1.3)}
    return AttemptSnapshot(poses, frozenset(held), frozenset(basket), frozenset(bin_))


def attempt(close=None, lift=None, drop=None, perception=None) -> AttemptSnapshots:
    return AttemptSnapshots(GRASP, perception or snap(), close, lift, drop)


LIFTED = {"can": at(1.0, z=0.35), "cup": at(1.3)}


def classify(snapshots: AttemptSnapshots, container: str = "basket", motion_failed: bool = False) -> AttemptClass:
    return classify_attempt(snapshots, container, motion_failed, THRESHOLDS)


def test_success_into_the_basket_and_into_the_bin():
    held = attempt(snap(held={"can"}), snap(LIFTED, held={"can"}), snap(basket={"can"}))
    assert classify(held) is AttemptClass.SUCCESS
    into_bin = attempt(snap(held={"can"}), snap(LIFTED, held={"can"}), snap(bin_={"can"}))
    assert classify(into_bin, "bin") is AttemptClass.SUCCESS


def test_dropped_outside_the_target_container():
    # In the basket, but the bin was the target; and on the floor beside the basket.
    in_basket = attempt(snap(held={"can"}), snap(LIFTED, held={"can"}), snap(basket={"can"}))
    assert classify(in_basket, "bin") is AttemptClass.DROPPED_OUTSIDE_CONTAINER
    on_floor = attempt(snap(held={"can"}), snap(LIFTED, held={"can"}), snap())
    assert classify(on_floor) is AttemptClass.DROPPED_OUTSIDE_CONTAINER


def test_no_trajectory_comes_first():
    assert classify(attempt(), motion_failed=True) is AttemptClass.NO_TRAJECTORY
    lifted = attempt(snap(held={"can"}), snap(LIFTED, held={"can"}))
    assert classify(lifted, motion_failed=True) is AttemptClass.NO_TRAJECTORY


def test_no_grip_when_nothing_is_between_the_fingers_and_the_object_stayed():
    pushed = {"can": at(1.04), "cup": at(1.3)}  # 4 cm: what a closing finger that misses does
    assert classify(attempt(snap(pushed))) is AttemptClass.NO_GRIP


def test_object_moved_before_the_grasp():
    blown = {"can": at(1.0, 0.12), "cup": at(1.3)}  # 12 cm sideways between perception and close
    assert classify(attempt(snap(blown))) is AttemptClass.OBJECT_MOVED_BEFORE_GRASP
    # A move is no excuse when the hand still got it.
    got_it = attempt(snap(blown, held={"can"}), snap(LIFTED, held={"can"}), snap(basket={"can"}))
    assert classify(got_it) is AttemptClass.SUCCESS
    # With no object near the grasp point there is no attempt's object to have moved.
    far = attempt(snap(blown), perception=snap({"can": at(1.5), "cup": at(1.8)}))
    assert classify(far) is AttemptClass.NO_GRIP


def test_slip_while_lifting():
    slipped = attempt(snap(held={"can"}), snap(held=()))
    assert classify(slipped) is AttemptClass.SLIP_WHILE_LIFTING


def test_two_objects_at_once():
    both = attempt(snap(held={"can", "cup"}), snap(held={"can", "cup"}), snap(basket={"can", "cup"}))
    assert classify(both) is AttemptClass.TWO_OBJECTS
    # Two at the close, one after the lift: the second fell off, the one carried decides.
    one_left = attempt(snap(held={"can", "cup"}), snap(LIFTED, held={"can"}), snap(basket={"can"}))
    assert classify(one_left) is AttemptClass.SUCCESS


def test_the_attempts_object_is_the_one_nearest_the_grasp_point():
    assert attempt_target(attempt(), THRESHOLDS) == "can"
    assert attempt_target(attempt(perception=snap({"a": at(1.2), "b": at(1.1)})), THRESHOLDS) == "b"
    assert attempt_target(attempt(perception=snap({"a": at(1.2)})), THRESHOLDS) is None


def test_missing_snapshots_and_unknown_containers_are_refused():
    with pytest.raises(ValueError, match="after the close"):
        classify(attempt())
    with pytest.raises(ValueError, match="after the lift"):
        classify(attempt(snap(held={"can"})))
    with pytest.raises(ValueError, match="after the release"):
        classify(attempt(snap(held={"can"}), snap(LIFTED, held={"can"})))
    with pytest.raises(ValueError, match="choose one of basket, bin"):
        classify(attempt(), "box")
    with pytest.raises(ValueError, match="choose one of basket, bin"):
        snap().inside("box")


class FakeTruth:
    """A GroundTruth with fixed answers."""

    def object_names(self) -> tuple[str, ...]:
        return ("can", "cup")

    def object_poses(self) -> dict[str, np.ndarray]:
        return {"can": at(1.0), "cup": at(1.3)}

    def touching_finger(self, finger: str) -> tuple[str, ...]:
        return ("can", "cup") if finger == "left" else ("can",)

    def in_basket(self) -> tuple[str, ...]:
        return ("cup",)

    def in_bin(self) -> tuple[str, ...]:
        return ()

    def on_floor(self) -> tuple[str, ...]:
        return ("can",)


def test_a_snapshot_holds_what_touches_both_fingers():
    snapshot = take_snapshot(FakeTruth())
    assert snapshot.held == {"can"}
    assert snapshot.in_basket == {"cup"} and snapshot.in_bin == frozenset()
    np.testing.assert_array_equal(snapshot.poses["cup"], at(1.3))
