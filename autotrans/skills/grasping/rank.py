"""The paper's grasp rank R = w * h * v (AutOTranS, grasp ranking).

- w = 1 - max(0, gamma - min(|theta - alpha|, |theta - beta|)) / gamma: penalises widths theta within
  gamma of the aperture limits alpha and beta (0 at a limit, 1 once gamma away from both);
- h = 0.125 * |g_z - h_min|: prefers grasps high above the support (floor or basket bottom);
- v = 0.25 * |X_z|: prefers vertical approaches (X_z is the approach axis' z component in the robot
  base frame, z up).

The formula is applied as the paper writes it; in particular w is 1 for widths more than gamma
outside [alpha, beta] too, which a detector limited to the hand's aperture does not produce.

alpha and beta are the widths the detector keeps and the gripper opens to, and gamma the detector's
aperture margin, so they are read from those sections (``RankConstants.from_config``), not set twice.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from autotrans.config import Config
from autotrans.interfaces import Grasp


@dataclass(frozen=True)
class RankConstants:
    """The rank's constants.

    Attributes:
        alpha: w's smallest usable aperture (m), the paper's alpha.
        beta: w's largest usable aperture (m), the paper's beta.
        gamma: w's clearance from either aperture limit that counts as full (m), the paper's gamma.
        height_scale: h's factor (the paper's 0.125).
        verticality_scale: v's factor (the paper's 0.25).
    """

    alpha: float
    beta: float
    gamma: float
    height_scale: float
    verticality_scale: float

    @classmethod
    def from_config(cls, config: Config) -> RankConstants:
        """The constants of ``config``: alpha = grasping.min_width, beta = gripper.max_width, gamma = its margin."""
        return cls(
            alpha=config.grasping.min_width,
            beta=config.gripper.max_width,
            gamma=config.grasping.aperture_margin,
            height_scale=config.rank.height_scale,
            verticality_scale=config.rank.verticality_scale,
        )


@dataclass(frozen=True)
class RankTerms:
    """The rank of one grasp and its three factors."""

    w: float
    h: float
    v: float
    rank: float


def width_term(width: np.ndarray | float, constants: RankConstants) -> np.ndarray:
    """The paper's w for grasp width(s) theta (m)."""
    theta = np.asarray(width, dtype=float)
    margin = np.minimum(np.abs(theta - constants.alpha), np.abs(theta - constants.beta))
    return 1.0 - np.maximum(0.0, constants.gamma - margin) / constants.gamma


def height_term(grasp_z: np.ndarray | float, support_height: float, constants: RankConstants) -> np.ndarray:
    """The paper's h for grasp position height(s) g_z above the support height h_min (m)."""
    return constants.height_scale * np.abs(np.asarray(grasp_z, dtype=float) - support_height)


def verticality_term(approach_z: np.ndarray | float, constants: RankConstants) -> np.ndarray:
    """The paper's v for the approach axis' z component(s) X_z."""
    return constants.verticality_scale * np.abs(np.asarray(approach_z, dtype=float))


def rank_terms(
    width: np.ndarray | float,
    grasp_z: np.ndarray | float,
    approach_z: np.ndarray | float,
    support_height: float,
    constants: RankConstants,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """w, h, v and R = w * h * v, element-wise over arrays of grasps.

    Args:
        width: grasp width(s) theta (m).
        grasp_z: grasp position height(s) g_z in the robot base frame (m).
        approach_z: z component(s) of the approach axis in the robot base frame.
        support_height: h_min, the height of what the objects lie on (floor or basket bottom), m.
        constants: the rank's constants.

    Returns:
        ``(w, h, v, rank)`` arrays.
    """
    w = width_term(width, constants)
    h = height_term(grasp_z, support_height, constants)
    v = verticality_term(approach_z, constants)
    return w, h, v, w * h * v


def grasp_rank(grasp: Grasp, support_height: float, constants: RankConstants) -> RankTerms:
    """The rank of one grasp given in the robot base frame."""
    w, h, v, rank = rank_terms(grasp.width, grasp.position[2], grasp.approach[2], support_height, constants)
    return RankTerms(float(w), float(h), float(v), float(rank))


def rank_grasps(
    grasps: Sequence[Grasp], support_height: float, constants: RankConstants
) -> list[tuple[Grasp, RankTerms]]:
    """Grasps (robot base frame) with their rank, best first; ties keep the input order.

    Args:
        grasps: the grasps, in the robot base frame.
        support_height: h_min (m): the floor or the basket bottom.
        constants: the rank's constants.

    Returns:
        ``(grasp, terms)`` pairs sorted by descending R.
    """
    ranked = [(grasp, grasp_rank(grasp, support_height, constants)) for grasp in grasps]
    return sorted(ranked, key=lambda pair: -pair[1].rank)
