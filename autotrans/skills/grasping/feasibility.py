"""Pruning grasps that the arm cannot reach without collision, and ranking the rest (the paper's step after GPD).

For each grasp (in the robot base frame): the flange pose at the grasp and at the pre-grasp (the
grasp backed off ``pregrasp_distance`` against the approach), all IK solutions of both (through the
arm's mount), and a collision check of arm + gripper, the gripper open at the grasp's width plus
``width_margin``. A grasp is feasible when, on one IK branch (same shoulder, wrist and elbow signs),
both the grasp and the pre-grasp configurations are within the joint limits and collision-free.
Of the feasible branches the one whose pre-grasp configuration is closest (Euclidean, in joint
space) to the reference configuration is kept: the current joint state when given, else the home
pose.

The two configurations are wrapped together (``pair_configurations``): each joint of the grasp takes
the value nearest its pre-grasp, and where that leaves the +-2 pi limits both move a full turn the
other way, so the approach never turns a joint by a full turn (wrapping the grasp alone within the
limits did, for a pre-grasp near a limit). A branch on which some joint still moves more than
``max_joint_step`` between the two is refused.

The two poses being free does not make the moves between and after them possible: a pre-grasp
backed off along a tilted approach can lie over a basket wall, and the straight approach then sweeps
the palm through the wall's top; a grasp at the basket's far side is near the arm's reach, and the
straight lift after the close leaves it. :func:`first_with_free_moves` checks both hand moves as
ExecuteGrasp makes them (``motion.linear_path``: the approach from the pre-grasp configuration to the
grasp pose against the scene, the lift ``motion.lift_height`` straight up from the grasp configuration
with the cloud left out, the object being in the hand) and passes over grasps that fail either. It
runs on the selection's order, best first, and stops at the first that passes: a line costs some IK
solutions and FCL checks per centimetre, so it is checked for the few grasps that could be chosen,
not for every feasible one.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from autotrans.config import ArmConfig, MotionConfig
from autotrans.interfaces import Grasp
from autotrans.skills.grasping.rank import RankConstants, rank_terms
from autotrans.skills.manipulation.collision import CollisionScene
from autotrans.skills.manipulation.kinematics import back_off, base_to_arm, flange_from_grasp, inverse_many
from autotrans.skills.manipulation.motion import LinePath, MotionOutcome, linear_path


@dataclass(frozen=True)
class FeasibleGrasp:
    """A grasp with a collision-free arm configuration for it and its pre-grasp, and the paper's rank.

    Attributes:
        grasp: the grasp, robot base frame.
        q_pregrasp: (6,) joint positions at the pre-grasp (rad).
        q_grasp: (6,) joint positions at the grasp, same IK branch (rad).
        w: the rank's width factor.
        h: the rank's height factor.
        v: the rank's verticality factor.
        rank: R = w * h * v.
        branch: the IK branch (see ``kinematics``), shared by both configurations.
    """

    grasp: Grasp
    q_pregrasp: np.ndarray
    q_grasp: np.ndarray
    w: float
    h: float
    v: float
    rank: float
    branch: int


def grasp_flange_poses(
    grasps: Sequence[Grasp], scene: CollisionScene, pregrasp_distances: Sequence[float] | np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Flange poses at the grasps and at their pre-grasps.

    Args:
        grasps: grasps in the robot base frame.
        scene: gives the palm offset and the pre-grasp distance.
        pregrasp_distances: (K,) each grasp's own pre-grasp distance (m); None: the scene's for all.

    Returns:
        ``(grasp_flanges, pregrasp_flanges)``, both (K, 4, 4) in the robot base frame.

    Raises:
        ValueError: if a grasp is not in the robot base frame.
    """
    for grasp in grasps:
        if grasp.frame != "base":
            raise ValueError(f"grasps must be in the robot base frame, not {grasp.frame!r}")
    poses = np.array([grasp.matrix() for grasp in grasps]).reshape(-1, 4, 4)
    flanges = flange_from_grasp(poses, scene.gripper.palm_offset)
    if pregrasp_distances is None:
        return flanges, back_off(flanges, scene.feasibility.pregrasp_distance)
    distances = np.asarray(pregrasp_distances, dtype=float).reshape(-1)
    pregrasps = flanges.copy()
    pregrasps[:, :3, 3] -= distances[:, None] * flanges[:, :3, 2]
    return flanges, pregrasps


def reachable_mask(
    positions: np.ndarray,
    rotations: np.ndarray,
    arm: ArmConfig,
    palm_offset: float,
    pregrasp_distances: np.ndarray,
    q6_hint: float = 0.0,
) -> np.ndarray:
    """Which hand poses the arm reaches at all: an IK solution at the grasp and at its pre-grasp on one branch.

    No collision is checked: this is the cheap workspace test run on every candidate before the best K are
    kept (GPD's ``workspace_grasps``, with the arm's own reach instead of a box), a few microseconds a pose.

    Args:
        positions: (N, 3) hand-base positions, robot base frame.
        rotations: (N, 3, 3) hand rotations (columns approach, closing, axis).
        arm: the arm (DH parameters, limits, mount).
        palm_offset: flange to hand base along the approach (m).
        pregrasp_distances: (N,) or scalar, how far each pre-grasp backs off (m).
        q6_hint: q6 at the wrist singularity (rad).

    Returns:
        (N,) bool.
    """
    count = len(positions)
    if count == 0:
        return np.zeros(0, dtype=bool)
    poses = np.tile(np.eye(4), (count, 1, 1))
    poses[:, :3, :3] = rotations
    poses[:, :3, 3] = positions
    flanges = flange_from_grasp(poses, palm_offset)
    pregrasps = flanges.copy()
    distances = np.broadcast_to(np.asarray(pregrasp_distances, dtype=float), (count,))
    pregrasps[:, :3, 3] -= distances[:, None] * flanges[:, :3, 2]
    to_arm = np.linalg.inv(base_to_arm(arm))
    _, ok_pre = inverse_many(to_arm @ pregrasps, arm, q6_hint=q6_hint)
    _, ok_grasp = inverse_many(to_arm @ flanges, arm, q6_hint=q6_hint)
    return np.asarray((ok_pre & ok_grasp).any(axis=-1))


def pair_configurations(
    q_pregrasp: np.ndarray, q_grasp: np.ndarray, arm: ArmConfig
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Wrap pre-grasp and grasp configurations together: each grasp joint nearest its pre-grasp, both within limits.

    Args:
        q_pregrasp: (..., 6) pre-grasp joint positions (rad), within the limits.
        q_grasp: (..., 6) grasp joint positions of the same branches (rad), any wrapping.
        arm: the joint limits.

    Returns:
        ``(q_pregrasp, q_grasp, ok)``: the pair with every grasp joint within pi of its pre-grasp (a joint
        whose grasp value would leave the limits has both values moved a full turn the other way), and a
        mask (...) that is False where that puts some value outside the limits. NaN rows stay NaN.
    """
    lo, hi = np.asarray(arm.joint_min) - 1e-9, np.asarray(arm.joint_max) + 1e-9
    pre = np.array(q_pregrasp, dtype=float)
    grasp = pre + np.mod(np.asarray(q_grasp, dtype=float) - pre + math.pi, 2.0 * math.pi) - math.pi
    shift = np.where(grasp > hi, -2.0 * math.pi, np.where(grasp < lo, 2.0 * math.pi, 0.0))
    pre += shift
    grasp += shift
    with np.errstate(invalid="ignore"):
        ok = ((pre >= lo) & (pre <= hi) & (grasp >= lo) & (grasp <= hi)).all(axis=-1)
    return pre, grasp, ok


def feasible_grasps(
    grasps: Sequence[Grasp],
    scene: CollisionScene,
    support_height: float,
    rank: RankConstants,
    q_reference: np.ndarray | None = None,
    pair_wrap: bool = True,
    max_joint_step: float = math.pi,
    pregrasp_distances: Sequence[float] | np.ndarray | None = None,
) -> list[FeasibleGrasp]:
    """The grasps that have a collision-free IK solution at grasp and pre-grasp, ranked best first.

    Args:
        grasps: candidate grasps (e.g. GPD's top K), robot base frame.
        scene: the collision scene (arm, gripper, robot, basket, cloud, floor), whose config sections
            also give the pre-grasp distance, width margin and q6 at the wrist singularity.
        support_height: h_min for the rank (m): the floor or the basket bottom.
        rank: the rank's constants (``RankConstants.from_config(config)``).
        q_reference: the arm's current joint positions (6,); the home pose when None.
        pair_wrap: wrap the two configurations together (:func:`pair_configurations`); False wraps the
            grasp alone within the limits (the behaviour before issue 9, for the selection benchmark).
        max_joint_step: branches on which a joint moves more than this between pre-grasp and grasp are
            refused (rad).
        pregrasp_distances: (K,) each grasp's pre-grasp distance (m); None: ``feasibility.pregrasp_distance``.

    Returns:
        One record per feasible grasp, sorted by descending rank (ties keep the input order).
    """
    if len(grasps) == 0:
        return []
    arm = scene.arm
    reference = np.asarray(arm.home if q_reference is None else q_reference, dtype=float).reshape(6)
    flanges, pregrasps = grasp_flange_poses(grasps, scene, pregrasp_distances)
    to_arm = np.linalg.inv(base_to_arm(arm))
    q6 = scene.feasibility.wrist_singularity_q6
    q_pre, ok_pre = inverse_many(to_arm @ pregrasps, arm, q6_hint=q6, q_ref=reference)
    q_ref_grasp = np.where(ok_pre[..., None], q_pre, reference)
    q_grasp, ok_grasp = inverse_many(to_arm @ flanges, arm, q6_hint=q6, q_ref=q_ref_grasp)
    both = ok_pre & ok_grasp
    if pair_wrap:
        q_pre, q_grasp, paired = pair_configurations(q_pre, q_grasp, arm)
        both &= paired
    with np.errstate(invalid="ignore"):
        both &= np.max(np.abs(q_grasp - q_pre), axis=-1) <= max_joint_step
    distance = np.where(both, np.linalg.norm(np.nan_to_num(q_pre) - reference, axis=-1), np.inf)
    order = np.argsort(distance, axis=1, kind="stable")
    margin = scene.feasibility.width_margin
    max_width = scene.gripper.max_width

    widths = np.array([grasp.width for grasp in grasps])
    heights = np.array([grasp.position[2] for grasp in grasps])
    approach_z = np.array([grasp.approach[2] for grasp in grasps])
    w, h, v, r = rank_terms(widths, heights, approach_z, support_height, rank)
    results: list[FeasibleGrasp] = []
    for k, grasp in enumerate(grasps):
        if not both[k].any():
            continue
        opening = min(grasp.width + margin, max_width)
        # The gripper's pose does not depend on the branch: check it alone once per pose.
        if scene.gripper_in_collision(flanges[k], opening) or scene.gripper_in_collision(pregrasps[k], opening):
            continue
        for branch in order[k]:
            if not both[k, branch]:
                break
            if scene.arm_in_collision(q_grasp[k, branch], opening):
                continue
            if scene.arm_in_collision(q_pre[k, branch], opening):
                continue
            results.append(
                FeasibleGrasp(
                    grasp,
                    q_pre[k, branch].copy(),
                    q_grasp[k, branch].copy(),
                    float(w[k]),
                    float(h[k]),
                    float(v[k]),
                    float(r[k]),
                    int(branch),
                )
            )
            break
    results.sort(key=lambda record: -record.rank)
    return results


def approach_path(record: FeasibleGrasp, scene: CollisionScene, motion: MotionConfig) -> LinePath:
    """The approach of a feasible grasp, checked: the straight hand move from its pre-grasp configuration to the grasp.

    The move is the one ExecuteGrasp plans (``linear_path`` from ``q_pregrasp`` to the grasp's flange
    pose), checked against ``scene`` with the gripper open as :func:`feasible_grasps` checks it (the
    grasp's width plus the scene's ``width_margin``).

    Args:
        record: a feasible grasp.
        scene: the collision scene the grasp was found feasible in.
        motion: the Cartesian step, the joint jump bound and the collision resolution of straight moves.

    Returns:
        The checked path; its outcome says why the approach is not free when it is not.
    """
    [flange] = flange_from_grasp(record.grasp.matrix()[None], scene.gripper.palm_offset)
    opening = min(record.grasp.width + scene.feasibility.width_margin, scene.gripper.max_width)
    return linear_path(
        scene, record.q_pregrasp, [flange], opening, motion, scene.arm, scene.feasibility.wrist_singularity_q6
    )


def lift_path(record: FeasibleGrasp, scene: CollisionScene, motion: MotionConfig) -> LinePath:
    """The lift after a feasible grasp, checked: ``motion.lift_height`` straight up from its grasp configuration.

    As ExecuteGrasp lifts: the cloud left out (the object is in the hand), the fingers closed to the
    grasp's width.

    Args:
        record: a feasible grasp.
        scene: the collision scene the grasp was found feasible in (its cloud is left out here).
        motion: the lift height and the settings of straight moves.

    Returns:
        The checked path; its outcome says why the lift is not possible when it is not.
    """
    [flange] = flange_from_grasp(record.grasp.matrix()[None], scene.gripper.palm_offset)
    flange[2, 3] += motion.lift_height
    with scene.cloud_left_out():
        return linear_path(
            scene,
            record.q_grasp,
            [flange],
            record.grasp.width,
            motion,
            scene.arm,
            scene.feasibility.wrist_singularity_q6,
        )


def first_with_free_moves(
    reachable: Sequence[FeasibleGrasp],
    order: Callable[[Sequence[FeasibleGrasp]], Sequence[FeasibleGrasp]],
    scene: CollisionScene,
    motion: MotionConfig,
    ordered: Sequence[FeasibleGrasp] | None = None,
) -> tuple[FeasibleGrasp | None, list[tuple[FeasibleGrasp, str]]]:
    """The best grasp by ``order`` whose approach and lift are free (:func:`approach_path`, :func:`lift_path`).

    The grasps ``order`` keeps of ``reachable`` (the selection: preferences that apply when any grasp
    meets them, best first) are checked in turn. When all it kept are passed over, it orders the grasps
    not passed over yet, whose best may meet fewer preferences, and so on until a grasp passes or it keeps
    none: each round passes over at least one grasp, so at most ``len(reachable)`` grasps are checked.

    Args:
        reachable: the feasible grasps.
        order: the selection: the grasps of its argument it keeps, best first.
        scene: the collision scene they were found feasible in.
        motion: the settings of straight hand moves and the lift height.
        ordered: ``order(reachable)`` when the caller has it already.

    Returns:
        ``(grasp, passed_over)``: the grasp (None when none passes) and each grasp checked before it with the
        reason it was passed over ("approach: ..." or "lift: ...").
    """
    passed_over: list[tuple[FeasibleGrasp, str]] = []
    remaining = list(reachable)
    kept = list(order(remaining) if ordered is None else ordered)
    while kept:
        for record in kept:
            failed = ""
            for name, move in (("approach", approach_path), ("lift", lift_path)):
                line = move(record, scene, motion)
                if line.outcome is not MotionOutcome.PLANNED:
                    failed = f"{name}: {line.reason}"
                    break
            if not failed:
                return record, passed_over
            passed_over.append((record, failed))
        refused = {id(record) for record, _ in passed_over}
        remaining = [record for record in remaining if id(record) not in refused]
        kept = list(order(remaining)) if remaining else []
    return None, passed_over
