"""Centring a grasp's fingers on its object along the closing axis.

GPD places a candidate where its fingers, at the grasp's own width, are free of the cloud; the executed
hand opens wider (fully on the floor, the width and a margin in the basket), and the 2F-85's 85 mm leave
1-1.5 cm a side around a 6.6 cm can or a 7-9 cm paper cup. A candidate 1 cm off the object's middle
then puts a fingertip on the object's top as the hand goes down: the finger pushes it (a lying cup
rolled away, issue 9 session 5) or the close pinches it off-centre and squeezes it out. The grasp is
therefore moved along its closing axis so that the object's section between the pads is centred: the
section is the object cluster's points within the hand's slab (the fingers' height across, palm to
fingertips along the approach) at any lateral distance, its ends taken at the ``hand_fit.end_share``
quantiles (depth noise). Only sections that fit the open hand with ``hand_fit.min_clearance`` a side
are centred, and by at most ``hand_fit.max_shift``. Feasibility is checked after, on the moved grasp.

A few numpy lines over the cluster: no library does this.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

import numpy as np

from autotrans.config import GripperConfig, HandFitConfig
from autotrans.interfaces import Grasp
from autotrans.skills.grasping.selection import hand_frame, horizontal_extent, in_closing_region


def section_ends(
    grasp: Grasp, points: np.ndarray, gripper: GripperConfig, end_share: float
) -> tuple[float, float] | None:
    """The ends (m, along the closing axis from the hand's centre) of the object's section in the hand's slab.

    Args:
        grasp: the grasp (hand base, rotation [approach, closing, axis]).
        points: (N, 3) the object's points, the grasp's frame.
        gripper: the hand's depth and height.
        end_share: the share of the section's points set aside at each end (noise).

    Returns:
        (low, high), or None when no point lies in the slab.
    """
    local = hand_frame(grasp, points)
    # The slab: the closing region without the fingers' limit across.
    across = local[in_closing_region(local, gripper, math.inf), 1]
    if not len(across):
        return None
    return float(np.quantile(across, end_share)), float(np.quantile(across, 1.0 - end_share))


def centred(grasp: Grasp, points: np.ndarray, gripper: GripperConfig, opening: float, config: HandFitConfig) -> Grasp:
    """The grasp moved along its closing axis to centre the object's section between the open fingers.

    Args:
        grasp: the grasp.
        points: (N, 3) the points of the grasp's object (its cluster), the grasp's frame.
        gripper: the hand geometry.
        opening: how wide the hand opens on the approach (m).
        config: the quantiles, the clearance and the largest shift.

    Returns:
        The moved grasp, or ``grasp`` itself when there is no section, it does not fit, it lies outside the
        open fingers, or it is centred.
    """
    ends = section_ends(grasp, points, gripper, config.end_share)
    if ends is None or len(points) < config.cluster_points:
        return grasp
    low, high = ends
    if high - low > opening - 2.0 * config.min_clearance or high < -0.5 * opening or low > 0.5 * opening:
        return grasp  # too wide to centre, or not between the open fingers at all
    shift = float(np.clip(0.5 * (low + high), -config.max_shift, config.max_shift))
    if abs(shift) < 1e-4:
        return grasp
    position = np.asarray(grasp.position, dtype=float) + shift * np.asarray(grasp.closing, dtype=float)
    return dataclasses.replace(grasp, position=position)


def grasp_cluster(grasp: Grasp, clusters: Sequence[np.ndarray], gripper: GripperConfig) -> np.ndarray | None:
    """The cluster the grasp's closing region (the fully open hand's) holds most points of; None when it holds none."""
    best, best_count = None, 0
    for points in clusters:
        count = int(np.count_nonzero(in_closing_region(hand_frame(grasp, points), gripper)))
        if count > best_count:
            best, best_count = points, count
    return best


def section_fits(
    grasp: Grasp, points: np.ndarray | None, gripper: GripperConfig, opening: float, config: HandFitConfig
) -> bool:
    """Whether the object's section in the hand's slab fits the open hand with ``min_clearance`` a side.

    A section wider than the hand (a paper cup's 9 cm rim in the 85 mm hand) can only be gripped along a
    chord, whose contact normals leave the closing line by more than the friction angle. True without
    a known object or section.
    """
    if points is None:
        return True
    ends = section_ends(grasp, points, gripper, config.end_share)
    return ends is None or ends[1] - ends[0] <= opening - 2.0 * config.min_clearance


def centred_on_clusters(
    grasps: Sequence[Grasp],
    clusters: Sequence[np.ndarray],
    gripper: GripperConfig,
    openings: Sequence[float],
    config: HandFitConfig,
    long_length: float = float("inf"),
) -> tuple[list[Grasp], list[bool], list[bool]]:
    """Each grasp centred on its cluster (:func:`grasp_cluster`; unchanged without one or on a long object), and more.

    Args:
        grasps: the grasps.
        clusters: the object clusters ((N, 3) each), the grasps' frame.
        gripper: the hand geometry.
        openings: each grasp's opening on the approach (m).
        config: the centring's settings.
        long_length: a cluster longer than this horizontally (m) is a long object (a tool).

    Returns:
        The grasps; for each whether its object's section fits the open hand (:func:`section_fits`); for
        each whether it lies on a long object.
    """
    if not clusters:
        return list(grasps), [True] * len(grasps), [False] * len(grasps)
    moved, fits, long = [], [], []
    for grasp, opening in zip(grasps, openings, strict=True):
        points = grasp_cluster(grasp, clusters, gripper)
        long.append(points is not None and horizontal_extent(points) > long_length)
        # A tool's handle leaves the hand room enough; moving its grasp moves the drop it was planned for.
        if points is None or long[-1] or not config.centre:
            moved.append(grasp)
        else:
            moved.append(centred(grasp, points, gripper, opening, config))
        fits.append(section_fits(moved[-1], points, gripper, opening, config))
    return moved, fits, long
