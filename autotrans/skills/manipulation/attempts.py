"""Classifying a grasp attempt from the world's ground truth: the paper's failure causes, counted.

An attempt is seen four times through the :class:`~autotrans.interfaces.GroundTruth` port: at
perception (when the cloud the grasp came from was taken), after the fingers closed, after the lift,
and after the release over the target container. :func:`classify_attempt` is a pure function of
those snapshots; the rules, in the order they are applied:

1. ``NO_TRAJECTORY``: the arm found no collision-free motion (``motion_failed``); nothing else is asked.
2. ``TWO_OBJECTS``: more than one object touched both fingers after the lift (after the close when
   the attempt ended before the lift).
3. Nothing touched both fingers after the close:
   ``OBJECT_MOVED_BEFORE_GRASP`` when the attempt's object (the one whose centre lay nearest the grasp
   point at perception, within ``target_radius``) had moved farther than ``moved_before_grasp`` by
   then (wind, or the arm pushing it); ``NO_GRIP`` otherwise.
4. ``SLIP_WHILE_LIFTING``: held after the close, nothing held after the lift.
5. ``DROPPED_OUTSIDE_CONTAINER``: an object held after the lift is not inside the target container
   (basket or bin) after the release.
6. ``SUCCESS`` otherwise.

"Held" means touching both fingers. The thresholds are ``config.attempts``'s. This module knows
nothing of the simulator: the snapshots are plain data.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from autotrans.config import AttemptConfig
from autotrans.interfaces import GroundTruth

#: The containers an attempt can deliver into.
CONTAINERS = ("basket", "bin")


class AttemptClass(enum.Enum):
    """How one grasp attempt ended."""

    SUCCESS = "success"
    NO_GRIP = "no_grip"
    SLIP_WHILE_LIFTING = "slip_while_lifting"
    OBJECT_MOVED_BEFORE_GRASP = "object_moved_before_grasp"
    NO_TRAJECTORY = "no_trajectory"
    DROPPED_OUTSIDE_CONTAINER = "dropped_outside_container"
    TWO_OBJECTS = "two_objects"


@dataclass(frozen=True)
class AttemptSnapshot:
    """The world at one moment of an attempt.

    Attributes:
        poses: each object's 4x4 world pose by name.
        held: the objects touching both fingers.
        in_basket: the objects inside the robot's basket.
        in_bin: the objects inside the collection bin.
    """

    poses: dict[str, np.ndarray]
    held: frozenset[str]
    in_basket: frozenset[str]
    in_bin: frozenset[str]

    def inside(self, container: str) -> frozenset[str]:
        """The objects inside ``container`` ("basket" or "bin")."""
        if container not in CONTAINERS:
            raise ValueError(f"container {container!r}: choose one of {', '.join(CONTAINERS)}")
        return self.in_basket if container == "basket" else self.in_bin


def take_snapshot(truth: GroundTruth) -> AttemptSnapshot:
    """What the ground truth says now, as an :class:`AttemptSnapshot`."""
    held = set(truth.touching_finger("left")) & set(truth.touching_finger("right"))
    return AttemptSnapshot(
        poses={name: np.array(pose, dtype=float) for name, pose in truth.object_poses().items()},
        held=frozenset(held),
        in_basket=frozenset(truth.in_basket()),
        in_bin=frozenset(truth.in_bin()),
    )


@dataclass(frozen=True)
class AttemptSnapshots:
    """The snapshots of one attempt; those after the point where the attempt stopped are None.

    Attributes:
        grasp_position: (3,) world position of the chosen grasp (the hand's grasp point).
        perception: at perception, when the grasp's cloud was taken.
        close: after the fingers closed.
        lift: after the lift.
        drop: after the release over the target container.
    """

    grasp_position: Sequence[float]
    perception: AttemptSnapshot
    close: AttemptSnapshot | None = None
    lift: AttemptSnapshot | None = None
    drop: AttemptSnapshot | None = None


def attempt_target(snapshots: AttemptSnapshots, config: AttemptConfig) -> str | None:
    """The attempt's object: the one whose centre lay nearest the grasp point at perception (None beyond the radius)."""
    grasp = np.asarray(snapshots.grasp_position, dtype=float)
    best, best_distance = None, math.inf
    for name, pose in sorted(snapshots.perception.poses.items()):
        distance = float(np.linalg.norm(pose[:3, 3] - grasp))
        if distance < best_distance:
            best, best_distance = name, distance
    return best if best_distance <= config.target_radius else None


def classify_attempt(
    snapshots: AttemptSnapshots, target_container: str, motion_failed: bool, thresholds: AttemptConfig
) -> AttemptClass:
    """How an attempt ended, by the rules of this module's docstring.

    Args:
        snapshots: the attempt's snapshots.
        target_container: where the object was to go, "basket" or "bin".
        motion_failed: the arm found no collision-free trajectory for one of the attempt's motions.
        thresholds: the ``attempts`` config section.

    Raises:
        ValueError: for an unknown container, or when a snapshot the rules need is missing (no close
            snapshot of an attempt whose motions succeeded, no lift after a hold, no drop after a lift).
    """
    if target_container not in CONTAINERS:
        raise ValueError(f"target container {target_container!r}: choose one of {', '.join(CONTAINERS)}")
    if motion_failed:
        return AttemptClass.NO_TRAJECTORY
    close = snapshots.close
    if close is None:
        raise ValueError("an attempt whose motions succeeded needs its snapshot after the close")
    last_hold = snapshots.lift if snapshots.lift is not None else close
    if len(last_hold.held) > 1:
        return AttemptClass.TWO_OBJECTS
    if not close.held:
        target = attempt_target(snapshots, thresholds)
        if target is not None and target in close.poses:
            before = snapshots.perception.poses[target][:3, 3]
            moved = float(np.linalg.norm(close.poses[target][:3, 3] - before))
            if moved > thresholds.moved_before_grasp:
                return AttemptClass.OBJECT_MOVED_BEFORE_GRASP
        return AttemptClass.NO_GRIP
    if snapshots.lift is None:
        raise ValueError("an attempt that held its object after the close needs its snapshot after the lift")
    if not snapshots.lift.held:
        return AttemptClass.SLIP_WHILE_LIFTING
    if snapshots.drop is None:
        raise ValueError("an attempt that lifted its object needs its snapshot after the release")
    if not snapshots.lift.held <= snapshots.drop.inside(target_container):
        return AttemptClass.DROPPED_OUTSIDE_CONTAINER
    return AttemptClass.SUCCESS
