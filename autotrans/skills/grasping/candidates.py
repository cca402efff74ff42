"""GPD-style grasp candidates on an unsegmented point cloud.

The steps follow GPD's candidate generator (atenpas/gpd, hand search with a finger hand): thin the
cloud, estimate normals toward the cameras, draw random seed points, build a local frame at each seed
from the normals around it, then try a parallel-jaw hand at several orientations about the seed's
curvature axis and at several lateral offsets. A hand is kept if its palm and fingers are free, it
could be pushed onto the object, and something lies between its fingers.

Hand frame (columns of a candidate's rotation): x = approach (into the surface), y = closing
direction (the left finger sits at low y), z = hand axis. Coordinates below are in that frame, with
the origin at the seed point.

Everything runs on flat numpy arrays of (seed, neighbour) pairs, grouped by seed, so that the 500 x 8
hand hypotheses of one detection cost a few dozen array operations rather than a Python loop each.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from autotrans.config import GraspingConfig, GripperConfig
from autotrans.interfaces import PointCloud
from autotrans.skills.perception import pointcloud

if TYPE_CHECKING:  # scipy is imported where it is used: importing it costs 0.2 s
    from scipy.spatial import cKDTree

# Rot_y(pi): turns the local frame [normal, binormal, curvature] so that x points into the surface.
_FLIP_Y = np.diag([-1.0, 1.0, -1.0])
# Float slack when counting deepening steps (so 0.01 + 10 * 0.005 still reaches 0.06).
_STEP_EPS = 1e-9


def search_radius(gripper: GripperConfig) -> float:
    """Radius of the neighbourhood a hand at a seed can touch: max(outer - finger, depth, height / 2).

    Args:
        gripper: the hand geometry.

    Returns:
        The radius in metres (0.095 m for the 85 mm hand).
    """
    return max(gripper.outer_diameter - gripper.finger_width, gripper.hand_depth, gripper.hand_height / 2.0)


def orientation_angles(count: int) -> np.ndarray:
    """Hand rotations about the curvature axis: ``count`` evenly spaced angles over [-pi/2, pi/2).

    Args:
        count: number of orientations (8 in GPD).

    Returns:
        (count,) angles in radians; for 8: -90, -67.5, ..., +67.5 degrees.
    """
    return np.linspace(-math.pi / 2.0, math.pi / 2.0, count + 1)[:-1]


def orientation_rotations(count: int) -> np.ndarray:
    """The hand frame of each orientation expressed in the local frame [normal, binormal, curvature].

    Args:
        count: number of orientations.

    Returns:
        (count, 3, 3): ``Rot_y(pi) @ Rot_z(angle)``; a seed's hand frame is ``local_frame @ this``.
    """
    angles = orientation_angles(count)
    c, s = np.cos(angles), np.sin(angles)
    rot_z = np.zeros((count, 3, 3))
    rot_z[:, 0, 0], rot_z[:, 0, 1], rot_z[:, 1, 0], rot_z[:, 1, 1], rot_z[:, 2, 2] = c, -s, s, c, 1.0
    return _FLIP_Y @ rot_z


def normal_rotations(count: int) -> np.ndarray:
    """Hand frames turned about the seed's normal (GPD's ``hand_axes`` 0), in the local frame.

    The approach stays straight into the surface while the closing direction turns: ``count`` angles over
    [-pi/2, pi/2), as :func:`orientation_angles`, the zero turn left out (it is the curvature axis' zero turn).

    Args:
        count: number of angles over the half turn; 0 or 1 gives none.

    Returns:
        (count - 1, 3, 3): ``Rot_y(pi) @ Rot_x(angle)`` for each non-zero angle (Rot_x turns about the normal).
    """
    if count <= 1:
        return np.zeros((0, 3, 3))
    angles = orientation_angles(count)
    angles = angles[np.abs(angles) > 1e-12]
    c, s = np.cos(angles), np.sin(angles)
    rot_x = np.zeros((len(angles), 3, 3))
    rot_x[:, 0, 0], rot_x[:, 1, 1], rot_x[:, 1, 2], rot_x[:, 2, 1], rot_x[:, 2, 2] = 1.0, c, -s, s, c
    return _FLIP_Y @ rot_x


def hand_rotations(config: GraspingConfig, normal_turns: int = 0) -> np.ndarray:
    """Every hand frame tried at a seed, in the local frame: the curvature-axis turns, then the normal turns.

    Args:
        config: grasping parameters (``num_orientations`` about the curvature axis).
        normal_turns: angles over the half turn about the normal (:func:`normal_rotations`); 0: none (GPD's default).

    Returns:
        (K, 3, 3); a candidate's ``orientation`` indexes this array.
    """
    return np.concatenate([orientation_rotations(config.num_orientations), normal_rotations(normal_turns)])


def finger_slots(gripper: GripperConfig, placements: int) -> tuple[np.ndarray, np.ndarray]:
    """Lower lateral edges of the left and right finger for each finger placement.

    The hand slides sideways over the seed: placement i puts the right finger's inner face at
    ``linspace(0, outer - finger, n)[i]`` and the left finger one aperture to its left. A finger
    occupies ``[edge, edge + finger_width]`` on the closing axis.

    Args:
        gripper: the hand geometry.
        placements: number of lateral placements (10 in GPD).

    Returns:
        (left, right): each (placements,).
    """
    right = np.linspace(0.0, gripper.outer_diameter - gripper.finger_width, placements)
    left = right - gripper.outer_diameter + gripper.finger_width
    return left, right


@dataclass(frozen=True)
class CandidateSet:
    """Valid hand candidates of one detection, with the cloud points between their fingers.

    Attributes:
        positions: (C, 3) centre of the hand base (GPD's grasp position), cloud frame.
        rotations: (C, 3, 3) columns approach, closing, hand axis.
        widths: (C,) lateral extent of the points between the fingers (GPD's width estimate).
        top: (C,) fingertip position along the approach, hand frame (seed at 0).
        bottom: (C,) palm position along the approach (top - hand depth).
        centre: (C,) lateral centre between the fingers, hand frame.
        surface: (C,) nearest closing-region point along the approach (where the object starts).
        clearance: (C,) smallest lateral gap from either finger to a cloud point along the finger's length.
        seed: (C,) index of the seed point in the processed cloud.
        orientation: (C,) orientation index (see :func:`orientation_angles`).
        placement: (C,) finger placement index.
        closing_offsets: (C + 1,) candidate c's closing points are rows offsets[c]:offsets[c + 1] below.
        closing_points: (M, 3) closing-region points, in each candidate's hand frame (origin at its seed).
        closing_normals: (M, 3) their normals, in the hand frame (NaN until known, see :func:`attach_normals`).
        closing_index: (M,) their rows in the processed cloud.
        frame: the cloud's frame.
    """

    positions: np.ndarray
    rotations: np.ndarray
    widths: np.ndarray
    top: np.ndarray
    bottom: np.ndarray
    centre: np.ndarray
    surface: np.ndarray
    clearance: np.ndarray
    seed: np.ndarray
    orientation: np.ndarray
    placement: np.ndarray
    closing_offsets: np.ndarray
    closing_points: np.ndarray
    closing_normals: np.ndarray
    closing_index: np.ndarray
    frame: str = "base"

    def __len__(self) -> int:
        return len(self.positions)

    @property
    def closing_owner(self) -> np.ndarray:
        """(M,) the candidate each closing point belongs to."""
        return np.repeat(np.arange(len(self)), np.diff(self.closing_offsets))

    def select(self, keep: np.ndarray) -> CandidateSet:
        """The candidates picked by a boolean mask or an index array, in that order, with their points.

        Args:
            keep: (C,) boolean mask, or indices into the candidates.

        Returns:
            A new set holding only those candidates.
        """
        index = np.flatnonzero(keep) if np.asarray(keep).dtype == bool else np.asarray(keep, dtype=np.intp)
        starts, ends = self.closing_offsets[index], self.closing_offsets[index + 1]
        lengths = ends - starts
        offsets = np.concatenate([[0], np.cumsum(lengths)]).astype(np.intp)
        rows = np.repeat(starts - offsets[:-1], lengths) + np.arange(offsets[-1])
        return CandidateSet(
            positions=self.positions[index],
            rotations=self.rotations[index],
            widths=self.widths[index],
            top=self.top[index],
            bottom=self.bottom[index],
            centre=self.centre[index],
            surface=self.surface[index],
            clearance=self.clearance[index],
            seed=self.seed[index],
            orientation=self.orientation[index],
            placement=self.placement[index],
            closing_offsets=offsets,
            closing_points=self.closing_points[rows],
            closing_normals=self.closing_normals[rows],
            closing_index=self.closing_index[rows],
            frame=self.frame,
        )


@dataclass
class SearchCounts:
    """How the hand hypotheses of one search ended (for diagnostics)."""

    hypotheses: int = 0
    palm_collision: int = 0
    no_free_placement: int = 0
    empty_closing_region: int = 0
    valid: int = 0


def preprocess(cloud: PointCloud, config: GraspingConfig) -> PointCloud:
    """GPD's preprocessing before normals: drop non-finite points, crop to the workspace, voxelise.

    Args:
        cloud: the raw cloud, any frame.
        config: grasping parameters (workspace box, voxel size).

    Returns:
        The thinned cloud.
    """
    cloud = pointcloud.remove_non_finite(cloud)
    cloud = pointcloud.crop_box(cloud, config.workspace_min, config.workspace_max)
    return pointcloud.voxel_downsample(cloud, config.voxel_size)


def sample_seeds(count: int, num_seeds: int, rng: np.random.Generator) -> np.ndarray:
    """Seed points drawn uniformly without replacement (all points if there are fewer).

    Args:
        count: number of points in the cloud.
        num_seeds: how many to draw.
        rng: the random generator.

    Returns:
        (S,) point indices, ascending.
    """
    if count <= num_seeds:
        return np.arange(count)
    return np.sort(rng.choice(count, size=num_seeds, replace=False))


def neighbourhoods(tree: cKDTree, centres: np.ndarray, radius: float) -> tuple[np.ndarray, np.ndarray]:
    """All points within ``radius`` of each centre, as flat arrays grouped by centre.

    Args:
        tree: a KD-tree over the cloud's points.
        centres: (S, 3) query positions.
        radius: the ball radius.

    Returns:
        (owner, members): for every (centre, point) pair, the centre's number and the point's row.
    """
    lists = tree.query_ball_point(centres, radius, return_sorted=False)
    lengths = np.fromiter((len(item) for item in lists), dtype=np.intp, count=len(lists))
    points = np.fromiter(itertools.chain.from_iterable(lists), dtype=np.intp, count=int(lengths.sum()))
    return np.repeat(np.arange(len(centres)), lengths), points


def local_frames(cloud: PointCloud, tree: cKDTree, seeds: np.ndarray, radius: float) -> np.ndarray:
    """A local reference frame at each seed from the normals within ``radius``.

    With M = sum n n^T over those normals: the frame's normal is the eigenvector of the largest
    eigenvalue, signed like the mean normal (so it keeps pointing toward the cameras); the curvature
    axis is the eigenvector of the smallest; the binormal is curvature x normal, which makes
    [normal, binormal, curvature] a right-handed rotation.

    Args:
        cloud: the processed cloud, with normals.
        tree: a KD-tree over ``cloud.points``.
        seeds: (S,) seed point indices.
        radius: neighbourhood radius (GPD's 1 cm).

    Returns:
        (S, 3, 3) frames, columns normal, binormal, curvature axis.

    Raises:
        ValueError: if the cloud has no normals.
    """
    if cloud.normals is None:
        raise ValueError("local frames need a cloud with normals; run estimate_normals first")
    owner, members = neighbourhoods(tree, cloud.points[seeds], radius)
    return frames_from_normals(cloud.normals[members], owner, len(seeds))


def frames_from_normals(normals: np.ndarray, owner: np.ndarray, count: int) -> np.ndarray:
    """Local frames from the normals around each seed (see :func:`local_frames`).

    Args:
        normals: (P, 3) the normals of each seed's neighbours, grouped by seed.
        owner: (P,) ascending seed number of each normal; every seed has at least one.
        count: number of seeds.

    Returns:
        (count, 3, 3) frames, columns normal, binormal, curvature axis.
    """
    seeds = np.arange(count)
    starts = np.searchsorted(owner, seeds)  # every seed is its own neighbour, so no group is empty
    scatter = np.add.reduceat(normals[:, :, None] * normals[:, None, :], starts, axis=0)
    mean_normal = np.add.reduceat(normals, starts, axis=0)
    vectors = np.linalg.eigh(scatter)[1]  # eigenvalues ascending
    normal = vectors[:, :, 2]
    normal[np.einsum("ij,ij->i", normal, mean_normal) < 0.0] *= -1.0
    curvature = vectors[:, :, 0]
    binormal = np.cross(curvature, normal)
    return np.stack([normal, binormal, curvature], axis=2)


def hand_search(
    cloud: PointCloud,
    tree: cKDTree,
    seeds: np.ndarray,
    frames: np.ndarray,
    config: GraspingConfig,
    gripper: GripperConfig,
    normal_turns: int = 0,
    normal_max_tilt_deg: float = 180.0,
) -> tuple[CandidateSet, SearchCounts]:
    """Try the hand at every seed and orientation; keep the valid candidates.

    For each seed and orientation: take the points within :func:`search_radius`, in the hand frame,
    in the slab |z| < hand height. With the fingertips ``init_bite`` past the seed, a point behind
    the palm rejects the orientation; a placement is feasible if neither finger slot holds a point
    (only points short of the fingertips count). The middle feasible placement is pushed deeper in
    ``deepen_step`` steps, up to the hand depth, while its fingers and palm stay free. The candidate
    is valid if its closing region (between the fingers, between palm and fingertips) holds a point.

    Args:
        cloud: the processed cloud, with normals.
        tree: a KD-tree over ``cloud.points``.
        seeds: (S,) seed point indices.
        frames: (S, 3, 3) local frames from :func:`local_frames`.
        config: grasping parameters.
        gripper: the hand geometry.
        normal_turns: also turn the hand about each seed's normal at this many angles over the half turn
            (:func:`hand_rotations`); 0: about the curvature axis alone, as GPD's default.
        normal_max_tilt_deg: only at seeds whose normal lies within this of straight up (+z; 180: all).

    Returns:
        The valid candidates (orientation-major order) and the outcome counts. Their closing-point
        normals are the cloud's, turned into each hand frame; if the cloud has no normals they are
        NaN until :func:`attach_normals` supplies them.
    """
    n_seeds = len(seeds)
    curvature_turns = orientation_rotations(config.num_orientations)
    turns_about_normal = normal_rotations(normal_turns)
    # Turns about the normal only where the normal points up: on a flat top, whose curvature axis is noise.
    upward = np.flatnonzero(frames[:, 2, 0] >= math.cos(math.radians(normal_max_tilt_deg)) - 1e-12)
    if not len(turns_about_normal):
        upward = upward[:0]
    counts = SearchCounts(hypotheses=n_seeds * len(curvature_turns) + len(upward) * len(turns_about_normal))
    if n_seeds == 0:
        return _empty_set(cloud.frame), counts
    parts = _search_parts(cloud, tree, seeds, frames, curvature_turns, True, config, gripper, counts)
    if len(upward):
        extra = _search_parts(
            cloud, tree, seeds[upward], frames[upward], turns_about_normal, False, config, gripper, counts
        )
        for part in extra:
            part["seed_row"] = upward[part["seed_row"]]
            part["orientation"] = part["orientation"] + len(curvature_turns)
        parts += extra
    if not parts:
        return _empty_set(cloud.frame), counts
    return _assemble(parts, cloud, seeds, frames, hand_rotations(config, normal_turns), counts)


def _search_parts(
    cloud: PointCloud,
    tree: cKDTree,
    seeds: np.ndarray,
    frames: np.ndarray,
    rotations: np.ndarray,
    cut_once: bool,
    config: GraspingConfig,
    gripper: GripperConfig,
    counts: SearchCounts,
) -> list[dict[str, np.ndarray]]:
    """:func:`hand_search` for the given hand turns (local frame); ``cut_once``: they all turn about the curvature axis.

    Returns:
        One dict of arrays per orientation with valid candidates (``seed_row`` indexes ``seeds``,
        ``orientation`` indexes ``rotations``); ``counts`` is updated (all but ``hypotheses``).
    """
    n_seeds, n_place = len(seeds), config.num_finger_placements
    finger, depth, height = gripper.finger_width, gripper.hand_depth, gripper.hand_height
    # Local coordinates [along normal, binormal, curvature] of every neighbour, one seed at a time (a
    # small product per seed is cheaper than gathering a 3 x 3 frame per neighbour). Turning about the
    # hand axis never changes z, so the height slab |z| < hand height is cut here, once for all orientations.
    # Turns about the normal do change z: for those the whole ball is kept and each orientation cuts its own slab.
    neighbours = tree.query_ball_point(cloud.points[seeds], search_radius(gripper), return_sorted=False)
    member_parts, local_parts = [], []
    for s, around in enumerate(neighbours):
        index = np.asarray(around, dtype=np.intp)
        coords = (cloud.points[index] - cloud.points[seeds[s]]) @ frames[s]
        in_slab = np.abs(coords[:, 2]) < height if cut_once else np.ones(len(index), dtype=bool)
        member_parts.append(index[in_slab])
        local_parts.append(coords[in_slab])
    lengths = np.array([len(part) for part in member_parts], dtype=np.intp)
    owner = np.repeat(np.arange(n_seeds), lengths)
    members, local = np.concatenate(member_parts), np.concatenate(local_parts)
    along_normal, along_binormal, along_axis = np.ascontiguousarray(local.T)  # rows: fast elementwise maths
    starts = np.searchsorted(owner, np.arange(n_seeds))  # the seed itself is always in its slab
    left, right = finger_slots(gripper, n_place)
    # Both fingers' slots lie on one evenly spaced grid: right[i] = left[i + n - 1].
    slot_spacing = (right[-1] - right[0]) / (n_place - 1)
    max_steps = math.floor((depth - config.init_bite) / config.deepen_step + _STEP_EPS)

    parts: list[dict[str, np.ndarray]] = []
    for o, turn in enumerate(rotations):
        # Written out: a (P, 3) @ (3,) product is several times slower than three scaled rows.
        x_all = along_normal * turn[0, 0] + along_binormal * turn[1, 0] + along_axis * turn[2, 0]
        y_all = along_normal * turn[0, 1] + along_binormal * turn[1, 1] + along_axis * turn[2, 1]
        if not cut_once:
            # Points outside this orientation's slab neither block nor fill the hand (x beyond any reach).
            z_all = along_normal * turn[0, 2] + along_binormal * turn[1, 2] + along_axis * turn[2, 2]
            x_all[np.abs(z_all) >= height] = np.inf
        nearest_all = np.minimum.reduceat(x_all, starts)
        palm_free = nearest_all >= config.init_bite - depth
        counts.palm_collision += int(np.count_nonzero(~palm_free))
        # Later steps only look at the seeds still in play, so their points are compacted first.
        rows, own, first = _restrict(palm_free, owner)
        seed_rows = np.flatnonzero(palm_free)
        x, y = x_all[rows], y_all[rows]
        n_live = len(seed_rows)
        # Nearest point along the approach inside each finger slot (left slot i is grid slot i, right
        # slot i is grid slot i + n - 1).
        slot_x = _slot_minimum(own, x, y, left[0], slot_spacing, 2 * n_place - 1, finger, n_live)
        free = slot_x >= config.init_bite
        feasible = free[:, :n_place] & free[:, n_place - 1 :]
        n_feasible = feasible.sum(axis=1)
        hit = n_feasible > 0
        counts.no_free_placement += int(np.count_nonzero(~hit))
        if not hit.any():
            continue
        # GPD deepens the middle feasible placement (the ceil(k/2)-th one).
        rank = np.cumsum(feasible, axis=1)
        chosen = np.argmax(rank >= np.ceil(n_feasible / 2.0)[:, None], axis=1)[hit]
        slot_x, nearest = slot_x[hit], nearest_all[seed_rows[hit]]
        sub, own, first = _restrict(hit, own)
        rows, x, y, seed_rows = rows[sub], x[sub], y[sub], seed_rows[hit]
        live = np.arange(len(chosen))
        finger_x = np.minimum(slot_x[live, chosen], slot_x[live, chosen + n_place - 1])
        # Deepest step at which the fingers (free while their nearest x >= bite) and the palm (free
        # while nearest >= bite - depth) stay free; both only get worse deeper, so this equals stepping.
        room = np.minimum(finger_x - config.init_bite, nearest + depth - config.init_bite)
        top = (
            config.init_bite
            + np.clip(np.floor(room / config.deepen_step + _STEP_EPS), 0, max_steps) * config.deepen_step
        )
        bottom = top - depth
        inner_lo, inner_hi = left[chosen] + finger, right[chosen]
        top_p, bottom_p = top[own], bottom[own]
        closing = (x > bottom_p) & (x < top_p) & (y > inner_lo[own]) & (y < inner_hi[own])
        n_closing = np.add.reduceat(closing.astype(np.intp), first)
        valid = n_closing > 0
        counts.empty_closing_region += int(np.count_nonzero(~valid))
        if not valid.any():
            continue
        y_lo = np.minimum.reduceat(np.where(closing, y, np.inf), first)
        y_hi = np.maximum.reduceat(np.where(closing, y, -np.inf), first)
        surface = np.minimum.reduceat(np.where(closing, x, np.inf), first)
        # Lateral gap from each finger (over its length) to any point, inside or outside the hand.
        along = (x >= bottom_p) & (x <= top_p)
        gap = np.minimum(_interval_gap(y, left[chosen][own], finger), _interval_gap(y, right[chosen][own], finger))
        clearance = np.minimum.reduceat(np.where(along, gap, np.inf), first)
        keep_point = closing & valid[own]
        parts.append(
            {
                "seed_row": seed_rows[valid],
                "orientation": np.full(np.count_nonzero(valid), o),
                "placement": chosen[valid],
                "top": top[valid],
                "bottom": bottom[valid],
                "centre": 0.5 * (inner_lo + inner_hi)[valid],
                "width": (y_hi - y_lo)[valid],
                "surface": surface[valid],
                "clearance": clearance[valid],
                "n_closing": n_closing[valid],
                "points": local[rows[keep_point]] @ turn,
                "members": members[rows[keep_point]],
            }
        )
    return parts


def _restrict(keep: np.ndarray, owner: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Compact grouped points to the groups in ``keep``.

    Args:
        keep: (G,) which groups stay.
        owner: (P,) ascending group of each point; every kept group has a point.

    Returns:
        (rows, owner, first): the surviving point rows, their new group numbers (0..kept-1, ascending)
        and the first row of each new group.
    """
    renumber = np.cumsum(keep) - 1
    rows = np.flatnonzero(keep[owner])
    new_owner = renumber[owner[rows]]
    return rows, new_owner, np.searchsorted(new_owner, np.arange(int(np.count_nonzero(keep))))


def _slot_minimum(
    owner: np.ndarray,
    x: np.ndarray,
    y: np.ndarray,
    first_edge: float,
    spacing: float,
    slots: int,
    finger: float,
    groups: int,
) -> np.ndarray:
    """Smallest x of the points inside each finger slot of each group (inf where a slot is empty).

    Slot k spans (first_edge + k * spacing, that + finger) on y (open: a point on an edge only touches).
    The edges are evenly spaced, so each point's slot is found arithmetically instead of testing
    every slot; more than one slot is tried only when slots overlap (spacing < finger width).

    Returns:
        (groups, slots) array.
    """
    nearest = np.full(groups * slots, np.inf)
    offset = y - first_edge
    last = np.floor(offset / spacing).astype(np.intp)
    for back in range(math.ceil(finger / spacing)):
        slot = last - back
        into = offset - slot * spacing  # how far past the slot's lower edge
        inside = (into > 0.0) & (into < finger) & (slot >= 0) & (slot < slots)
        np.minimum.at(nearest, owner[inside] * slots + slot[inside], x[inside])
    return nearest.reshape(groups, slots)


def _interval_gap(y: np.ndarray, lower: np.ndarray, width: float) -> np.ndarray:
    """Distance on one axis from each y to the interval [lower, lower + width] (0 inside)."""
    return np.maximum(np.maximum(lower - y, y - (lower + width)), 0.0)


def _assemble(
    parts: list[dict[str, np.ndarray]],
    cloud: PointCloud,
    seeds: np.ndarray,
    frames: np.ndarray,
    rotations: np.ndarray,
    counts: SearchCounts,
) -> tuple[CandidateSet, SearchCounts]:
    """Join the per-orientation results into one candidate set in the cloud frame."""

    def cat(key: str) -> np.ndarray:
        return np.concatenate([p[key] for p in parts])

    seed_row, orientation = cat("seed_row"), cat("orientation")
    hand_rot = frames[seed_row] @ rotations[orientation]
    top, bottom, centre = cat("top"), cat("bottom"), cat("centre")
    base_local = np.column_stack([bottom, centre, np.zeros_like(bottom)])
    positions = cloud.points[seeds[seed_row]] + np.einsum("cij,cj->ci", hand_rot, base_local)
    n_closing = cat("n_closing")
    offsets = np.concatenate([[0], np.cumsum(n_closing)]).astype(np.intp)
    members = cat("members")
    counts.valid = len(seed_row)
    result = CandidateSet(
        positions=positions,
        rotations=hand_rot,
        widths=cat("width"),
        top=top,
        bottom=bottom,
        centre=centre,
        surface=cat("surface"),
        clearance=cat("clearance"),
        seed=seeds[seed_row],
        orientation=orientation,
        placement=cat("placement"),
        closing_offsets=offsets,
        closing_points=cat("points"),
        closing_normals=np.full((len(members), 3), np.nan),
        closing_index=members,
        frame=cloud.frame,
    )
    if cloud.normals is not None:
        result = attach_normals(result, cloud.normals[members])
    return result, counts


def attach_normals(candidates: CandidateSet, normals: np.ndarray) -> CandidateSet:
    """The candidates with their closing points' normals, given in the cloud frame, turned into each hand frame.

    Args:
        candidates: the candidates.
        normals: (M, 3) cloud-frame normals of ``candidates.closing_index``, in that order.

    Returns:
        A copy whose ``closing_normals`` are n_hand = R^T n.
    """
    rotations = candidates.rotations[candidates.closing_owner]
    return dataclasses.replace(candidates, closing_normals=np.einsum("mij,mi->mj", rotations, normals))


def _empty_set(frame: str) -> CandidateSet:
    """A candidate set with no candidates."""
    none_f, none_i = np.zeros(0), np.zeros(0, dtype=np.intp)
    return CandidateSet(
        positions=np.zeros((0, 3)),
        rotations=np.zeros((0, 3, 3)),
        widths=none_f,
        top=none_f,
        bottom=none_f,
        centre=none_f,
        surface=none_f,
        clearance=none_f,
        seed=none_i,
        orientation=none_i,
        placement=none_i,
        closing_offsets=np.zeros(1, dtype=np.intp),
        closing_points=np.zeros((0, 3)),
        closing_normals=np.zeros((0, 3)),
        closing_index=none_i,
        frame=frame,
    )
