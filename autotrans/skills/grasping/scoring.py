"""A weights-free geometric grasp score, GPD's antipodal label, and non-maximum suppression.

GPD ranks its candidates with a LeNet whose weights we do not have (and would not use), so the
score is built from the same hand-frame points the network would have seen. Every part lies in
[0, 1] (1 is best):

- ``antipodal``: how squarely the surface faces each jaw. For each jaw, the points within
  ``extremal_threshold`` of that jaw's extreme closing point are its contacts; each contributes
  max(0, cos a), a = angle between its normal and the jaw's outward closing direction (-y for the
  left jaw, +y for the right); the jaw's quality is their mean and the part is the mean of the two
  jaws. cos a is the share of the squeeze that pushes into the surface, so tan a is the friction
  the contact needs. The two jaws are averaged, not multiplied, because a single view rarely sees
  both contacts (on the single-view table_mug.pcd none of ~790 candidates is fully antipodal), and
  a score that needs both would be zero almost everywhere.
- ``support``: GPD's viable contacts (extremal, normal inside the friction cone), the fewer of the
  two jaws, saturating at ``min_viable``: a contact patch rather than a single point.
- ``bite``: object length between the fingers along the approach (fingertips minus the nearest
  closing point), saturating at the pad length: deeper bites hold better, up to the pad's end.
- ``clearance``: smallest lateral gap from either finger to a cloud point along the finger's length,
  saturating at ``clearance_full``: room for calibration and depth noise when the fingers go in.
- ``aperture``: the width's margin to [min_width, max_width], saturating at ``aperture_margin`` (the
  paper's w term shape): a width at a limit either cannot be grasped or leaves no slack.
- ``visibility``: share of sample points along both fingers that a camera saw to be empty space.
  GPD's hand search treats every unseen place as free; a finger behind a surface (in its shadow)
  or beyond the edge of the view may hit matter the camera could not see. GPD feeds this shadow
  to its network as an image channel; here it is scored directly.

- ``wrap``: whether the fingers reach past the object's widest section: per jaw, its contacts lying
  more than ``tip_margin`` shallower than the fingertips, saturating at ``wrap_contacts``; the lesser
  of the two jaws. The
  closing region ends at the tips, so when the object still widens beyond them (a lying cup or can
  seen from above, the hand stopped over its equator) every contact sits at the cut: the pads touch
  a surface that slopes away from the palm, and the squeeze pushes the object out of the hand as the
  arm lifts (traced in the garbage benchmark: cups from the basket, no grip). A flat side or an
  equator inside the pads puts contacts all along the pads.

score = visibility * wrap * sum_k w_k part_k / sum_k w_k over the other five parts, with the weights in
GraspingConfig (antipodal counts double as the one part about force closure; the other four are
robustness margins). The weighted mean keeps the score graded: a grasp weak in one part still ranks
by the others. Visibility and wrap multiply instead: visibility is not a quality but the share of the
fingers' path known to be free, and a finger that hits hidden matter fails the grasp whatever its
quality, as a squeeze that pushes the object out of the pads does
(on table_mug.pcd, the hand slid onto the table at the edge of the camera's view, one finger under
the table, would otherwise outrank grasps on the mug).

Also ``label``: GPD's antipodal label as a diagnostic, 1 FULL (both jaws have ``min_viable`` viable
contacts over their common patch), 0.5 HALF (one jaw has viable contacts), 0 none.
"""

from __future__ import annotations

import math

import numpy as np

from autotrans.config import GraspingConfig, GripperConfig
from autotrans.errors import InputError
from autotrans.interfaces import PointCloud
from autotrans.skills.grasping.candidates import CandidateSet
from autotrans.skills.perception.pointcloud import seen_free

PART_NAMES = ("antipodal", "support", "bite", "clearance", "aperture", "visibility", "wrap")
LABEL_NONE, LABEL_HALF, LABEL_FULL = 0.0, 0.5, 1.0


def score_candidates(
    candidates: CandidateSet,
    cloud: PointCloud,
    config: GraspingConfig,
    gripper: GripperConfig,
    free_space: PointCloud | None = None,
) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Score every candidate from its closing-region points and the space its fingers sweep.

    Args:
        candidates: candidates with their hand-frame closing points and normals.
        cloud: the cloud the candidates were found on (its viewpoints tell seen-free space).
        config: grasping parameters (contact thresholds, saturations, weights).
        gripper: the hand (pad length for the bite, widest opening).
        free_space: the whole view the candidates' cloud was cut from, same frame, to tell seen-free space
            (None: ``cloud``). With the support removed from ``cloud``, a finger beside an object looks at
            no surface and is not known to be free; the support behind it shows the camera saw through.

    Returns:
        (scores, parts): scores (C,) in [0, 1]; parts maps each name of :data:`PART_NAMES` plus
        ``label``, ``viable_left`` and ``viable_right`` to a (C,) array.

    Raises:
        InputError: if every score weight is zero.
    """
    weights = np.array(
        [
            config.weight_antipodal,
            config.weight_support,
            config.weight_bite,
            config.weight_clearance,
            config.weight_aperture,
        ]
    )
    if weights.sum() <= 0.0:
        raise InputError("grasping.weight_*: every score weight is zero; set at least one above 0")
    count = len(candidates)
    if count == 0:
        empty = np.zeros(0)
        return empty, {name: empty for name in (*PART_NAMES, "label", "viable_left", "viable_right")}

    starts = candidates.closing_offsets[:-1]  # every candidate has at least one closing point
    owner = candidates.closing_owner
    points, normals = candidates.closing_points, candidates.closing_normals
    x, y, z = points.T
    y_min = np.minimum.reduceat(y, starts)
    y_max = np.maximum.reduceat(y, starts)
    left_contact = y < y_min[owner] + config.extremal_threshold
    right_contact = y > y_max[owner] - config.extremal_threshold
    facing_left, facing_right = -normals[:, 1], normals[:, 1]

    def per_candidate(values: np.ndarray) -> np.ndarray:
        return np.add.reduceat(values, starts)

    quality_left = per_candidate(np.where(left_contact, np.maximum(facing_left, 0.0), 0.0)) / np.maximum(
        per_candidate(left_contact.astype(float)), 1.0
    )
    quality_right = per_candidate(np.where(right_contact, np.maximum(facing_right, 0.0), 0.0)) / np.maximum(
        per_candidate(right_contact.astype(float)), 1.0
    )
    antipodal = 0.5 * (quality_left + quality_right)

    cos_cone = math.cos(math.radians(config.friction_cone_deg))
    viable_left = left_contact & (facing_left > cos_cone)
    viable_right = right_contact & (facing_right > cos_cone)
    n_left = per_candidate(viable_left.astype(np.intp))
    n_right = per_candidate(viable_right.astype(np.intp))
    support = np.minimum(np.minimum(n_left, n_right), config.min_viable) / config.min_viable

    label = np.where((n_left > 0) | (n_right > 0), LABEL_HALF, LABEL_NONE)
    full = _full_antipodal(x, z, viable_left, viable_right, owner, starts, config.min_viable)
    label[full & (n_left > 0) & (n_right > 0)] = LABEL_FULL

    bite = np.clip((candidates.top - candidates.surface) / gripper.pad_size[2], 0.0, 1.0)
    clearance = np.clip(candidates.clearance / config.clearance_full, 0.0, 1.0)
    margin = np.minimum(candidates.widths - config.min_width, gripper.max_width - candidates.widths)
    aperture = np.clip(margin / config.aperture_margin, 0.0, 1.0)
    visibility = finger_visibility(candidates, cloud if free_space is None else free_space, config, gripper)

    # Contacts the fingers reach past: shallower than the tips by more than the margin.
    inside = x < candidates.top[owner] - config.tip_margin

    def reached_past(contact: np.ndarray) -> np.ndarray:
        return np.minimum(per_candidate((contact & inside).astype(float)) / config.wrap_contacts, 1.0)

    wrap = np.minimum(reached_past(left_contact), reached_past(right_contact))

    stacked = np.stack([antipodal, support, bite, clearance, aperture, visibility, wrap])
    scores = visibility * wrap * (weights @ stacked[:-2]) / weights.sum()
    parts = dict(zip(PART_NAMES, stacked, strict=True))
    parts.update(label=label, viable_left=n_left.astype(float), viable_right=n_right.astype(float))
    return scores, parts


def finger_visibility(
    candidates: CandidateSet, cloud: PointCloud, config: GraspingConfig, gripper: GripperConfig
) -> np.ndarray:
    """Share of points along both fingers' centre lines, palm to tip, that a camera saw empty.

    Args:
        candidates: the candidates.
        cloud: the cloud they were found on, with its viewpoints.
        config: sample count, depth-map bin and margin.
        gripper: the hand geometry.

    Returns:
        (C,) values in [0, 1].
    """
    count, samples = len(candidates), config.finger_samples
    along = (np.arange(samples) + 0.5) / samples * gripper.hand_depth
    lateral = 0.5 * (gripper.outer_diameter - gripper.finger_width) * np.array([-1.0, 1.0])
    approach, closing = candidates.rotations[:, :, 0], candidates.rotations[:, :, 1]
    queries = (
        candidates.positions[:, None, None, :]
        + along[None, :, None, None] * approach[:, None, None, :]
        + lateral[None, None, :, None] * closing[:, None, None, :]
    )
    free = seen_free(cloud, queries.reshape(-1, 3), config.visibility_bin, config.visibility_margin)
    return free.reshape(count, -1).mean(axis=1)


def _full_antipodal(
    x: np.ndarray,
    z: np.ndarray,
    viable_left: np.ndarray,
    viable_right: np.ndarray,
    owner: np.ndarray,
    starts: np.ndarray,
    min_viable: int,
) -> np.ndarray:
    """GPD's FULL test: within the x and z extents both jaws' viable contacts share, each has enough."""

    def extent(values: np.ndarray, mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return (
            np.minimum.reduceat(np.where(mask, values, np.inf), starts),
            np.maximum.reduceat(np.where(mask, values, -np.inf), starts),
        )

    (lx0, lx1), (rx0, rx1) = extent(x, viable_left), extent(x, viable_right)
    (lz0, lz1), (rz0, rz1) = extent(z, viable_left), extent(z, viable_right)
    x0, x1 = np.maximum(lx0, rx0)[owner], np.minimum(lx1, rx1)[owner]
    z0, z1 = np.maximum(lz0, rz0)[owner], np.minimum(lz1, rz1)[owner]
    shared = (x >= x0) & (x <= x1) & (z >= z0) & (z <= z1)
    n_left = np.add.reduceat((viable_left & shared).astype(np.intp), starts)
    n_right = np.add.reduceat((viable_right & shared).astype(np.intp), starts)
    return (n_left >= min_viable) & (n_right >= min_viable)


def grasp_angle(rotation: np.ndarray, others: np.ndarray) -> np.ndarray:
    """Rotation angle between one grasp and many, treating a half turn about the approach as the same grasp.

    A parallel-jaw grasp turned 180 degrees about its approach axis swaps its fingers and is the
    same grasp, so the smaller of the two angles is returned.

    Args:
        rotation: (3, 3) columns approach, closing, axis.
        others: (N, 3, 3) the same.

    Returns:
        (N,) angles in radians, in [0, pi].
    """
    dots = np.einsum("ij,nij->nj", rotation, others)  # column-wise dot products
    trace = np.maximum(dots.sum(axis=1), dots[:, 0] - dots[:, 1] - dots[:, 2])
    return np.arccos(np.clip((trace - 1.0) / 2.0, -1.0, 1.0))


def non_maximum_suppression(
    positions: np.ndarray, rotations: np.ndarray, scores: np.ndarray, distance: float, angle: float, limit: int
) -> np.ndarray:
    """Keep the best grasps, dropping any within ``distance`` AND ``angle`` of a better kept one.

    Args:
        positions: (N, 3) grasp positions.
        rotations: (N, 3, 3) grasp rotations.
        scores: (N,) higher is better; ties keep the lower index first.
        distance: position threshold, metres.
        angle: rotation threshold, radians (see :func:`grasp_angle`).
        limit: most grasps to keep.

    Returns:
        Indices of the kept grasps, best first (at most ``limit``).
    """
    order = np.argsort(-scores, kind="stable")
    alive = np.ones(len(order), dtype=bool)
    kept: list[int] = []
    position, rotation = positions[order], rotations[order]
    for rank in range(len(order)):
        if len(kept) >= limit:
            break
        if not alive[rank]:
            continue
        kept.append(int(order[rank]))
        rest = slice(rank + 1, None)
        near = np.linalg.norm(position[rest] - position[rank], axis=1) < distance
        near &= grasp_angle(rotation[rank], rotation[rest]) < angle
        alive[rest] &= ~near
    return np.array(kept, dtype=np.intp)
