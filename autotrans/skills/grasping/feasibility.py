"""Pruning grasps that the arm cannot reach without collision, and ranking the rest (the paper's step after GPD).

For each grasp (in the robot base frame): the flange pose at the grasp and at the pre-grasp (the
grasp backed off ``pregrasp_distance`` against the approach), all IK solutions of both (through the
arm's mount), and a collision check of arm + gripper, the gripper open at the grasp's width plus
``width_margin``. A grasp is feasible when, on one IK branch (same shoulder, wrist and elbow signs),
both the grasp and the pre-grasp configurations are within the joint limits and collision-free.
Of the feasible branches the one whose pre-grasp configuration is closest (Euclidean, in joint
space) to the reference configuration is kept: the current joint state when given, else the home
pose. The grasp configuration is wrapped nearest to its pre-grasp, so the approach never turns a
joint by a full turn.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from autotrans.interfaces import Grasp
from autotrans.skills.grasping.rank import RankConstants, rank_terms
from autotrans.skills.manipulation.collision import CollisionScene
from autotrans.skills.manipulation.kinematics import back_off, base_to_arm, flange_from_grasp, inverse_many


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


def grasp_flange_poses(grasps: Sequence[Grasp], scene: CollisionScene) -> tuple[np.ndarray, np.ndarray]:
    """Flange poses at the grasps and at their pre-grasps.

    Args:
        grasps: grasps in the robot base frame.
        scene: gives the palm offset and the pre-grasp distance.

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
    return flanges, back_off(flanges, scene.feasibility.pregrasp_distance)


def feasible_grasps(
    grasps: Sequence[Grasp],
    scene: CollisionScene,
    support_height: float,
    rank: RankConstants,
    q_reference: np.ndarray | None = None,
) -> list[FeasibleGrasp]:
    """The grasps that have a collision-free IK solution at grasp and pre-grasp, ranked best first.

    Args:
        grasps: candidate grasps (e.g. GPD's top K), robot base frame.
        scene: the collision scene (arm, gripper, robot, basket, cloud, floor), whose config sections
            also give the pre-grasp distance, width margin and q6 at the wrist singularity.
        support_height: h_min for the rank (m): the floor or the basket bottom.
        rank: the rank's constants (``RankConstants.from_config(config)``).
        q_reference: the arm's current joint positions (6,); the home pose when None.

    Returns:
        One record per feasible grasp, sorted by descending rank (ties keep the input order).
    """
    if len(grasps) == 0:
        return []
    arm = scene.arm
    reference = np.asarray(arm.home if q_reference is None else q_reference, dtype=float).reshape(6)
    flanges, pregrasps = grasp_flange_poses(grasps, scene)
    to_arm = np.linalg.inv(base_to_arm(arm))
    q6 = scene.feasibility.wrist_singularity_q6
    q_pre, ok_pre = inverse_many(to_arm @ pregrasps, arm, q6_hint=q6, q_ref=reference)
    q_ref_grasp = np.where(ok_pre[..., None], q_pre, reference)
    q_grasp, ok_grasp = inverse_many(to_arm @ flanges, arm, q6_hint=q6, q_ref=q_ref_grasp)
    both = ok_pre & ok_grasp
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
