"""How deep the hand goes at a grasp: GPD's grasp pushed further along its approach while there is room.

GPD places the hand base where its fingers first stayed free in 5 mm steps from a seed on the surface
(:mod:`autotrans.skills.grasping.candidates`), with the fingers at the grasp's own width. The executed
hand approaches fully open, and its pads cover only the last ``gripper.pad_size[2]`` of the fingers:
on a standing can gripped from above, GPD's hand base stops 1-2 cm over the lid and the pads meet the
can's tapered top, which a 100 N squeeze pushes out of the fingers (issue 9, the garbage set's "no
grip"). The approach therefore ends deeper, up to ``grip.extra_depth``, as long as

- the palm stays ``grip.palm_clearance`` short of the nearest cloud point between the open fingers;
- the fingertips stay ``grip.finger_clearance`` short of any cloud point in front of the open fingers;

(the nearest ``grip.noise_share`` of those points set aside: depth noise puts a standing can's lid up to
1 cm high in the realistic profile, and GPD stops its palm at the highest point);
- every fingertip corner stays ``grip.support_clearance`` above the support (floor or basket bottom).

The room is read off the registered cloud in the hand's frame (columns approach, closing, axis), a few
numpy lines: no library computes it.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from autotrans.config import GripConfig, GripperConfig
from autotrans.interfaces import Grasp
from autotrans.skills.grasping.selection import hand_frame, in_closing_region


def depth_room(
    grasp: Grasp,
    points: np.ndarray | None,
    support_height: float,
    gripper: GripperConfig,
    grip: GripConfig,
    opening: float | None = None,
) -> float:
    """How much further (m) the open hand can go along the grasp's approach, at most ``grip.extra_depth``.

    Args:
        grasp: the grasp (hand base position, rotation [approach, closing, axis]), in the cloud's frame, z up.
        points: (N, 3) the registered cloud, or None.
        support_height: the support's height (m) in that frame.
        gripper: the hand geometry (open width, finger width and length, hand height).
        grip: the limits and clearances.
        opening: the hand's opening on the approach (m); None: fully open.

    Returns:
        The extra depth, 0 when there is none.
    """
    room = grip.extra_depth
    rotation = np.asarray(grasp.rotation, dtype=float)
    half_open = 0.5 * (gripper.max_width if opening is None else opening)
    half_height = 0.5 * gripper.hand_height
    if points is not None and len(points):
        local = (np.asarray(points, dtype=float).reshape(-1, 3) - np.asarray(grasp.position, dtype=float)) @ rotation
        x, lateral, across = local[:, 0], np.abs(local[:, 1]), np.abs(local[:, 2])
        in_slab = across <= half_height
        ahead = x >= 0.0
        between = in_slab & ahead & (lateral <= half_open)
        if between.any():
            room = min(room, _robust_nearest(x[between], grip.noise_share) - grip.palm_clearance)
        tips = gripper.hand_depth
        # Points alongside the fingers (x < tips) were there at the grasp itself; those in front limit it.
        in_front = in_slab & (x >= tips) & (lateral > half_open) & (lateral <= half_open + gripper.finger_width)
        if in_front.any():
            room = min(room, _robust_nearest(x[in_front], grip.noise_share) - tips - grip.finger_clearance)
    return max(0.0, min(room, support_room(grasp, support_height, gripper, grip, opening)))


def support_room(
    grasp: Grasp, support_height: float, gripper: GripperConfig, grip: GripConfig, opening: float | None = None
) -> float:
    """How much further (m) a descending open hand can go before a fingertip corner nears the support.

    Near: within ``grip.support_clearance``. Negative when the grasp itself is that deep already.

    Args:
        grasp: the grasp (hand base position, rotation [approach, closing, axis]), z up.
        support_height: the support's height (m) in the grasp's frame.
        gripper: the hand geometry.
        grip: the support clearance.
        opening: the hand's opening (m); None: fully open.

    Returns:
        The room, ``inf`` for an approach that does not descend.
    """
    rotation = np.asarray(grasp.rotation, dtype=float)
    approach, closing, axis = rotation[:, 0], rotation[:, 1], rotation[:, 2]
    descent = -float(approach[2])
    if descent <= 1e-9:
        return float("inf")
    half_open = 0.5 * (gripper.max_width if opening is None else opening)
    half_height = 0.5 * gripper.hand_height
    tip = np.asarray(grasp.position, dtype=float) + gripper.hand_depth * approach
    reach = half_open + 0.5 * gripper.finger_width
    lowest = min(tip[2] + s * reach * closing[2] + t * half_height * axis[2] for s in (-1.0, 1.0) for t in (-1.0, 1.0))
    return float((lowest - support_height - grip.support_clearance) / descent)


def clear_of_support(
    grasp: Grasp,
    object_points: np.ndarray | None,
    support_height: float,
    gripper: GripperConfig,
    grip: GripConfig,
    opening: float | None = None,
    min_points: int = 1,
) -> Grasp:
    """The grasp backed off along its approach until its fingertips are ``grip.support_clearance`` over the support.

    The detector searches the object clusters alone, the support removed (DetectGrasps), so nothing stops
    its deepening at the floor: on a tool blade 3 cm high, a grasp from above ends with its 6 cm fingers
    in the floor, and the arm cannot reach it without collision (tools-001 of campaign s6: a third of the
    50 grasps on a shovel). GPD on the unsegmented cloud stops the fingers at the floor's points; this
    does the same afterwards. The backed-off grasp is kept only when its closing region still holds at
    least ``min_points`` of the object's points; otherwise (and when the fingertips are clear
    already) the grasp is returned as it is.

    Args:
        grasp: the grasp, z up.
        object_points: (N, 3) the points of the grasp's object (or the cloud's objects), same frame; None:
            the bite is not checked.
        support_height: the support's height (m).
        gripper: the hand geometry.
        grip: the clearance.
        opening: the hand's opening on the approach (m); None: fully open.
        min_points: the fewest object points the backed-off grasp's closing region must hold.

    Returns:
        The backed-off grasp, or ``grasp`` itself.
    """
    room = support_room(grasp, support_height, gripper, grip, opening)
    if room >= 0.0:
        return grasp
    backed = deepened(grasp, room)
    if object_points is not None:
        local = hand_frame(backed, object_points)
        half_open = 0.5 * (gripper.max_width if opening is None else opening)
        if np.count_nonzero(in_closing_region(local, gripper, half_open)) < max(1, min_points):
            return grasp
    return backed


def _robust_nearest(x: np.ndarray, noise_share: float) -> float:
    """The nearest of ``x`` once the nearest ``noise_share`` of them are set aside as depth noise."""
    ordered = np.sort(x)
    return float(ordered[min(len(ordered) - 1, int(noise_share * len(ordered)))])


def deepened(grasp: Grasp, depth: float) -> Grasp:
    """The grasp with its hand base moved ``depth`` metres further along its approach."""
    position = np.asarray(grasp.position, dtype=float) + depth * np.asarray(grasp.approach, dtype=float)
    return dataclasses.replace(grasp, position=position)
