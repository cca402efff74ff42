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

""Held" means touching both fingers. The thresholds are ``config.attempts``'s. This module knows
nothing of the simulator: the snapshots are plain data.

:class:`AttemptLog` keeps a run's attempts: the arm leaves call it at their stage points (the start of
ExecuteGrasp, after the close, after the lift, after DropAt), it takes the snapshots and classifies each
attempt as soon as its snapshots decide it. An attempt that stops before the snapshots its rule needs
(a timeout, a halt, a hand-state check that ends the pick before the drop) is classified with the world
as it is when the attempt stops, or when the next attempt starts or the run ends, in place of the
missing snapshots; one that held its object after the close but never lifted it is NO_GRIP. Detached
from a ground truth, the log records nothing, so the robot's decisions
never depend on it.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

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


@dataclass
class AttemptRecord:
    """One grasp attempt of a run, as ``result.json`` lists it.

    Attributes:
        index: 0 for the run's first attempt, then 1, 2, ...
        source: where the object was picked from (floor or basket; "" when not said).
        destination: the container it was to go into (basket or bin; None when it never got there).
        target: the attempt's object: nearest the grasp point at perception, else the one object held after
            the close; None when neither.
        grasp_position: the grasp point, world frame (m).
        times: simulated time of each snapshot taken (perception, close, lift, drop) and of the end.
        stages: the arm stages of the attempt (ExecuteGrasp's, then DropAt's), as the nodes' ``stages``.
        attempt_class: how it ended; None while it is open.
        ended_by: what ended it (a stage, a failure's message, or the next attempt or the run's end).
    """

    index: int
    source: str
    grasp_position: tuple[float, float, float]
    destination: str | None = None
    target: str | None = None
    times: dict[str, float] = field(default_factory=dict)
    stages: list[dict[str, Any]] = field(default_factory=list)
    attempt_class: AttemptClass | None = None
    ended_by: str = ""

    def as_dict(self) -> dict[str, Any]:
        """The record as JSON-ready data (the class by its value)."""
        return {
            "index": self.index,
            "class": None if self.attempt_class is None else self.attempt_class.value,
            "target": self.target,
            "source": self.source,
            "destination": self.destination,
            "grasp_position": list(self.grasp_position),
            "times": dict(self.times),
            "stages": list(self.stages),
            "ended_by": self.ended_by,
        }


class AttemptLog:
    """The grasp attempts of one run, classified from the world's ground truth.

    Made detached (records nothing); :meth:`attach` gives it the ground truth, the base's world pose
    (the grasp comes in the robot's base frame, the object poses in the world frame) and the thresholds.
    """

    def __init__(self) -> None:
        self.records: list[AttemptRecord] = []
        self._truth: GroundTruth | None = None
        self._base_to_world: Callable[[], np.ndarray] | None = None
        self._thresholds = AttemptConfig()
        self._open: AttemptRecord | None = None
        self._snapshots: AttemptSnapshots | None = None

    def attach(self, truth: GroundTruth, base_to_world: Callable[[], np.ndarray], thresholds: AttemptConfig) -> None:
        """Record attempts from now on against ``truth``.

        Args:
            truth: the world's ground truth.
            base_to_world: the robot base's 4x4 world pose now.
            thresholds: the ``attempts`` config section.
        """
        self._truth, self._base_to_world, self._thresholds = truth, base_to_world, thresholds

    @property
    def recording(self) -> bool:
        """Whether the log has a ground truth to record against."""
        return self._truth is not None

    @property
    def open_attempt(self) -> AttemptRecord | None:
        """The attempt in progress (begun, not yet classified)."""
        return self._open

    def begin(self, grasp_position: Sequence[float] | np.ndarray, source: str, now: float) -> None:
        """An attempt starts (perception time): snapshot the world; an open attempt is classified first.

        Args:
            grasp_position: (3,) the grasp point, robot base frame.
            source: where the object lies (floor, basket, or "").
            now: simulated time.
        """
        if self._truth is None or self._base_to_world is None:
            return
        self.finish(now, "the next attempt started")
        point = self._base_to_world() @ np.append(np.asarray(grasp_position, dtype=float), 1.0)
        world = (float(point[0]), float(point[1]), float(point[2]))
        self._snapshots = AttemptSnapshots(world, take_snapshot(self._truth))
        self._open = AttemptRecord(len(self.records), source, world, times={"perception": now})
        self._open.target = attempt_target(self._snapshots, self._thresholds)
        self.records.append(self._open)

    def closed(self, now: float, fingers_met: bool = False) -> AttemptClass | None:
        """The fingers closed: snapshot; the class when that decides it.

        Args:
            now: simulated time.
            fingers_met: the fingers closed fully (met): whatever touches both then touches their outsides
                or tips, and nothing is held between them.
        """
        return self._snap("close", now, nothing_held=fingers_met)

    def lifted(self, now: float) -> AttemptClass | None:
        """The lift ended: snapshot; the class when that decides it."""
        return self._snap("lift", now)

    def released(self, destination: str, now: float) -> AttemptClass | None:
        """The drop over ``destination`` (basket or bin) ended: snapshot and classify."""
        if self._open is None:
            return None
        self._open.destination = destination
        return self._snap("drop", now)

    def motion_failed(self, now: float, reason: str) -> AttemptClass | None:
        """No collision-free trajectory (or no IK) for one of the attempt's motions: NO_TRAJECTORY."""
        record = self._open
        if record is None or self._snapshots is None:
            return None
        record.times["end"] = now
        return self._close(classify_attempt(self._snapshots, "basket", True, self._thresholds), reason)

    def add_stages(self, stages: Sequence[dict[str, Any]]) -> None:
        """Add an arm node's stage records to the open attempt (or to the last one, just classified)."""
        record = self._open or (self.records[-1] if self.records else None)
        if record is not None and self._truth is not None:
            record.stages.extend(dict(stage) for stage in stages)

    def finish(self, now: float, reason: str, destination: str | None = None) -> AttemptClass | None:
        """Classify the open attempt with the world now in place of its missing snapshots.

        Args:
            now: simulated time.
            reason: what stopped the attempt (for the record).
            destination: the container it was to go into, when known.
        """
        record, snapshots = self._open, self._snapshots
        if record is None or snapshots is None or self._truth is None:
            return None
        if destination is not None:
            record.destination = destination
        now_seen = take_snapshot(self._truth)
        record.times["end"] = now
        close = snapshots.close or now_seen
        if snapshots.lift is None and close.held:
            # Holding but never lifted (the close did not settle, or the node was halted): no grip to lift by.
            return self._close(AttemptClass.NO_GRIP, reason)
        filled = replace(snapshots, close=close, lift=snapshots.lift or now_seen, drop=snapshots.drop or now_seen)
        container = record.destination
        if container is None:
            # Never released: delivered only if it lies in a container anyway.
            lifted = filled.lift.held if filled.lift is not None else frozenset()
            container = "basket" if lifted and lifted <= now_seen.in_basket else "bin"
        return self._close(classify_attempt(filled, container, False, self._thresholds), reason)

    def _snap(self, moment: str, now: float, nothing_held: bool = False) -> AttemptClass | None:
        record, snapshots = self._open, self._snapshots
        if record is None or snapshots is None or self._truth is None:
            return None
        seen = take_snapshot(self._truth)
        if nothing_held:
            seen = replace(seen, held=frozenset())
        if moment == "close":
            snapshots = replace(snapshots, close=seen)
        elif moment == "lift":
            snapshots = replace(snapshots, lift=seen)
        else:
            snapshots = replace(snapshots, drop=seen)
        self._snapshots = snapshots
        record.times[moment] = now
        if record.target is None and moment == "close" and len(seen.held) == 1:
            # Gripped far from its centre (a bag by its knot): the object between the fingers.
            [record.target] = seen.held
        if moment == "close" and snapshots.close is not None and snapshots.close.held:
            return None  # held: the lift decides (one of two objects may slip)
        # The container matters only to the last rule, which needs the drop snapshot (and so the destination).
        container = record.destination or "basket"
        try:
            attempt_class = classify_attempt(snapshots, container, False, self._thresholds)
        except ValueError:
            return None  # the snapshots so far do not decide it
        record.times["end"] = now
        return self._close(attempt_class, f"after the {moment}")

    def _close(self, attempt_class: AttemptClass, reason: str) -> AttemptClass:
        if self._open is not None:
            self._open.attempt_class = attempt_class
            self._open.ended_by = reason
        self._open, self._snapshots = None, None
        return attempt_class
