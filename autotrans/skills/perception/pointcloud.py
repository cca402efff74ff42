"""Operations on :class:`autotrans.interfaces.PointCloud`: crop, voxelise, transform, merge, surface normals.

Every function returns a new cloud and keeps each point's ``view_index`` (which camera saw it), because
normals are oriented toward that camera and grasp detection depends on the orientation being right.
"""

from __future__ import annotations

import typing
from collections.abc import Sequence

import numpy as np

from autotrans.interfaces import PointCloud

# Fewer neighbours than this cannot span a plane, so PCA has no normal to give.
_MIN_PLANE_POINTS = 3


def _subset(cloud: PointCloud, keep: np.ndarray) -> PointCloud:
    """The cloud restricted to ``keep`` (a boolean mask or an index array), all per-point fields alike."""
    return PointCloud(
        points=cloud.points[keep],
        frame=cloud.frame,
        viewpoints=cloud.viewpoints,
        view_index=cloud.view_index[keep],
        normals=None if cloud.normals is None else cloud.normals[keep],
        stamp=cloud.stamp,
    )


def remove_non_finite(cloud: PointCloud) -> PointCloud:
    """Drop points with a NaN or infinite coordinate (organized clouds mark missing pixels so).

    Args:
        cloud: any cloud.

    Returns:
        The cloud without those points.
    """
    keep = np.isfinite(cloud.points).all(axis=1)
    return cloud if keep.all() else _subset(cloud, keep)


def crop_box(cloud: PointCloud, lo: Sequence[float] | np.ndarray, hi: Sequence[float] | np.ndarray) -> PointCloud:
    """Keep the points inside an axis-aligned box of the cloud's frame (bounds included).

    Args:
        cloud: the cloud to crop.
        lo: (3,) lower corner.
        hi: (3,) upper corner.

    Returns:
        The points with ``lo <= p <= hi`` on every axis, with their view indices and normals.
    """
    lo_arr = np.asarray(lo, dtype=float).reshape(3)
    hi_arr = np.asarray(hi, dtype=float).reshape(3)
    keep = np.all((cloud.points >= lo_arr) & (cloud.points <= hi_arr), axis=1)
    return _subset(cloud, keep)


def voxel_downsample(cloud: PointCloud, size: float) -> PointCloud:
    """Keep one point per cubic cell of edge ``size``: the measured point nearest the cell's centre.

    GPD snaps the kept point to the cell corner; keeping a real measurement instead avoids shifting
    the surface by up to one cell, and keeps that point's view index and normal.

    Args:
        cloud: the cloud to thin.
        size: cell edge in metres (> 0).

    Returns:
        The thinned cloud, points in their original order.

    Raises:
        ValueError: if ``size`` is not positive.
    """
    if not size > 0.0:
        raise ValueError(f"voxel size must be positive, got {size}")
    if len(cloud) == 0:
        return cloud
    scaled = cloud.points / size
    key = _cell_keys(scaled)
    off_centre = np.sum((scaled - np.floor(scaled) - 0.5) ** 2, axis=1)
    order = np.lexsort((off_centre, key))
    first = np.ones(len(order), dtype=bool)
    first[1:] = key[order[1:]] != key[order[:-1]]
    return _subset(cloud, np.sort(order[first]))


def _cell_keys(scaled: np.ndarray) -> np.ndarray:
    """One int64 key per unit cell of ``scaled`` coordinates (equal keys, same cell)."""
    cells = np.floor(scaled).astype(np.int64)
    cells -= cells.min(axis=0)
    extent = cells.max(axis=0) + 1
    if float(np.prod(extent.astype(float))) < 2.0**62:
        return (cells[:, 0] * extent[1] + cells[:, 1]) * extent[2] + cells[:, 2]
    # A huge, sparse extent would overflow one int64 key: fall back to row-wise uniqueness.
    return np.unique(cells, axis=0, return_inverse=True)[1].reshape(-1)


def transform(cloud: PointCloud, matrix: np.ndarray, frame: str) -> PointCloud:
    """Express the cloud in another frame.

    Args:
        cloud: the cloud, in its current frame.
        matrix: (4, 4) homogeneous transform taking current-frame coordinates to ``frame``.
        frame: the name of the new frame.

    Returns:
        Points, viewpoints and normals (rotated only) in ``frame``.
    """
    matrix = np.asarray(matrix, dtype=float).reshape(4, 4)
    rotation, translation = matrix[:3, :3], matrix[:3, 3]
    return PointCloud(
        points=cloud.points @ rotation.T + translation,
        frame=frame,
        viewpoints=cloud.viewpoints @ rotation.T + translation,
        view_index=cloud.view_index,
        normals=None if cloud.normals is None else cloud.normals @ rotation.T,
        stamp=cloud.stamp,
    )


def merge(clouds: Sequence[PointCloud]) -> PointCloud:
    """Concatenate clouds of one frame; each keeps its own viewpoints (view indices are shifted).

    Args:
        clouds: one or more clouds, all in the same frame.

    Returns:
        One cloud; normals are kept only if every input has them; the stamp is the latest.

    Raises:
        ValueError: on an empty list or clouds in different frames.
    """
    if not clouds:
        raise ValueError("merge needs at least one cloud")
    frames = {c.frame for c in clouds}
    if len(frames) != 1:
        raise ValueError(f"clouds are in different frames {sorted(frames)}; transform them into one first")
    offsets = np.cumsum([0] + [len(c.viewpoints) for c in clouds[:-1]])
    with_normals = all(c.normals is not None for c in clouds)
    return PointCloud(
        points=np.concatenate([c.points for c in clouds]),
        frame=clouds[0].frame,
        viewpoints=np.concatenate([c.viewpoints for c in clouds]),
        view_index=np.concatenate([c.view_index + off for c, off in zip(clouds, offsets, strict=True)]),
        normals=np.concatenate([typing.cast(np.ndarray, c.normals) for c in clouds]) if with_normals else None,
        stamp=max(c.stamp for c in clouds),
    )


def estimate_normals(cloud: PointCloud, radius: float, support_voxel: float = 0.0) -> PointCloud:
    """Surface normals by PCA over each point's ``radius`` neighbourhood, oriented toward its camera.

    As GPD does for unorganized clouds, each camera's points are treated separately (neighbours come
    from the same view), and every normal is flipped, if needed, to point toward the viewpoint of the
    camera that saw the point; a wrong viewpoint would turn every normal inward. A point with fewer
    than three neighbours spans no plane; its normal is the direction to its camera.

    The neighbourhood sums are computed for all points at once: the KD-tree lists the neighbour
    pairs, and a sparse pair matrix times the per-point moments (1, p, p p^T) gives every
    neighbourhood's count, mean and covariance in one product (a Python loop over points would be
    ~100 times slower).

    With ``support_voxel`` > 0 the neighbours are grouped into cells of that size first: each cell
    holds the exact moment sums of its points, and a cell counts for a point when the cell's
    centroid lies within ``radius``. Only the ball's rim is approximated (to about half a cell), and
    a 3 cm ball then needs ~30 cells instead of ~300 points (on table_mug.pcd, 1 cm cells were
    5-7 times faster with a median error of 0.2 degrees, 95th percentile 2.8).

    Args:
        cloud: any cloud with valid viewpoints.
        radius: neighbourhood radius in metres (> 0).
        support_voxel: cell size for grouped neighbours (m); 0 uses every neighbour exactly.

    Returns:
        The same points with unit ``normals``.

    Raises:
        ValueError: if ``radius`` is not positive.
    """
    normals = normals_at(cloud, radius, None, support_voxel)
    return PointCloud(
        points=cloud.points,
        frame=cloud.frame,
        viewpoints=cloud.viewpoints,
        view_index=cloud.view_index,
        normals=normals,
        stamp=cloud.stamp,
    )


def normals_at(
    cloud: PointCloud, radius: float, indices: np.ndarray | None = None, support_voxel: float = 0.0
) -> np.ndarray:
    """The normals :func:`estimate_normals` gives, for the points at ``indices`` only.

    Neighbours still come from the whole cloud (the point's own view), so the result for a point is
    the same whether it is asked for alone or with all others. Asking only for the points that are
    used (grasp detection needs them near its seeds and between the fingers) saves most of the work
    on large, sparse clouds.

    Args:
        cloud: any cloud with valid viewpoints.
        radius: neighbourhood radius in metres (> 0).
        indices: rows of the points wanted; None for all, in order.
        support_voxel: cell size for grouped neighbours (m); 0 uses every neighbour exactly.

    Returns:
        (len(indices), 3) unit normals (N rows when ``indices`` is None).

    Raises:
        ValueError: if ``radius`` is not positive.
    """
    if not radius > 0.0:
        raise ValueError(f"normal radius must be positive, got {radius}")
    rows = None if indices is None else np.asarray(indices, dtype=np.intp).reshape(-1)
    wanted_view = cloud.view_index if rows is None else cloud.view_index[rows]
    normals = np.zeros((len(wanted_view), 3))
    for view in np.unique(wanted_view):
        members = np.flatnonzero(cloud.view_index == view)
        slots = np.flatnonzero(wanted_view == view)
        queries = None if rows is None else cloud.points[rows[slots]]  # None: every point of the view
        normals[slots] = _view_normals(cloud.points[members], queries, cloud.viewpoints[view], radius, support_voxel)
    return normals


def _view_normals(
    points: np.ndarray, queries: np.ndarray | None, viewpoint: np.ndarray, radius: float, support_voxel: float
) -> np.ndarray:
    """Oriented PCA normals at ``queries`` (None: at every point) from one camera's ``points``."""
    count = len(points)
    origin = points.mean(axis=0)
    x, y, z = (points - origin).T  # centred, which keeps the moment sums well conditioned
    moments = np.column_stack([np.ones(count), x, y, z, x * x, x * y, x * z, y * y, y * z, z * z])
    at = points if queries is None else queries
    if support_voxel > 0.0:
        cell_of = np.unique(_cell_keys(points / support_voxel), return_inverse=True)[1]
        n_cells = int(cell_of.max()) + 1
        cell_moments = np.column_stack([np.bincount(cell_of, weights=m, minlength=n_cells) for m in moments.T])
        centroids = cell_moments[:, 1:4] / cell_moments[:, :1] + origin
        sums = _neighbour_sums(at, centroids, cell_moments, radius)
    elif queries is None:
        import scipy.sparse  # here, not at the top: importing scipy costs 0.2 s
        from scipy.spatial import cKDTree

        pairs = cKDTree(points).query_pairs(radius, output_type="ndarray")
        upper = scipy.sparse.coo_array((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(count, count))
        sums = moments + upper @ moments + upper.T @ moments  # each point is its own neighbour too
    else:
        sums = _neighbour_sums(queries, points, moments, radius)
    n = sums[:, 0]
    safe_n = np.maximum(n, 1.0)
    mean = sums[:, 1:4] / safe_n[:, None]
    cov = np.empty((len(at), 3, 3))
    for k, (a, b) in enumerate(((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2))):
        cov[:, a, b] = sums[:, 4 + k] / safe_n - mean[:, a] * mean[:, b]
        cov[:, b, a] = cov[:, a, b]
    normals = np.linalg.eigh(cov)[1][:, :, 0]  # eigenvector of the smallest eigenvalue
    to_camera = viewpoint - at
    distance = np.linalg.norm(to_camera, axis=1, keepdims=True)
    to_camera = np.divide(to_camera, distance, out=np.zeros_like(to_camera), where=distance > 0)
    sparse = n < _MIN_PLANE_POINTS
    normals[sparse] = to_camera[sparse]
    flip = np.einsum("ij,ij->i", normals, to_camera) < 0.0
    normals[flip] *= -1.0
    return normals


def _neighbour_sums(queries: np.ndarray, sources: np.ndarray, values: np.ndarray, radius: float) -> np.ndarray:
    """For each query, the sum of ``values`` over the sources within ``radius`` (a sparse product)."""
    import scipy.sparse  # here, not at the top: importing scipy costs 0.2 s
    from scipy.spatial import cKDTree

    pairs = cKDTree(queries).sparse_distance_matrix(cKDTree(sources), radius, output_type="ndarray")
    links = scipy.sparse.coo_array((np.ones(len(pairs)), (pairs["i"], pairs["j"])), shape=(len(queries), len(sources)))
    return links @ values


def seen_free(cloud: PointCloud, queries: np.ndarray, bin_angle: float, margin: float) -> np.ndarray:
    """Whether each query point lies in space some camera saw to be empty.

    Each camera's points become a depth map: a pinhole (gnomonic) projection around the camera's
    mean viewing direction, binned every ``bin_angle`` radians, holding the nearest range per bin. A
    query is seen free by that camera if its bin holds a surface more than ``margin`` farther away
    than the query: the camera looked through it. A query behind a surface, in an empty bin or
    outside the camera's view is not known to be free (GPD calls that space the shadow).

    Args:
        cloud: the cloud with its viewpoints and view indices.
        queries: (Q, 3) points in the cloud's frame.
        bin_angle: angular bin size, radians (> 0).
        margin: depth tolerance, metres.

    Returns:
        (Q,) True where at least one camera saw the point free.
    """
    queries = np.asarray(queries, dtype=float).reshape(-1, 3)
    free = np.zeros(len(queries), dtype=bool)
    for view in np.unique(cloud.view_index):
        origin = cloud.viewpoints[view]
        rays = cloud.points[cloud.view_index == view] - origin
        ranges = np.linalg.norm(rays, axis=1)
        seen = ranges > 0
        rays, ranges = rays[seen], ranges[seen]
        if not len(rays):
            continue
        forward = (rays / ranges[:, None]).mean(axis=0)
        forward /= np.linalg.norm(forward)
        # Any two axes perpendicular to the mean view direction make the image plane.
        side = np.cross(forward, [1.0, 0.0, 0.0] if abs(forward[0]) < 0.9 else [0.0, 1.0, 0.0])
        side /= np.linalg.norm(side)
        basis = np.stack([side, np.cross(forward, side), forward])
        map_keys, map_ranges = _depth_map(rays @ basis.T, ranges, bin_angle)
        if not len(map_keys):
            continue
        query_rays = queries - origin
        query_keys, ahead = _pixel_keys(query_rays @ basis.T, bin_angle)
        slot = np.clip(np.searchsorted(map_keys, query_keys), 0, len(map_keys) - 1)
        known = ahead & (map_keys[slot] == query_keys)
        beyond = map_ranges[slot] > np.linalg.norm(query_rays, axis=1) + margin
        free |= known & beyond
    return free


# Rays more than ~84 degrees off the view direction fall outside any depth camera's field of view.
_MIN_FORWARD = 0.1
_KEY_SPAN = 1 << 20


def _pixel_keys(camera_rays: np.ndarray, bin_angle: float) -> tuple[np.ndarray, np.ndarray]:
    """Image-bin keys of rays in camera coordinates (z forward) and whether each ray is in front."""
    ahead = camera_rays[:, 2] > _MIN_FORWARD * np.linalg.norm(camera_rays, axis=1)
    depth = np.where(ahead, camera_rays[:, 2], 1.0)
    u = np.floor(camera_rays[:, 0] / depth / bin_angle).astype(np.int64)
    v = np.floor(camera_rays[:, 1] / depth / bin_angle).astype(np.int64)
    half = _KEY_SPAN // 2
    return (np.clip(u, -half, half - 1) + half) * _KEY_SPAN + np.clip(v, -half, half - 1) + half, ahead


def _depth_map(camera_rays: np.ndarray, ranges: np.ndarray, bin_angle: float) -> tuple[np.ndarray, np.ndarray]:
    """Sorted bin keys and the nearest range in each bin."""
    keys, ahead = _pixel_keys(camera_rays, bin_angle)
    keys, ranges = keys[ahead], ranges[ahead]
    order = np.lexsort((ranges, keys))
    keys, ranges = keys[order], ranges[order]
    first = np.ones(len(keys), dtype=bool)
    first[1:] = keys[1:] != keys[:-1]
    return keys[first], ranges[first]
