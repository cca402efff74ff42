"""Support-surface removal and object clusters: what lies on the floor (or the basket's bottom) before grasping.

The support plane is found by RANSAC on points drawn at random from the cloud: random three-point
hypotheses whose normal lies within ``plane_max_tilt_deg`` of +z, scored by their inliers, the best
refined by least squares (the smallest principal axis of its inliers). Points within
``support_distance`` of the plane, or below it, are the support; what is left above it is split into
objects by Euclidean clustering (neighbour pairs from scipy's ``cKDTree.query_pairs``, clusters as the
connected components of that pair graph, ``scipy.sparse.csgraph``), and clusters smaller than
``min_cluster_points`` are dropped as noise.

RANSAC is written here because no maintained library in the project's dependencies fits a plane:
scipy has no RANSAC, scikit-learn's ``RANSACRegressor`` is not a dependency and fits z = f(x, y)
rather than a plane with a normal constraint, and Open3D's ``segment_plane`` (the usual tool) is not a
dependency either. All hypotheses are scored at once with numpy.

A support has nothing under it: a plane with many points below it (the tops of objects, their sides
under them) is refused. When the support's height is known (the floor, the basket's bottom), a plane farther than
``plane_height_window`` from it is refused, and when no plane is found the known height is used as a
horizontal support (``Segmentation.plane.fitted`` is False then): the self filter may already have
taken the basket's bottom away with the deck it lies on.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from autotrans.config import SegmentationConfig
from autotrans.interfaces import PointCloud
from autotrans.skills.perception.pointcloud import _subset, remove_non_finite

_UP = np.array([0.0, 0.0, 1.0])


@dataclass(frozen=True)
class Plane:
    """A support plane ``normal . p + offset = 0`` with its normal pointing up.

    Attributes:
        normal: (3,) unit normal, z component positive.
        offset: the plane's offset (m): minus its height over the frame origin along the normal.
        inliers: inliers among the points drawn that chose it (0 for a plane that was not fitted).
        fitted: False when the plane is the known support height, not a fit.
    """

    normal: np.ndarray
    offset: float
    inliers: int = 0
    fitted: bool = True

    @property
    def tilt_deg(self) -> float:
        """Angle between the normal and +z (deg)."""
        return math.degrees(math.acos(min(1.0, float(self.normal[2]))))

    def distance(self, points: np.ndarray) -> np.ndarray:
        """Signed distance of each point above the plane (m)."""
        return np.asarray(points, dtype=float).reshape(-1, 3) @ self.normal + self.offset

    def height_at(self, x: float, y: float) -> float:
        """The plane's z at (x, y)."""
        nx, ny, nz = (float(v) for v in self.normal)
        return -(self.offset + nx * x + ny * y) / nz


@dataclass(frozen=True)
class Segmentation:
    """A cloud split into its support plane and the object clusters above it.

    Attributes:
        plane: the support plane, or None when none was found (and no height was known).
        objects: the points of the kept clusters, with their view indices (the detector needs them).
        labels: (len(objects),) cluster of each object point, 0 for the biggest cluster.
        cluster_sizes: points of each cluster, biggest first.
        indices: (len(objects),) row of each object point in the cloud that was segmented.
        counts: points at each step: input, support, above the support, in small (noise) clusters.
    """

    plane: Plane | None
    objects: PointCloud
    labels: np.ndarray
    cluster_sizes: np.ndarray
    indices: np.ndarray
    counts: dict[str, int] = field(default_factory=dict)

    @property
    def cluster_count(self) -> int:
        """How many object clusters were kept."""
        return len(self.cluster_sizes)

    def cluster(self, index: int) -> PointCloud:
        """The points of one cluster (0: the biggest)."""
        return _subset(self.objects, self.labels == index)


def fit_support_plane(
    points: np.ndarray,
    config: SegmentationConfig,
    rng: np.random.Generator,
    support_height: float | None = None,
) -> Plane | None:
    """RANSAC for a near-horizontal plane, refined by least squares on its inliers.

    Args:
        points: (N, 3) points, z up (already drawn from the cloud: every hypothesis is scored on all of them).
        config: iterations, inlier distance, tilt limit, fewest inliers, share of points below, height window.
        rng: draws the hypotheses' points.
        support_height: the support's known height; planes outside the window around it are refused.

    Returns:
        The best plane, or None when no hypothesis within the tilt limit has ``plane_min_points`` inliers, or
        the best has too many points under it.
    """
    points = np.asarray(points, dtype=float).reshape(-1, 3)
    if len(points) < max(3, config.plane_min_points):
        return None
    centre = points.mean(axis=0)
    samples = rng.integers(0, len(points), size=(config.plane_iterations, 3))
    a, b, c = points[samples[:, 0]], points[samples[:, 1]], points[samples[:, 2]]
    normals = np.cross(b - a, c - a)
    length = np.linalg.norm(normals, axis=1)
    usable = length > 1e-12
    normals[usable] /= length[usable, None]
    normals[normals[:, 2] < 0] *= -1.0
    cos_tilt = math.cos(math.radians(config.plane_max_tilt_deg))
    usable &= normals[:, 2] >= cos_tilt - 1e-12
    offsets = -np.einsum("ij,ij->i", normals, a)
    if support_height is not None:
        heights = -(offsets + normals[:, 0] * centre[0] + normals[:, 1] * centre[1]) / np.maximum(normals[:, 2], 1e-12)
        usable &= np.abs(heights - support_height) <= config.plane_height_window
    if not usable.any():
        return None
    normals, offsets = normals[usable], offsets[usable]
    # Score every hypothesis at once: (hypotheses, points) distances, in chunks to bound memory.
    counts = np.zeros(len(normals), dtype=np.int64)
    chunk = max(1, 2_000_000 // len(points))
    for start in range(0, len(normals), chunk):
        part = slice(start, start + chunk)
        distance = np.abs(points @ normals[part].T + offsets[part])
        counts[part] = np.count_nonzero(distance <= config.plane_inlier_distance, axis=0)
    best = int(np.argmax(counts))  # the first of equal counts: deterministic
    if counts[best] < config.plane_min_points:
        return None
    inliers = points[np.abs(points @ normals[best] + offsets[best]) <= config.plane_inlier_distance]
    normal, offset = _least_squares_plane(inliers)
    refined = Plane(normal, offset, int(counts[best]))
    if refined.tilt_deg > config.plane_max_tilt_deg:
        return None
    below = np.count_nonzero(refined.distance(points) < -config.support_distance)
    if below > config.plane_max_below * counts[best]:
        return None  # the tops of objects whose support is out of view (or already removed)
    if support_height is not None and abs(refined.height_at(centre[0], centre[1]) - support_height) > (
        config.plane_height_window
    ):
        return None
    return refined


def _least_squares_plane(points: np.ndarray) -> tuple[np.ndarray, float]:
    """The total-least-squares plane of ``points``: through their mean, normal along the least spread."""
    mean = points.mean(axis=0)
    _, _, vt = np.linalg.svd(points - mean, full_matrices=False)
    normal = vt[-1]
    if normal[2] < 0:
        normal = -normal
    return normal, float(-normal @ mean)


def euclidean_clusters(points: np.ndarray, tolerance: float, cell: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Euclidean clustering: points linked by chains of neighbours closer than ``tolerance`` form one cluster.

    With ``cell`` > 0 the points are first grouped into cubic cells of that edge and the cells' centroids
    are linked instead (each point takes its cell's cluster), at ``tolerance`` plus two cell diagonals:
    every point lies within a diagonal of its cell's centroid, so points closer than ``tolerance`` still
    join, and clusters may also join across gaps up to that longer distance. Most pairs then fall within
    one cell: a 5 cm clustering of 50 000 points takes a fraction of the time.

    Args:
        points: (N, 3) points.
        tolerance: the linking distance (m).
        cell: the grouping cell's edge (m); 0 links the points themselves.

    Returns:
        ``labels`` (N,) with 0 for the biggest cluster (most points), 1 for the next, ... (ties: the cluster
        holding the earlier point first), and ``sizes``, the points of each cluster in that order.
    """
    import scipy.sparse  # here, not at the top: importing scipy costs 0.2 s
    from scipy.sparse.csgraph import connected_components
    from scipy.spatial import cKDTree

    points = np.asarray(points, dtype=float).reshape(-1, 3)
    count = len(points)
    if count == 0:
        return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
    if cell > 0.0:
        cells, member = np.unique(np.floor(points / cell).astype(np.int64), axis=0, return_inverse=True)
        member = member.reshape(-1)
        weight = np.bincount(member, minlength=len(cells)).astype(float)
        nodes = np.column_stack([np.bincount(member, points[:, k], len(cells)) for k in range(3)]) / weight[:, None]
    else:
        member, nodes = np.arange(count), points
    reach = tolerance + (2.0 * math.sqrt(3.0) * cell if cell > 0.0 else 0.0)
    pairs = cKDTree(nodes).query_pairs(reach, output_type="ndarray")
    graph = scipy.sparse.coo_array((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(len(nodes), len(nodes)))
    _, node_cluster = connected_components(graph.tocsr(), directed=False)
    components = node_cluster[member]
    sizes = np.bincount(components)
    first_point = np.full(len(sizes), count)
    np.minimum.at(first_point, components, np.arange(count))
    order = np.lexsort((first_point, -sizes))  # biggest first, then by first point
    rank = np.empty(len(order), dtype=np.int64)
    rank[order] = np.arange(len(order))
    return rank[components], sizes[order]


def segment_objects(
    cloud: PointCloud,
    config: SegmentationConfig,
    rng: np.random.Generator,
    support_height: float | None = None,
    region: tuple[np.ndarray, np.ndarray] | None = None,
) -> Segmentation:
    """Remove the support surface and keep the object clusters above it.

    Args:
        cloud: the registered cloud, z up (robot base frame), the robot's own points already removed.
        config: plane fit and clustering parameters.
        rng: draws RANSAC's hypotheses; the same generator state gives the same result.
        support_height: the support's known height (floor or basket bottom, m), or None.
        region: the support's extent, (2,) lowest and highest x, y (the basket's inside); points outside it
            are left out before anything else (the basket's walls and rim, which the self filter's padding
            leaves where depth noise puts them), counted as ``outside``. None: no bound.

    Returns:
        The plane and the object clusters. Without a plane (none fitted, no height known) every point
        counts as lying above the support.
    """
    finite = np.isfinite(cloud.points).all(axis=1)
    inside = finite.copy()
    if region is not None:
        low, high = (np.asarray(bound, dtype=float).reshape(2) for bound in region)
        xy = np.where(finite[:, None], cloud.points[:, :2], 0.0)
        inside &= np.all((xy >= low) & (xy <= high), axis=1)
    rows = np.flatnonzero(inside)
    outside = int(np.count_nonzero(finite & ~inside))
    cloud = _subset(remove_non_finite(cloud), inside[finite])
    drawn = cloud.points
    if len(cloud) > config.plane_sample_points:
        drawn = cloud.points[np.sort(rng.choice(len(cloud), config.plane_sample_points, replace=False))]
    plane = fit_support_plane(drawn, config, rng, support_height)
    if plane is None and support_height is not None:
        plane = Plane(_UP.copy(), -float(support_height), 0, fitted=False)
    above = np.ones(len(cloud), dtype=bool) if plane is None else plane.distance(cloud.points) > config.support_distance
    candidates = _subset(cloud, above)
    labels, sizes = euclidean_clusters(candidates.points, config.cluster_tolerance)
    kept_clusters = int(np.count_nonzero(sizes >= config.min_cluster_points))
    keep = labels < kept_clusters  # labels are ordered by size, so the big ones come first
    objects = _subset(candidates, keep)
    counts = {
        "input": len(cloud) + outside,
        "outside": outside,
        "support": int(np.count_nonzero(~above)),
        "above": len(candidates),
        "noise": int(np.count_nonzero(~keep)),
        "objects": len(objects),
    }
    indices = rows[above][keep]
    return Segmentation(plane, objects, labels[keep], sizes[:kept_clusters], indices, counts)
