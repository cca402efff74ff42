"""Low objects (a crushed can, bottle or cup lying 2-4 cm high): gripped straight down, fingertips low.

On the floor, and on the basket's bottom when ``flat_objects.in_basket`` is on.

The detector searches the object clusters with the floor removed, and SelectGrasp backs a grasp off until its
lowest fingertip corner is ``grip.support_clearance`` over the support (``execution.clear_of_support``). A
hand tilted about its approach then keeps the other finger high: with the 2F-85's fingers 9.5 cm apart, a
closing axis 12 deg off level raises it 2 cm, above most of a 3 cm body, and the pads close over it (the
session-8 campaign: no grip on every crushed lying object, chosen grasps tilted 15-40 deg). A hand straight
down, closing level across the object's narrow width with its fingertips 4-5 mm over the floor, lifted each of
them (a focused scene of four crushed objects alone on the floor). On a flat top the normals all point up, so
the detector's near-vertical hands lean by the depth noise; on an object whose seen top is within
``flat_objects.max_height`` of the support such a grasp (approach within ``flat_objects.level_max_tilt_deg``
of straight down) is levelled: turned straight down with its closing axis made horizontal, its fingertips put
``flat_objects.tip_clearance`` over the support (a straight-down hand has no corner lower than its tips; a
crushed can's widest section is 1.3-1.6 cm up, and pads from 12 mm let the squeeze roll it out), slid toward
the object's centroid and centred on its section across the closing axis. A levelled grasp whose section fits
between the open fingers is suited; the other grasps on low objects are tried last.
A few numpy lines on the cluster and the hand's frame: no library computes this.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

import numpy as np

from autotrans.config import FlatObjectConfig, GripperConfig
from autotrans.interfaces import Grasp
from autotrans.skills.grasping.centring import grasp_cluster, section_ends


def object_height(points: np.ndarray, support_height: float, top_share: float) -> float:
    """How high (m) an object's cluster rises above the support: its ``1 - top_share`` quantile of z.

    Args:
        points: (N, 3) the cluster, z up; at least one point.
        support_height: the support's height (m).
        top_share: the share of the highest points set aside as depth noise.

    Returns:
        The height above the support.
    """
    z = np.asarray(points, dtype=float).reshape(-1, 3)[:, 2]
    return float(np.quantile(z, 1.0 - top_share)) - support_height


def levelled(
    grasp: Grasp, support_height: float, gripper: GripperConfig, tip_clearance: float, max_tilt_deg: float
) -> Grasp | None:
    """The grasp turned straight down, closing level, fingertips ``tip_clearance`` over the support.

    The fingertips' centre keeps its place across; the closing axis is the old one's horizontal part.

    Args:
        grasp: the grasp (hand base position, rotation [approach, closing, axis]), z up.
        support_height: the support's height (m).
        gripper: the hand geometry.
        tip_clearance: the fingertips' height over the support (m).
        max_tilt_deg: only a grasp approaching within this of straight down, closing within it of level, is levelled.

    Returns:
        The levelled grasp, or None when the grasp is tilted further.
    """
    rotation = np.asarray(grasp.rotation, dtype=float)
    approach, closing = rotation[:, 0], rotation[:, 1]
    limit = math.cos(math.radians(max_tilt_deg))
    level = np.array([closing[0], closing[1], 0.0])
    if -float(approach[2]) < limit - 1e-12 or float(np.linalg.norm(level)) < limit - 1e-12:
        return None
    level /= np.linalg.norm(level)
    down = np.array([0.0, 0.0, -1.0])
    tip = np.asarray(grasp.position, dtype=float) + gripper.hand_depth * approach
    position = np.array([tip[0], tip[1], support_height + tip_clearance + gripper.hand_depth])
    return dataclasses.replace(grasp, position=position, rotation=np.column_stack([down, level, np.cross(down, level)]))


def fitted(
    grasp: Grasp, points: np.ndarray, gripper: GripperConfig, opening: float, config: FlatObjectConfig, end_share: float
) -> Grasp | None:
    """The grasp moved along its closing axis to centre the object's section; None when it does not fit.

    First slid along its hand axis toward the cluster's centroid, by at most ``flat_objects.max_slide``.
    Fits: the section (its ``end_share`` quantiles across) is at most the opening less
    ``flat_objects.room_a_side`` a side, and lies within ``flat_objects.max_centring`` of the hand's centre.

    Args:
        grasp: a levelled grasp.
        points: (N, 3) its object's cluster.
        gripper: the hand geometry.
        opening: the hand's opening (m).
        config: the room a side and the largest moves.
        end_share: the share of the section's points set aside at each end (``hand_fit.end_share``: depth noise).

    Returns:
        The centred grasp, or None.
    """
    # Slide along the hand's axis (the object's length, for a hand closing across it) to the cluster's centroid:
    # near an end the section tapers (a can's bevel) and the pads close past it.
    rotation = np.asarray(grasp.rotation, dtype=float)
    axis = rotation[:, 2]
    offset = np.asarray(points, dtype=float).reshape(-1, 3).mean(axis=0) - np.asarray(grasp.position, dtype=float)
    slide = float(np.clip(offset @ axis, -config.max_slide, config.max_slide))
    grasp = dataclasses.replace(grasp, position=np.asarray(grasp.position, dtype=float) + slide * axis)
    ends = section_ends(grasp, points, gripper, end_share)
    if ends is None:
        return None
    low, high = ends
    middle = 0.5 * (low + high)
    if high - low > opening - 2.0 * config.room_a_side or abs(middle) > config.max_centring:
        return None
    position = np.asarray(grasp.position, dtype=float) + middle * np.asarray(grasp.closing, dtype=float)
    return dataclasses.replace(grasp, position=position)


@dataclasses.dataclass(frozen=True)
class LowObjectGrasps:
    """The grasps after the low-object pass, in the input order.

    Attributes:
        grasps: each grasp, levelled and centred when it is suited to a low object, else as it came.
        suited: whether it is a levelled grasp on a low object that fits the open hand.
        deferred: whether it lies on a low object and is not suited (tried after every other grasp).
    """

    grasps: list[Grasp]
    suited: list[bool]
    deferred: list[bool]


def low_object_grasps(
    grasps: Sequence[Grasp],
    clusters: Sequence[np.ndarray],
    support_height: float,
    gripper: GripperConfig,
    config: FlatObjectConfig,
    openings: Sequence[float],
    end_share: float,
) -> LowObjectGrasps:
    """Level the grasps on low objects (:func:`levelled`, :func:`fitted`) and mark the others on them deferred.

    Args:
        grasps: the grasps (backed off the support), z up.
        clusters: the object clusters, same frame.
        support_height: the support's height (m).
        gripper: the hand geometry.
        config: the low-object settings; with ``prefer_low_pads`` off every grasp is returned as it is.
        openings: each grasp's opening on the approach (m).
        end_share: the section ends' noise share (``hand_fit.end_share``).

    Returns:
        The grasps and their flags.
    """
    out, suited, deferred = list(grasps), [False] * len(grasps), [False] * len(grasps)
    if not config.prefer_low_pads or not clusters:
        return LowObjectGrasps(out, suited, deferred)
    heights: dict[int, float] = {}
    for i, (grasp, opening) in enumerate(zip(grasps, openings, strict=True)):
        points = grasp_cluster(grasp, clusters, gripper)
        if points is None:
            continue
        key = id(points)
        if key not in heights:
            heights[key] = object_height(points, support_height, config.top_share)
        if heights[key] > config.max_height:
            continue
        flat = levelled(grasp, support_height, gripper, config.tip_clearance, config.level_max_tilt_deg)
        placed = None if flat is None else fitted(flat, points, gripper, opening, config, end_share)
        if placed is None:
            deferred[i] = True
        else:
            out[i], suited[i] = placed, True
    return LowObjectGrasps(out, suited, deferred)
