"""Grasp quality against known object meshes: graspnet-style force closure and average precision.

Only usable where the true geometry is known (simulation, benchmarks); the detector never sees it.

Hand model (GPD's, from :class:`~autotrans.config.GripperConfig`): the grasp's position is the centre of the
hand base; the fingers run from there along the approach for ``hand_depth``; each finger is a box
``finger_width`` (along the closing direction) by ``hand_height`` (along the hand axis) by ``hand_depth``, the
two open fingers span ``outer_diameter`` from outside to outside, so the open gap is
``outer_diameter - 2 * finger_width``; a palm box ``palm_depth`` long, as wide as the hand, sits behind the base.

Evaluation of one grasp:

1. Collision: the open hand (both fingers and the palm) must not intersect any mesh (python-fcl; a box buried
   wholly inside a watertight mesh also counts) nor reach below the floor plane ``z = floor_z``. A colliding
   grasp fails.
2. Contacts: ``contact_lines`` lines of action along the closing direction, at depths evenly spread over the
   closing region (hand base to fingertips) in the hand's centre plane. On each line both jaws close toward each
   other from their open inner faces: a ray from each jaw (starting ``ray_offset`` outside the face) finds the
   first mesh surface it enters. The jaws of a parallel gripper meet the object first where it is widest, so
   the line with the widest pair of contacts is used (lines within ``tie_tolerance`` of it are tied and the
   middle one is taken). No line with a contact on both sides, or contacts farther apart than ``max_width``,
   makes the grasp empty, and it fails.
3. Force closure (the two-contact "antipodality" test Dex-Net and graspnet use): at each contact, the angle
   between the inward surface normal and the line to the other contact must be at most ``atan(mu)``. The
   grasp's ``mu_min`` is the least of ``friction_coefficients`` that passes, or None when none does.
   A grasp asking for a wider opening than ``max_width`` (its ``width``) also fails.

Average precision (graspnetAPI's definition): with the grasps in rank order, the precision at k for friction mu
is the number of grasps among the first k that are positive at mu (``mu_min`` exists and ``mu_min <= mu``)
divided by k; when fewer than k grasps are given, the missing ones count as negatives. AP is the mean of the
precision over k = 1..top_k and over all mu of ``friction_coefficients``; AP0.4 and AP0.8 are the means over k at
mu = 0.4 and 0.8 alone. All are fractions in [0, 1] (graspnet prints them times 100).
"""

from __future__ import annotations

import math
import typing
from collections.abc import Sequence
from dataclasses import dataclass

import fcl
import numpy as np
import trimesh

from autotrans.config import GripperConfig, QualityConfig
from autotrans.interfaces import Grasp

# Numerical slack when comparing an angle with atan(mu), so an exact 0.2-friction case is not lost to rounding.
_ANGLE_EPS = 1e-9
# Ray-triangle test tolerances: boxes grow a little so flat (axis-aligned) ones still overlap, the barycentric
# slack decides edge hits, and rays parallel to a triangle are skipped.
_BOX_SLACK = 1e-9
_BARY_EPS = 1e-9
_DET_EPS = 1e-18
# An arbitrary unit direction well off the axes and the diagonals, for the inside/outside parity test.
_PARITY_DIRECTION = np.array([0.2357, 0.4315, 0.8708]) / np.linalg.norm([0.2357, 0.4315, 0.8708])


@dataclass(frozen=True)
class GraspQuality:
    """What the evaluation found for one grasp.

    Attributes:
        mu_min: least friction coefficient of the tested set giving force closure; None if the grasp fails.
        colliding: the open hand intersects a mesh or the floor.
        empty: the jaws close on nothing on at least one side, or the contacts are too far apart.
        too_wide: the grasp asks for an opening wider than the gripper's max width.
        contacts: (2, 3) contact points, the jaw on the +closing side first; None when a side has no contact.
        normals: (2, 3) inward unit surface normals at the contacts; None when a side has no contact.
        friction_needed: tan of the larger contact angle, the continuous friction the grasp needs (inf beyond
            90 degrees); None when empty.
    """

    mu_min: float | None
    colliding: bool
    empty: bool
    too_wide: bool = False
    contacts: np.ndarray | None = None
    normals: np.ndarray | None = None
    friction_needed: float | None = None

    def positive(self, mu: float) -> bool:
        """Whether the grasp counts as a success at friction ``mu``."""
        return self.mu_min is not None and self.mu_min <= mu + _ANGLE_EPS


@dataclass(frozen=True)
class APResult:
    """Average precision of a ranking.

    Attributes:
        ap: mean precision over k = 1..top_k and over ``mus``.
        ap_by_mu: mean precision over k at each mu.
        precision: (top_k, len(mus)) precision at k (row k - 1) for each mu.
        mus: the friction coefficients averaged over.
        top_k: the ranks averaged over.
        mu_mins: each ranked grasp's mu_min, in rank order (None for failures).
    """

    ap: float
    ap_by_mu: dict[float, float]
    precision: np.ndarray
    mus: tuple[float, ...]
    top_k: int
    mu_mins: tuple[float | None, ...]

    def ap_at(self, mu: float) -> float:
        """Mean precision over k = 1..top_k at one friction coefficient (need not be one of ``mus``)."""
        return float(np.mean(_precision_at_k(self.mu_mins, mu, self.top_k)))

    @property
    def ap04(self) -> float:
        """AP0.4 (graspnet): mean precision over k at mu = 0.4."""
        return self.ap_at(0.4)

    @property
    def ap08(self) -> float:
        """AP0.8 (graspnet): mean precision over k at mu = 0.8."""
        return self.ap_at(0.8)


def _precision_at_k(mu_mins: Sequence[float | None], mu: float, top_k: int) -> np.ndarray:
    hits = np.zeros(top_k)
    flags = [m is not None and m <= mu + _ANGLE_EPS for m in mu_mins[:top_k]]
    hits[: len(flags)] = flags
    return np.cumsum(hits) / np.arange(1, top_k + 1)


def average_precision(
    qualities_in_rank_order: Sequence[GraspQuality], mus: Sequence[float] | None = None, top_k: int | None = None
) -> APResult:
    """The graspnet AP of a ranking (see the module docstring for the definition).

    Args:
        qualities_in_rank_order: the evaluated grasps, best-ranked first.
        mus: friction coefficients to average over; default ``QualityConfig().friction_coefficients``.
        top_k: ranks to average over; default ``QualityConfig().top_k``.
    """
    defaults = QualityConfig()
    mus = tuple(float(m) for m in (defaults.friction_coefficients if mus is None else mus))
    top_k = defaults.top_k if top_k is None else int(top_k)
    if top_k < 1 or not mus:
        raise ValueError("average_precision needs top_k >= 1 and at least one mu")
    mu_mins = tuple(q.mu_min for q in qualities_in_rank_order)
    precision = np.column_stack([_precision_at_k(mu_mins, mu, top_k) for mu in mus])
    by_mu = {mu: float(precision[:, i].mean()) for i, mu in enumerate(mus)}
    return APResult(
        ap=float(precision.mean()), ap_by_mu=by_mu, precision=precision, mus=mus, top_k=top_k, mu_mins=mu_mins
    )


# --------------------------------------------------------------------------------------------------
# Evaluation
# --------------------------------------------------------------------------------------------------


class MeshScene:
    """The known meshes of a scene, prepared once for collision tests (fcl) and segment casts (rtree).

    Preparing takes about 0.6 s per 100 000 faces; pass a MeshScene to :func:`evaluate_grasps` to score
    several batches of grasps against the same scene without paying that again.

    Args:
        meshes: the object meshes, all in one frame.
    """

    def __init__(self, meshes: Sequence[trimesh.Trimesh]):
        self.meshes = [m for m in meshes if len(m.faces)]
        objects = []
        for mesh in self.meshes:
            model = fcl.BVHModel()
            model.beginModel(len(mesh.vertices), len(mesh.faces))
            model.addSubModel(np.asarray(mesh.vertices, dtype=float), np.asarray(mesh.faces, dtype=np.int32))
            model.endModel()
            objects.append(fcl.CollisionObject(model, fcl.Transform()))
        self.manager = fcl.DynamicAABBTreeCollisionManager()
        if objects:
            self.manager.registerObjects(objects)
            self.manager.setup()
        # concatenate() is typed as returning any Geometry; of Trimesh inputs it makes a Trimesh.
        self.combined: trimesh.Trimesh | None = (
            typing.cast(trimesh.Trimesh, trimesh.util.concatenate(self.meshes)) if self.meshes else None
        )
        # which mesh each face of the combined mesh came from, and whether that mesh is closed
        self.face_mesh = np.repeat(np.arange(len(self.meshes)), [len(m.faces) for m in self.meshes])
        self.watertight = np.array([m.is_watertight for m in self.meshes], dtype=bool)

    def hits_box(self, rotation: np.ndarray, centre: np.ndarray, size: np.ndarray) -> bool:
        """Whether a box (size along its rotation's columns) intersects a mesh surface."""
        if not self.meshes:
            return False
        box = fcl.CollisionObject(fcl.Box(*size), fcl.Transform(rotation, centre))
        data = fcl.CollisionData(request=fcl.CollisionRequest())
        self.manager.collide(box, data, fcl.defaultCollisionCallback)
        return bool(data.result.is_collision)

    def cast(
        self, origins: np.ndarray, directions: np.ndarray, reach: np.ndarray, edge_slack: float, pieces: int
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Every crossing of the segments ``origin + t * direction``, 0 <= t <= reach: (segment, t, face) arrays.

        trimesh's ray casting bounds every ray by the whole mesh, which hands hundreds of candidate
        triangles per ray to the exact test on a detailed mesh. Our rays are short segments, so the
        triangle rtree is asked, in bulk, for the boxes of a few short pieces of each segment, and the
        candidates go through a vectorized Moller-Trumbore test.
        """
        empty = np.zeros(0, dtype=np.int64)
        if self.combined is None or len(origins) == 0:
            return empty, np.zeros(0), empty
        cuts = np.linspace(0.0, 1.0, pieces + 1)
        ends = origins[:, None, :] + (cuts[None, :, None] * reach[:, None, None]) * directions[:, None, :]
        low = np.minimum(ends[:, :-1], ends[:, 1:]).reshape(-1, 3) - _BOX_SLACK
        high = np.maximum(ends[:, :-1], ends[:, 1:]).reshape(-1, 3) + _BOX_SLACK
        tri_ids, counts = self.combined.triangles_tree.intersection_v(low, high)
        if len(tri_ids) == 0:
            return empty, np.zeros(0), empty
        ray_ids = np.repeat(np.arange(len(low)) // pieces, counts.astype(np.int64))
        faces = len(self.combined.faces)
        pairs = np.unique(ray_ids.astype(np.int64) * faces + tri_ids.astype(np.int64))
        ray_ids, tri_ids = pairs // faces, pairs % faces
        d = directions[ray_ids]
        triangles = self.combined.triangles[tri_ids]
        edge1 = triangles[:, 1] - triangles[:, 0]
        edge2 = triangles[:, 2] - triangles[:, 0]
        p = np.cross(d, edge2)
        det = np.einsum("ij,ij->i", edge1, p)
        usable = np.abs(det) > _DET_EPS
        inv = np.zeros_like(det)
        inv[usable] = 1.0 / det[usable]
        offset = origins[ray_ids] - triangles[:, 0]
        u = np.einsum("ij,ij->i", offset, p) * inv
        q = np.cross(offset, edge1)
        v = np.einsum("ij,ij->i", d, q) * inv
        t = np.einsum("ij,ij->i", edge2, q) * inv
        hit = (
            usable
            & (u >= -edge_slack)
            & (v >= -edge_slack)
            & (u + v <= 1.0 + edge_slack)
            & (t >= 0.0)
            & (t <= reach[ray_ids])
        )
        return ray_ids[hit], t[hit], tri_ids[hit]

    def first_entries(
        self, origins: np.ndarray, directions: np.ndarray, reach: float, pieces: int
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Per ray: distance to the first surface it enters within ``reach`` (inf if none), point, outward normal."""
        n = len(origins)
        distance = np.full(n, np.inf)
        points = np.full((n, 3), np.nan)
        normals = np.full((n, 3), np.nan)
        # Rays through an edge hit both neighbours rather than neither; the nearer entry wins anyway.
        ray_ids, t, tri_ids = self.cast(origins, directions, np.full(n, reach), _BARY_EPS, pieces)
        if len(ray_ids) == 0:
            return distance, points, normals
        assert self.combined is not None  # cast() found hits, so there is a mesh
        face_normals = self.combined.face_normals[tri_ids]
        entering = np.einsum("ij,ij->i", face_normals, directions[ray_ids]) < 0.0
        ray_ids, t, face_normals = ray_ids[entering], t[entering], face_normals[entering]
        order = np.lexsort((t, ray_ids))
        ray_ids, t, face_normals = ray_ids[order], t[order], face_normals[order]
        first = np.ones(len(ray_ids), dtype=bool)
        first[1:] = ray_ids[1:] != ray_ids[:-1]
        distance[ray_ids[first]] = t[first]
        points[ray_ids[first]] = origins[ray_ids[first]] + t[first, None] * directions[ray_ids[first]]
        normals[ray_ids[first]] = face_normals[first]
        return distance, points, normals

    def buried(self, points: np.ndarray, pieces: int) -> np.ndarray:
        """Which points lie inside a watertight mesh (a box there touches no surface, so fcl misses it).

        Parity test: a segment from the point out past the scene's bounds crosses a closed mesh an odd
        number of times when the point is inside it. The direction is skewed off the axes so the segment
        is unlikely to pass exactly through an edge, where one crossing could count twice.
        """
        inside = np.zeros(len(points), dtype=bool)
        if self.combined is None or len(points) == 0 or not self.watertight.any():
            return inside
        low, high = self.combined.bounds
        within = np.flatnonzero(np.all((points >= low) & (points <= high), axis=1))
        if len(within) == 0:
            return inside
        direction = np.broadcast_to(_PARITY_DIRECTION, (len(within), 3))
        # just past where the segment leaves the scene's box (the direction's components are all positive)
        reach = ((high - points[within]) / _PARITY_DIRECTION).min(axis=1) * (1.0 + _BARY_EPS) + _BOX_SLACK
        ray_ids, _, tri_ids = self.cast(points[within], direction, reach, -_BARY_EPS, pieces)
        mesh_ids = self.face_mesh[tri_ids]
        closed = self.watertight[mesh_ids]
        crossings = np.zeros((len(within), len(self.meshes)), dtype=np.int64)
        np.add.at(crossings, (ray_ids[closed], mesh_ids[closed]), 1)
        inside[within] = (crossings % 2 == 1).any(axis=1)
        return inside


def _hand_boxes(grasp: Grasp, gripper: GripperConfig, config: QualityConfig) -> list[tuple[np.ndarray, np.ndarray]]:
    """(centre, size in the hand frame [approach, closing, axis]) of the two open fingers and the palm."""
    approach, closing = grasp.rotation[:, 0], grasp.rotation[:, 1]
    lateral = gripper.outer_diameter / 2.0 - gripper.finger_width / 2.0
    finger = np.array([gripper.hand_depth, gripper.finger_width, gripper.hand_height])
    palm = np.array([config.palm_depth, gripper.outer_diameter, gripper.hand_height])
    tip_mid = grasp.position + approach * gripper.hand_depth / 2.0
    boxes = [(tip_mid + side * lateral * closing, finger) for side in (1.0, -1.0)]
    if config.palm_depth > 0.0:
        boxes.append((grasp.position - approach * config.palm_depth / 2.0, palm))
    return boxes


def _below_floor(rotation: np.ndarray, centre: np.ndarray, size: np.ndarray, floor_z: float) -> bool:
    lowest = centre[2] - float(np.abs(rotation[2, :]) @ (size / 2.0))
    return lowest < floor_z


def _least_mu(angle: float, mus: Sequence[float]) -> float | None:
    for mu in sorted(mus):
        if angle <= math.atan(mu) + _ANGLE_EPS:
            return float(mu)
    return None


def evaluate_grasps(
    grasps: Sequence[Grasp],
    meshes: Sequence[trimesh.Trimesh] | MeshScene,
    gripper: GripperConfig,
    floor_z: float | None = 0.0,
    config: QualityConfig | None = None,
) -> list[GraspQuality]:
    """Score grasps against the true object meshes (see the module docstring for the exact test).

    Args:
        grasps: the grasps, in the meshes' frame.
        meshes: the known object meshes of the scene, or a :class:`MeshScene` made from them.
        gripper: the hand geometry and the max width.
        floor_z: height of a floor plane the hand must stay above; None for no floor.
        config: the metric's parameters; default ``QualityConfig()``.

    Returns:
        One :class:`GraspQuality` per grasp, in order.
    """
    config = QualityConfig() if config is None else config
    scene = meshes if isinstance(meshes, MeshScene) else MeshScene(meshes)
    gap = gripper.outer_diameter - 2.0 * gripper.finger_width
    start = gap / 2.0 + config.ray_offset
    reach = 2.0 * start
    lines = config.contact_lines
    depths = gripper.hand_depth * (np.arange(lines) + 0.5) / lines

    # Every grasp's rays in one batch: grasp g, side s (0: jaw on +closing, 1: jaw on -closing), line k.
    positions = np.array([g.position for g in grasps], dtype=float).reshape(-1, 3)
    rotations = np.array([g.rotation for g in grasps], dtype=float).reshape(-1, 3, 3)
    approach, closing = rotations[:, :, 0], rotations[:, :, 1]
    centres = positions[:, None, :] + depths[None, :, None] * approach[:, None, :]  # (G, K, 3)
    origins = np.stack([centres + start * closing[:, None, :], centres - start * closing[:, None, :]], axis=1)
    directions = np.stack(
        [np.repeat(-closing[:, None, :], lines, axis=1), np.repeat(closing[:, None, :], lines, axis=1)], axis=1
    )
    distance, points, outward = scene.first_entries(
        origins.reshape(-1, 3), directions.reshape(-1, 3), reach, config.ray_pieces
    )
    shape = (len(grasps), 2, lines)
    distance, points, outward = distance.reshape(shape), points.reshape(*shape, 3), outward.reshape(*shape, 3)

    boxes = [_hand_boxes(g, gripper, config) for g in grasps]
    box_centres = np.array([c for hand in boxes for c, _ in hand]).reshape(-1, 3)
    buried = scene.buried(box_centres, config.ray_pieces).reshape(len(grasps), len(boxes[0]) if boxes else 0)

    results = []
    for index, grasp in enumerate(grasps):
        rotation = rotations[index]
        colliding = bool(buried[index].any()) or any(
            scene.hits_box(rotation, centre, size)
            or (floor_z is not None and _below_floor(rotation, centre, size, floor_z))
            for centre, size in boxes[index]
        )
        too_wide = grasp.width > gripper.max_width
        separation = reach - distance[index, 0] - distance[index, 1]  # inf sums give -inf: no pair on that line
        valid = np.isfinite(separation) & (separation > 0.0)
        if not valid.any():
            results.append(GraspQuality(mu_min=None, colliding=colliding, empty=True, too_wide=too_wide))
            continue
        widest = separation[valid].max()
        tied = np.flatnonzero(valid & (separation >= widest - config.tie_tolerance))
        line = int(tied[len(tied) // 2])
        contacts = points[index, :, line]
        inward = -outward[index, :, line]
        inward /= np.linalg.norm(inward, axis=1, keepdims=True)
        joining = contacts[1] - contacts[0]
        length = float(np.linalg.norm(joining))
        if length > gripper.max_width:
            results.append(
                GraspQuality(
                    mu_min=None, colliding=colliding, empty=True, too_wide=too_wide, contacts=contacts, normals=inward
                )
            )
            continue
        joining /= length
        angles = np.arccos(np.clip([inward[0] @ joining, -(inward[1] @ joining)], -1.0, 1.0))
        worst = float(angles.max())
        needed = math.tan(worst) if worst < math.pi / 2.0 else math.inf
        mu_min = None if colliding or too_wide else _least_mu(worst, config.friction_coefficients)
        results.append(
            GraspQuality(
                mu_min=mu_min,
                colliding=colliding,
                empty=False,
                too_wide=too_wide,
                contacts=contacts,
                normals=inward,
                friction_needed=needed,
            )
        )
    return results
