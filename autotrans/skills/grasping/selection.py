"""Choosing the grasp to execute: the paper's rank R = w * h * v applied among good grasps, not over them.

The paper orders every reachable grasp by R alone, so a grasp far down the detector's list (37th of
50, with no jaw support seen) could be chosen, and R knows nothing of the object (issue 9). Here,
of the reachable grasps (:mod:`autotrans.skills.grasping.feasibility`):

1. jaw support: grasps with fewer than ``min_jaw_contacts`` viable contacts seen on both jaws (the
   score's ``viable_left`` and ``viable_right`` parts) are refused, and those with that many on each
   jaw preferred (a single view rarely sees both contacts: requiring both refused every grasp on
   most tool and bag scenes in benchmarks/bench_grasp_selection.py);
2. object shape, per grasp, from the object cluster its closing region holds most points of:

   - a long object (horizontal extent above ``long_object_length``, or slender: see :func:`is_long`) is held
     near its centroid (within ``centroid_distance``, or as near as any grasp on it comes): a tool gripped far
     from its centre of mass pivots out;
   - on a small object (no longer than ``round_object_size``), the closing line (the height of the
     contacts the jaws meet first) passes at or below the top of the object's widest horizontal
     section: a cap above a fruit's equator is squeezed out of the fingers (a bag, wider low down,
     is held by its knot);

   these are preferences: when no grasp meets them, the grasps are kept as they are;
3. a level closing axis (``grip.max_closing_tilt_deg``), also a preference: objects lying on a support
   show mostly vertical sides, and a squeeze along a line tilted from their normals by more than the
   friction angle pushes them out of the fingers (a standing can gripped with the axis tilted 30 deg
   slipped out in 2 of 8 garbage scenes, issue 9 session 4);
4. quality: only grasps whose detection score is at least ``score_fraction`` of the best remaining
   one's are kept, and R orders those (ties keep the detector's order).

Each step can be turned off in :class:`~autotrans.config.SelectionConfig`, so that
``benchmarks/bench_grasp_selection.py`` measures it alone.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from autotrans.config import GripConfig, GripperConfig, SelectionConfig, SlenderObjectConfig
from autotrans.interfaces import Grasp
from autotrans.skills.grasping.feasibility import FeasibleGrasp


@dataclass(frozen=True)
class ObjectShape:
    """What the selection needs to know of one object cluster (robot base frame, z up).

    Attributes:
        points: (N, 3) the cluster's points.
        centroid: (3,) their mean.
        length: extent along the main horizontal axis of the points (m).
        widest_top: height of the highest horizontal slice at least ``widest_share`` as wide as the widest (m).
        thickness: extent along the points' least principal axis (m), whatever their tilt.
    """

    points: np.ndarray
    centroid: np.ndarray
    length: float
    widest_top: float
    thickness: float = 0.0


def horizontal_extent(points: np.ndarray) -> float:
    """Extent of ``points`` (N, 3) along the main axis of their horizontal spread (m)."""
    xy = np.asarray(points, dtype=float)[:, :2]
    if len(xy) < 2:
        return 0.0
    centred = xy - xy.mean(axis=0)
    _, _, vt = np.linalg.svd(centred, full_matrices=False)
    along = centred @ vt[0]
    return float(along.max() - along.min())


def least_extent(points: np.ndarray) -> float:
    """Extent of ``points`` (N, 3) along their least principal axis (m): a lying tool's thickness."""
    points = np.asarray(points, dtype=float).reshape(-1, 3)
    if len(points) < 3:
        return 0.0
    centred = points - points.mean(axis=0)
    along = centred @ np.linalg.svd(centred, full_matrices=False)[2][-1]
    return float(along.max() - along.min())


def object_shape(points: np.ndarray, config: SelectionConfig) -> ObjectShape:
    """The shape of one cluster: centroid, length and the top of its widest horizontal section.

    Args:
        points: (N, 3) the cluster's points, z up.
        config: slice height, fewest points per slice, share of the widest width.

    Returns:
        The shape; with no slice measured, ``widest_top`` is the cluster's top.
    """
    points = np.asarray(points, dtype=float).reshape(-1, 3)
    z = points[:, 2]
    bottom = float(z.min())
    slice_of = np.floor((z - bottom) / config.slice_height).astype(np.int64)
    heights, widths = [], []
    for index in np.unique(slice_of):
        members = points[slice_of == index]
        if len(members) < config.slice_min_points:
            continue
        heights.append(bottom + (index + 1) * config.slice_height)
        widths.append(horizontal_extent(members))
    if widths:
        wide = np.asarray(widths) >= config.widest_share * max(widths)
        widest_top = float(np.asarray(heights)[wide].max())
    else:
        widest_top = float(z.max())
    return ObjectShape(
        points,
        points.mean(axis=0),
        horizontal_extent(points),
        min(widest_top, float(z.max())),
        least_extent(points),
    )


@dataclass(frozen=True)
class GraspOnObject:
    """Where a grasp meets its object.

    Attributes:
        cluster: index of the object (-1 when its closing region holds no cluster point).
        contact_centre: (3,) mean of the contacts the jaws meet first (robot base frame); NaN without a cluster.
        closing_height: the closing line's height: the contacts' mean z (m); NaN without a cluster.
    """

    cluster: int
    contact_centre: np.ndarray = field(default_factory=lambda: np.full(3, np.nan))
    closing_height: float = float("nan")


def hand_frame(grasp: Grasp, points: np.ndarray) -> np.ndarray:
    """``points`` (N, 3) in the grasp's hand frame: x along the approach, y the closing, z the hand axis."""
    points = np.asarray(points, dtype=float).reshape(-1, 3)
    return np.asarray((points - np.asarray(grasp.position, dtype=float)) @ np.asarray(grasp.rotation, dtype=float))


def in_closing_region(local: np.ndarray, gripper: GripperConfig, half_width: float | None = None) -> np.ndarray:
    """Which points (N, 3), in a grasp's hand frame, lie in the hand's closing region (N,) bool.

    The region is between palm and fingertips along the approach (x), within ``half_width`` of the hand's
    centre across (y; None: between the fully open fingers) and within the hand's height (z).
    """
    half = 0.5 * gripper.max_width if half_width is None else half_width
    return (
        (local[:, 0] >= 0.0)
        & (local[:, 0] <= gripper.hand_depth)
        & (np.abs(local[:, 1]) <= half)
        & (np.abs(local[:, 2]) <= 0.5 * gripper.hand_height)
    )


def grasp_on_object(
    grasp: Grasp, shapes: Sequence[ObjectShape], gripper: GripperConfig, extremal_threshold: float
) -> GraspOnObject:
    """The object a grasp closes on and the contacts its jaws meet first.

    The closing region is the hand's: between palm and fingertips along the approach, between the open
    fingers, across the pads' width. The object is the cluster with most points in it; the contacts are
    its points there within ``extremal_threshold`` of the outermost on either side (the jaws stop on them).

    Args:
        grasp: the grasp, in the clusters' frame.
        shapes: the object clusters.
        gripper: the hand geometry.
        extremal_threshold: contact depth (m), the score's ``grasping.extremal_threshold``.

    Returns:
        The object and contacts, cluster -1 when no cluster point lies in the closing region.
    """
    best, best_count, best_local = -1, 0, np.zeros((0, 3))
    best_points = np.zeros((0, 3))
    for index, shape in enumerate(shapes):
        local = hand_frame(grasp, shape.points)
        inside = in_closing_region(local, gripper)
        count = int(np.count_nonzero(inside))
        if count > best_count:
            best, best_count, best_local, best_points = index, count, local[inside], shape.points[inside]
    if best < 0:
        return GraspOnObject(-1)
    y = best_local[:, 1]
    contacts = (y <= y.min() + extremal_threshold) | (y >= y.max() - extremal_threshold)
    centre = best_points[contacts].mean(axis=0)
    return GraspOnObject(best, centre, float(centre[2]))


def has_jaw_support(grasp: Grasp, min_contacts: int, both: bool = False) -> bool:
    """Whether a jaw (``both``: each jaw) has at least ``min_contacts`` viable contacts seen (the score's parts).

    With ``min_contacts`` 0 every grasp has support, and so has a grasp without those parts (one not scored
    by the detector, e.g. written by hand: its support is unknown, not absent).
    """
    if min_contacts <= 0 or not {"viable_left", "viable_right"} & set(grasp.parts):
        return True
    left = grasp.parts.get("viable_left", 0.0)
    right = grasp.parts.get("viable_right", 0.0)
    return (min(left, right) if both else max(left, right)) >= min_contacts


def centroid_offset(on_object: GraspOnObject, shapes: Sequence[ObjectShape]) -> float:
    """Horizontal distance from a grasp's contact centre to its object's centroid (m); NaN without an object."""
    if on_object.cluster < 0:
        return float("nan")
    return float(np.linalg.norm(on_object.contact_centre[:2] - shapes[on_object.cluster].centroid[:2]))


def is_long(shape: ObjectShape, config: SelectionConfig, slender: SlenderObjectConfig | None = None) -> bool:
    """Whether the long-object rule holds an object near its centroid: longer than ``long_object_length``, or slender.

    Slender (with ``slender``): at least ``min_length`` long and ``length_to_thickness`` times as long as thick,
    as a tool cut off by the basket's walls is, and a bag is not.
    """
    if shape.length > config.long_object_length:
        return True
    return (
        slender is not None
        and slender.length_to_thickness > 0.0
        and shape.length >= slender.min_length
        and shape.length >= slender.length_to_thickness * shape.thickness
    )


def shape_preferred(
    on_object: GraspOnObject,
    shapes: Sequence[ObjectShape],
    config: SelectionConfig,
    nearest_offset: float = 0.0,
    slender: SlenderObjectConfig | None = None,
) -> bool:
    """Whether a grasp meets the shape preferences of its object (True when it meets no known object).

    Args:
        on_object: where the grasp meets its object (:func:`grasp_on_object`).
        shapes: the object clusters.
        config: the preferences.
        nearest_offset: the smallest centroid offset of any grasp on the same object (m): on a long object
            a grasp is preferred within ``centroid_distance`` of its centroid, or of that nearest offset when
            no grasp comes that close.
        slender: which shorter objects count as long too (:func:`is_long`); None: only the long ones.
    """
    if on_object.cluster < 0:
        return True
    shape = shapes[on_object.cluster]
    if config.prefer_centroid and is_long(shape, config, slender):
        allowed = config.centroid_distance + max(0.0, nearest_offset - config.centroid_distance)
        if centroid_offset(on_object, shapes) > allowed + 1e-12:
            return False
    if (
        config.prefer_widest
        and shape.length <= config.round_object_size
        and on_object.closing_height > shape.widest_top + config.widest_tolerance
    ):
        return False
    return True


@dataclass(frozen=True)
class Selection:
    """The grasps in the order they are worth trying, and how many each step kept.

    Attributes:
        ordered: the kept grasps, best first.
        counts: reachable, with jaw support (on both jaws when preferred and any is), shape-preferred,
            left after the closing-tilt preference, within the score fraction.
    """

    ordered: list[FeasibleGrasp]
    counts: dict[str, int]


def closing_tilt_deg(grasp: Grasp) -> float:
    """Angle between a grasp's closing axis and the horizontal plane (deg)."""
    vertical = min(1.0, abs(float(np.asarray(grasp.closing, dtype=float)[2])))
    return float(np.degrees(np.arcsin(vertical)))


def select_grasps(
    reachable: Sequence[FeasibleGrasp],
    shapes: Sequence[ObjectShape],
    config: SelectionConfig,
    gripper: GripperConfig,
    extremal_threshold: float,
    grip: GripConfig | None = None,
    slender: SlenderObjectConfig | None = None,
) -> Selection:
    """Order reachable grasps: jaw support required, shape preferred, R among those near the best score.

    Args:
        reachable: the reachable grasps (robot base frame), in the detector's order or any.
        shapes: the object clusters of the cloud the grasps were found on (:func:`object_shape`).
        config: the selection's switches and thresholds.
        gripper: the hand geometry (the closing region).
        extremal_threshold: contact depth (m), ``grasping.extremal_threshold``.
        grip: the closing-tilt preference (None: no preference).
        slender: slender objects held near their centroid like long ones (None: only long ones).

    Returns:
        The kept grasps, best first, and the counts at each step.
    """
    supported = [g for g in reachable if has_jaw_support(g.grasp, config.min_jaw_contacts)]
    both_jaws = [g for g in supported if has_jaw_support(g.grasp, config.min_jaw_contacts, both=True)]
    if config.prefer_both_jaws and both_jaws:
        supported = both_jaws
    on_objects = [grasp_on_object(g.grasp, shapes, gripper, extremal_threshold) for g in supported]
    nearest: dict[int, float] = {}
    for on_object in on_objects:
        if on_object.cluster >= 0:
            offset = centroid_offset(on_object, shapes)
            nearest[on_object.cluster] = min(nearest.get(on_object.cluster, offset), offset)
    preferred = [
        g
        for g, on_object in zip(supported, on_objects, strict=True)
        if shape_preferred(on_object, shapes, config, nearest.get(on_object.cluster, 0.0), slender)
    ]
    pool = preferred if preferred else supported
    if grip is not None and grip.prefer_level_closing:
        level = [g for g in pool if closing_tilt_deg(g.grasp) <= grip.max_closing_tilt_deg + 1e-9]
        pool = level if level else pool
    if pool and config.score_fraction > 0.0:
        best_score = max(g.grasp.score for g in pool)
        good = [g for g in pool if g.grasp.score >= config.score_fraction * best_score]
    else:
        good = list(pool)
    ordered = sorted(good, key=lambda g: -g.rank)
    counts = {
        "reachable": len(reachable),
        "supported": len(supported),
        "preferred": len(preferred),
        "level": len(pool),
        "good": len(good),
    }
    return Selection(ordered, counts)
