"""Leaving a contact the closed hand was left in: the nearest free configuration a few millimetres away.

A hand that closes on an object beside the basket's wall (a fruit in a corner) can end a few
millimetres into the wall's collision model: the squeeze pushes the position-controlled arm
aside, and the simulated contact itself lets bodies overlap slightly. Every motion from there then
starts in collision, and the planners refuse it (the lift, and after it the way home: issue 10, the
fruits trial whose arm stayed in the basket). A planner's usual remedy is MoveIt's
``FixStartStateCollision`` adapter, which samples joint states near the start until one is free and
plans from that; here the hand itself is shifted, so that the shift is a small straight move of the
held object: up, sideways along the base frame's axes, or both, the shortest distances first, each
solved by IK nearest the arm's joints. The shift from the start to the free configuration is not
checked (it begins in the contact); it is bounded by ``contact_escape.max_shift`` and a joint change of
``contact_escape.max_joint_change``.

A few numpy lines over the IK the arm already has: no library offers this search.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from autotrans.config import ArmConfig, ContactEscapeConfig
from autotrans.skills.manipulation.kinematics import base_to_arm, forward, inverse_many


def shift_offsets(config: ContactEscapeConfig) -> np.ndarray:
    """The hand shifts tried (M, 3) in the robot base frame, shortest first (up first among equals).

    Each distance of ``config.distances`` in each of the directions up, the four horizontal axes, and
    those four tilted up by 45 degrees.
    """
    root = np.sqrt(0.5)
    directions = np.array(
        [
            (0.0, 0.0, 1.0),
            (1.0, 0.0, 0.0),
            (-1.0, 0.0, 0.0),
            (0.0, 1.0, 0.0),
            (0.0, -1.0, 0.0),
            (root, 0.0, root),
            (-root, 0.0, root),
            (0.0, root, root),
            (0.0, -root, root),
        ]
    )
    distances = sorted(float(d) for d in config.distances)
    return np.array([d * direction for d in distances for direction in directions])


def free_nearby(
    q: np.ndarray,
    in_collision: Callable[[np.ndarray], bool],
    arm: ArmConfig,
    config: ContactEscapeConfig,
    q6_hint: float = 0.0,
) -> np.ndarray | None:
    """A collision-free configuration whose hand is shifted from ``q``'s by one of :func:`shift_offsets`.

    Args:
        q: (6,) the joints now (in collision).
        in_collision: whether a configuration is in collision (at the gripper's opening now).
        arm: DH parameters, limits and the mount.
        config: the shifts and the joint change bound.
        q6_hint: q6 at the wrist singularity.

    Returns:
        The free configuration of the shortest shift that has one (its IK solution nearest ``q``),
        or None when none is free within the bounds.
    """
    q = np.asarray(q, dtype=float)
    mount = base_to_arm(arm)
    flange = mount @ forward(q, arm)
    offsets = shift_offsets(config)
    poses = np.repeat(flange[None], len(offsets), axis=0)
    poses[:, :3, 3] += offsets
    solutions, valid = inverse_many(np.linalg.inv(mount) @ poses, arm, q6_hint=q6_hint, q_ref=q)
    for k in range(len(offsets)):
        candidates = solutions[k][valid[k]]
        if len(candidates) == 0:
            continue
        change = np.max(np.abs(candidates - q), axis=1)
        best = int(np.argmin(change))
        if change[best] <= config.max_joint_change and not in_collision(candidates[best]):
            return np.asarray(candidates[best], dtype=float)
    return None
