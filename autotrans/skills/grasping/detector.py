"""Grasp detection on an unsegmented point cloud: GPD-style candidates, geometric score, NMS, top K.

Usage::

    config = autotrans.config_loading.load()
    result = detect_grasps(cloud, config.grasping, config.gripper, np.random.default_rng(seed))
    best = result.grasps[0]          # a Grasp in cloud.frame: position = hand-base centre
    best.parts["antipodal"]          # the score's parts, see autotrans.skills.grasping.scoring
    result.timings["hand_search"]    # seconds per stage

The stages are GPD's: preprocess (non-finite points out, workspace crop, voxels), normals toward
each camera, seeds and local frames, hand search; then the weights-free score, NMS and the top K.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from autotrans.config import GraspingConfig, GripperConfig, NormalScalesConfig
from autotrans.errors import InputError
from autotrans.interfaces import Grasp, PointCloud
from autotrans.skills.grasping import candidates as cand
from autotrans.skills.grasping.scoring import non_maximum_suppression, score_candidates
from autotrans.skills.perception import pointcloud

if TYPE_CHECKING:  # scipy is imported where it is used: importing it costs 0.2 s
    from scipy.spatial import cKDTree

STAGES = ("preprocess", "normals", "frames", "hand_search", "scoring", "nms")


@dataclass(frozen=True)
class DetectionResult:
    """The outcome of one detection.

    Attributes:
        grasps: the best grasps after NMS, best first (at most ``top_k``), in the cloud's frame.
        candidates_total: valid candidates scored (inside the aperture limits), before NMS.
        timings: wall-clock seconds per stage (see :data:`STAGES`) and ``total``.
        counts: points and hypotheses at each step (input and processed points, seeds, hypotheses,
            palm collisions, no free placement, empty closing region, valid, width out of range (or
            approach outside the limit), out of the arm's reach,
            scored, FULL and HALF antipodal, returned, normals estimated).
        cloud: the processed cloud (cropped and voxelised) the grasps were found on. Normals that came
            with the input are passed through but not used: the detector estimates its own, only where it
            reads them (``counts["normals_estimated"]``).
    """

    grasps: list[Grasp]
    candidates_total: int
    timings: dict[str, float] = field(default_factory=dict)
    counts: dict[str, int] = field(default_factory=dict)
    cloud: PointCloud | None = None


def check_config(config: GraspingConfig, gripper: GripperConfig) -> None:
    """Refuse parameter combinations that single-field bounds cannot catch.

    Args:
        config: grasping parameters.
        gripper: the hand geometry.

    Raises:
        InputError: one line per problem, naming the keys and the fix.
    """
    problems = []
    if config.init_bite >= gripper.hand_depth:
        problems.append(
            f"grasping.init_bite = {config.init_bite} must be below gripper.hand_depth = "
            f"{gripper.hand_depth}; lower the bite or lengthen the fingers"
        )
    if config.min_width >= gripper.max_width:
        problems.append(
            f"grasping.min_width = {config.min_width} must be below gripper.max_width = {gripper.max_width}"
        )
    if gripper.outer_diameter <= 2.0 * gripper.finger_width:
        problems.append(
            f"gripper.outer_diameter = {gripper.outer_diameter} leaves no room between two fingers of "
            f"{gripper.finger_width}; make it larger than twice the finger width"
        )
    if any(lo > hi for lo, hi in zip(config.workspace_min, config.workspace_max, strict=True)):
        problems.append("grasping.workspace_min must not exceed grasping.workspace_max on any axis; swap them")
    if problems:
        raise InputError(problems)


def detect_grasps(
    cloud: PointCloud,
    config: GraspingConfig,
    gripper: GripperConfig,
    rng: np.random.Generator,
    approach_limit: tuple[np.ndarray, float] | None = None,
    free_space: PointCloud | None = None,
    normal_scales: NormalScalesConfig | None = None,
    reachable: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None,
    normal_turns: int = 0,
    normal_max_tilt_deg: float = 180.0,
) -> DetectionResult:
    """Detect parallel-jaw grasps on any cloud, in any frame, given the viewpoints that saw it.

    Args:
        cloud: the cloud (its viewpoints must be the cameras' positions in the cloud's frame).
        config: grasping parameters.
        gripper: the hand geometry.
        rng: draws the seed points; the same generator state gives the same grasps.
        approach_limit: a direction (3,) and an angle (rad): only candidates approaching within that angle
            of it are scored and returned (GPD's approach-direction filter, before the best K are kept),
            e.g. straight down into a basket. None: every direction.
        free_space: the whole registered view ``cloud`` was cut from (support included), same frame: the
            fingers' seen-free space is read from it (None: from ``cloud``). On object clusters alone, a
            finger going down beside an object looks at no surface, so it is not known to be free.
        normal_scales: a finer normal scale where GPD's bends (thin handles); None: GPD's scale only.
        reachable: given hand-base positions (N, 3) and rotations (N, 3, 3), which the arm reaches (N,) bool;
            only those are scored and returned (GPD's workspace filter, before the best K are kept: the K best
            of a tool lying half out of reach were otherwise spent on its far half). None: all.
        normal_turns: hand turns about each seed's normal as well (GPD's ``hand_axes`` 0), this many angles
            over the half turn; 0: about the curvature axis alone (see ``candidates.hand_rotations``).
        normal_max_tilt_deg: those turns only at seeds whose normal lies within this of straight up (180: all).

    Returns:
        The ranked grasps and the diagnostics.

    Raises:
        InputError: if the configuration is inconsistent (see :func:`check_config`).
    """
    from scipy.spatial import cKDTree  # here, not at the top: importing scipy costs 0.2 s

    check_config(config, gripper)
    timings = dict.fromkeys(STAGES, 0.0)
    clock = time.perf_counter()
    start = clock

    def lap(stage: str) -> None:
        nonlocal clock
        now = time.perf_counter()
        timings[stage] += now - clock
        clock = now

    processed = cand.preprocess(cloud, config)
    tree = cKDTree(processed.points)
    lap("preprocess")
    # Normals are estimated only where they are read: around the seeds (frames) and between the
    # fingers (score). On a large floor most points are neither, so this saves most of the work.
    normals = _LazyNormals(processed, config, normal_scales, tree)
    seeds = cand.sample_seeds(len(processed), config.num_seeds, rng)
    owner, members = cand.neighbourhoods(tree, processed.points[seeds], config.frame_radius)
    lap("frames")
    around_seeds = normals.at(members)
    lap("normals")
    frames = cand.frames_from_normals(around_seeds, owner, len(seeds))
    lap("frames")
    found, search = cand.hand_search(processed, tree, seeds, frames, config, gripper, normal_turns, normal_max_tilt_deg)
    in_range = (found.widths >= config.min_width) & (found.widths <= gripper.max_width)
    if approach_limit is not None:
        direction, angle = approach_limit
        direction = np.asarray(direction, dtype=float) / np.linalg.norm(direction)
        in_range &= found.rotations[:, :, 0] @ direction >= math.cos(angle) - 1e-12
    out_of_reach = 0
    if reachable is not None and in_range.any():
        rows = np.flatnonzero(in_range)
        reached = np.asarray(reachable(found.positions[rows], found.rotations[rows]), dtype=bool)
        out_of_reach = int(np.count_nonzero(~reached))
        in_range[rows] = reached
    scored_set = found.select(in_range)
    lap("hand_search")
    closing_normals = normals.at(scored_set.closing_index)
    lap("normals")
    scored_set = cand.attach_normals(scored_set, closing_normals)
    seen = None if free_space is None else cand.preprocess(free_space, config)
    scores, parts = score_candidates(scored_set, processed, config, gripper, seen)
    lap("scoring")
    kept = non_maximum_suppression(
        scored_set.positions,
        scored_set.rotations,
        scores,
        config.nms_distance,
        math.radians(config.nms_angle_deg),
        config.top_k,
    )
    grasps = [
        Grasp(
            position=scored_set.positions[i].copy(),
            rotation=scored_set.rotations[i].copy(),
            width=float(scored_set.widths[i]),
            score=float(scores[i]),
            parts={name: float(values[i]) for name, values in parts.items()},
            frame=processed.frame,
        )
        for i in kept
    ]
    lap("nms")
    timings["total"] = time.perf_counter() - start
    label = parts["label"]
    counts = {
        "input_points": len(cloud),
        "processed_points": len(processed),
        "seeds": len(seeds),
        "hypotheses": search.hypotheses,
        "palm_collision": search.palm_collision,
        "no_free_placement": search.no_free_placement,
        "empty_closing_region": search.empty_closing_region,
        "valid": search.valid,
        "width_out_of_range": int(np.count_nonzero(~in_range)) - out_of_reach,
        "out_of_reach": out_of_reach,
        "scored": len(scored_set),
        "full_antipodal": int(np.count_nonzero(label == 1.0)),
        "half_antipodal": int(np.count_nonzero(label == 0.5)),
        "returned": len(grasps),
        "normals_estimated": normals.estimated,
    }
    return DetectionResult(
        grasps=grasps, candidates_total=len(scored_set), timings=timings, counts=counts, cloud=processed
    )


class _LazyNormals:
    """Normals of a cloud, estimated on first request and remembered.

    When a request covers a large share of the cloud, all normals are estimated at once instead:
    the all-points path lists each neighbour pair once and is about twice as fast per point. With
    ``normal_scales``, each normal is estimated at the fine radius too, and the fine one is kept where
    the two differ by more than the bend angle and enough points lie within the fine radius.
    """

    _ALL_AT_ONCE = 0.4  # share of the cloud above which estimating everything is cheaper

    def __init__(
        self,
        cloud: PointCloud,
        config: GraspingConfig,
        scales: NormalScalesConfig | None = None,
        tree: cKDTree | None = None,
    ):
        self._cloud, self._config, self._tree = cloud, config, tree
        self._scales = scales if scales is not None and scales.fine_radius > 0.0 else None
        self._normals = np.full((len(cloud), 3), np.nan)
        self._known = np.zeros(len(cloud), dtype=bool)

    @property
    def estimated(self) -> int:
        """How many points have a normal so far."""
        return int(np.count_nonzero(self._known))

    def at(self, rows: np.ndarray) -> np.ndarray:
        """(len(rows), 3) normals of those points."""
        missing = np.unique(rows[~self._known[rows]])
        if len(missing) > self._ALL_AT_ONCE * len(self._cloud):
            self._normals = self._estimate(None)
            self._known[:] = True
        elif len(missing):
            self._normals[missing] = self._estimate(missing)
            self._known[missing] = True
        return self._normals[rows]

    def _estimate(self, rows: np.ndarray | None) -> np.ndarray:
        """GPD's normals at ``rows`` (None: every point), the fine ones where GPD's bend away from them."""
        support = self._config.normals_support_voxel
        coarse = pointcloud.normals_at(self._cloud, self._config.normals_radius, rows, support)
        if self._scales is None:
            return coarse
        fine = pointcloud.normals_at(self._cloud, self._scales.fine_radius, rows, support)
        # Both face the point's camera, so their angle is the plain one.
        bent = np.einsum("ij,ij->i", coarse, fine) < math.cos(math.radians(self._scales.bend_deg))
        if self._tree is None:
            from scipy.spatial import cKDTree  # here, not at the top: importing scipy costs 0.2 s

            self._tree = cKDTree(self._cloud.points)
        at = self._cloud.points if rows is None else self._cloud.points[rows]
        around = self._tree.query_ball_point(at[bent], self._scales.fine_radius, return_length=True)
        bent[bent] = np.asarray(around) >= self._scales.fine_min_points
        coarse[bent] = fine[bent]
        return coarse
