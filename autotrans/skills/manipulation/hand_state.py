"""The paper's hand-state check after close and lift: is an object held?

The gripper partly open: something stops the fingers, an object is held. Fully closed (at most
``closed_width``): either nothing is held or something thin is (a bag's knot, with the bag hanging
below). Then the wrist turns so the hand-eye camera, beside the hand and looking along the tool axis,
is on the forward side of the gripper, and the camera's points in a box under the gripper are
counted: a hanging object fills the view, closer than the D415's Min-Z, so few points are valid.
Fewer than ``occluded_points`` (the paper's 100 000 of 1280x720, scaled by the rendered pixels, as
:func:`~autotrans.skills.manipulation.drop_point.scaled_point_count` does) means held.

An empty hand sees the support under it, which must then lie beyond the camera's Min-Z (0.45 m at 1280
wide): nearer, it gives no depth and an empty hand would count as holding. So the hand first rises
(:func:`camera_rise`) until the support under the camera, the floor or the basket's floor, lies
``hand_view.beyond_min_range`` past Min-Z.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from autotrans.config import ArmConfig, GripperConfig, HandStateConfig
from autotrans.skills.manipulation.drop_point import scaled_point_count
from autotrans.skills.manipulation.kinematics import base_to_arm, forward

_FORWARD = np.array([1.0, 0.0, 0.0])


@dataclass(frozen=True)
class HandState:
    """The outcome of the check.

    Attributes:
        held: whether an object is held.
        width: the gripper's opening (m).
        points: the camera's points in the box under the gripper; None when the width decided.
        threshold: the scaled point threshold; None when the width decided.
        reason: one line on why.
    """

    held: bool
    width: float
    points: int | None
    threshold: int | None
    reason: str


def is_closed(width: float, config: HandStateConfig) -> bool:
    """Whether the gripper counts as fully closed at ``width`` (m)."""
    return width <= config.closed_width


def flange_pose(joints: Sequence[float] | np.ndarray, arm: ArmConfig) -> np.ndarray:
    """The flange's 4x4 pose in the robot base frame at the joint positions."""
    return base_to_arm(arm) @ forward(np.asarray(joints, dtype=float), arm)


def forward_wrist_position(
    joints: Sequence[float] | np.ndarray, arm: ArmConfig, camera_offset: Sequence[float]
) -> float:
    """The wrist-3 position that turns the hand-eye camera to the forward side of the gripper.

    Turning q6 by theta turns the flange about its own z axis; the camera, at ``camera_offset`` in the
    flange frame, then lies along ``R (Rz(theta) o)``. The theta that points that offset's horizontal
    direction most along the base's +x is closed-form; of the equivalent angles within the joint's
    limits, the nearest to the current q6 is returned.

    Args:
        joints: the arm's joint positions now (rad).
        arm: DH parameters, mount and joint limits.
        camera_offset: the hand-eye camera's position in the flange frame (m).

    Returns:
        The new q6 (rad); the other joints stay.
    """
    q = np.asarray(joints, dtype=float).reshape(6)
    rotation = flange_pose(q, arm)[:3, :3]
    ox, oy = float(camera_offset[0]), float(camera_offset[1])
    if math.hypot(ox, oy) < 1e-9:
        return float(q[5])  # a camera on the tool axis looks the same whatever q6 is
    x_axis, y_axis = rotation[:, 0], rotation[:, 1]
    # The offset after a turn theta: cos(theta) (ox x + oy y) + sin(theta) (ox y - oy x); maximise its +x part.
    a = ox * (x_axis @ _FORWARD) + oy * (y_axis @ _FORWARD)
    b = ox * (y_axis @ _FORWARD) - oy * (x_axis @ _FORWARD)
    theta = math.atan2(b, a)
    target = q[5] + theta
    low, high = arm.joint_min[5], arm.joint_max[5]
    candidates = [target + k * 2.0 * math.pi for k in (-2, -1, 0, 1, 2)]
    inside = [c for c in candidates if low <= c <= high]
    return float(min(inside or candidates, key=lambda c: abs(c - q[5])))


def camera_rise(
    flange: np.ndarray,
    camera_offset: Sequence[float],
    support_height: float,
    min_range: float,
    beyond: float,
) -> float:
    """How far the hand must rise for the support under the hand-eye camera to lie ``beyond`` past its Min-Z.

    Args:
        flange: the flange's 4x4 pose, robot base frame, tool pointing down.
        camera_offset: the hand-eye camera's position in the flange frame (m).
        support_height: the height of the support under the camera (m).
        min_range: the camera's Min-Z (m): nearer surfaces give no depth.
        beyond: how far past Min-Z the support must lie (m).

    Returns:
        The rise (m), 0 when the camera is high enough already.
    """
    camera = np.asarray(flange, dtype=float) @ np.array([*camera_offset, 1.0])
    return max(0.0, support_height + min_range + beyond - float(camera[2]))


def points_under_gripper(
    points: np.ndarray, flange: np.ndarray, gripper: GripperConfig, config: HandStateConfig
) -> int:
    """How many points (base frame) lie in the box under the gripper: beyond the fingertips along the tool axis.

    Args:
        points: (N, 3) the hand-eye camera's points, robot base frame.
        flange: the flange's 4x4 pose, robot base frame.
        gripper: the palm offset and finger length (where the fingertips are).
        config: the box's half width and depth.

    Returns:
        The count.
    """
    points = np.asarray(points, dtype=float).reshape(-1, 3)
    local = (points - flange[:3, 3]) @ flange[:3, :3]
    tips = gripper.palm_offset + gripper.hand_depth
    inside = (
        (np.abs(local[:, 0]) <= config.view_half_width)
        & (np.abs(local[:, 1]) <= config.view_half_width)
        & (local[:, 2] >= tips)
        & (local[:, 2] <= tips + config.view_depth)
    )
    return int(np.count_nonzero(inside))


def state_from_width(width: float, config: HandStateConfig) -> HandState | None:
    """The check's first step: partly open means held; None when the gripper is fully closed (look next)."""
    if is_closed(width, config):
        return None
    return HandState(True, width, None, None, f"gripper partly open ({width * 1000:.1f} mm): an object stops it")


def state_from_view(width: float, points: int, pixels: int, config: HandStateConfig) -> HandState:
    """The check's second step, fully closed: few points under the gripper mean an object hangs there.

    Args:
        width: the gripper's opening (m).
        points: the hand-eye camera's points in the box under the gripper.
        pixels: pixels of the camera's rendered image (the paper's threshold is scaled by it).
        config: the paper's threshold.
    """
    threshold = scaled_point_count(config.occluded_points, pixels)
    if points < threshold:
        reason = f"closed, {points} points under the gripper < {threshold}: the view is occluded, an object hangs"
        return HandState(True, width, points, threshold, reason)
    reason = f"closed, {points} points under the gripper >= {threshold}: the hand is empty"
    return HandState(False, width, points, threshold, reason)
