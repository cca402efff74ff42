import numpy as np
import pytest

from autotrans.interfaces import PointCloud
from autotrans.skills.perception import pointcloud as pc


def grid_plane(n: int = 40, spacing: float = 0.003, z: float = 0.0) -> np.ndarray:
    u, v = np.meshgrid(np.arange(n) * spacing, np.arange(n) * spacing)
    return np.column_stack([u.ravel(), v.ravel(), np.full(u.size, z)])


def brute_force_normals(points: np.ndarray, viewpoint: np.ndarray, radius: float) -> np.ndarray:
    out = np.zeros_like(points)
    for i, p in enumerate(points):
        nb = points[np.linalg.norm(points - p, axis=1) <= radius]
        cov = np.cov(nb.T, bias=True)
        n = np.linalg.eigh(cov)[1][:, 0]
        out[i] = n if n @ (viewpoint - p) >= 0 else -n
    return out


def test_crop_box_keeps_inside_points_with_their_fields():
    points = np.array([[0, 0, 0], [1, 1, 1], [0.5, 0.5, 0.5], [2, 0, 0]], float)
    cloud = PointCloud(
        points=points, viewpoints=[[0, 0, 5], [5, 0, 0]], view_index=[0, 1, 1, 0], normals=np.eye(3)[[0, 1, 2, 0]]
    )
    out = pc.crop_box(cloud, (0, 0, 0), (1, 1, 1))
    assert np.array_equal(out.points, points[:3])
    assert out.view_index.tolist() == [0, 1, 1]
    assert np.array_equal(out.normals, np.eye(3)[[0, 1, 2]])
    assert out.viewpoints.shape == (2, 3)


def test_remove_non_finite():
    cloud = PointCloud(points=[[0, 0, 0], [np.nan, 0, 0], [1, np.inf, 0], [1, 1, 1]])
    assert len(pc.remove_non_finite(cloud)) == 2


def test_voxel_downsample_one_point_per_cell_keeps_view_index():
    rng = np.random.default_rng(3)
    points = rng.uniform(0, 0.03, (2000, 3))
    views = rng.integers(0, 2, 2000)
    cloud = PointCloud(points=points, viewpoints=[[0, 0, 1], [0, 0, -1]], view_index=views)
    out = pc.voxel_downsample(cloud, 0.01)
    cells = np.floor(out.points / 0.01).astype(int)
    assert len(np.unique(cells, axis=0)) == len(out) == 27
    # Every kept point is a real input point, with its own view index.
    rows = [int(np.flatnonzero(np.all(points == p, axis=1))[0]) for p in out.points]
    assert np.array_equal(out.view_index, views[rows])
    # The kept point is the one nearest its cell centre.
    first = cells[0]
    in_cell = np.all(np.floor(points / 0.01).astype(int) == first, axis=1)
    centre = (first + 0.5) * 0.01
    best = points[in_cell][np.argmin(np.linalg.norm(points[in_cell] - centre, axis=1))]
    assert np.allclose(out.points[0], best)


def test_voxel_downsample_rejects_bad_size():
    with pytest.raises(ValueError):
        pc.voxel_downsample(PointCloud(points=np.zeros((3, 3))), 0.0)


def test_transform_moves_points_viewpoints_and_rotates_normals():
    angle = 0.7
    T = np.eye(4)
    T[:3, :3] = [[np.cos(angle), -np.sin(angle), 0], [np.sin(angle), np.cos(angle), 0], [0, 0, 1]]
    T[:3, 3] = [1.0, 2.0, 3.0]
    cloud = PointCloud(points=[[1, 0, 0]], viewpoints=[[0, 0, 1]], normals=[[1, 0, 0]], frame="camera")
    out = pc.transform(cloud, T, "base")
    assert out.frame == "base"
    assert np.allclose(out.points[0], [1 + np.cos(angle), 2 + np.sin(angle), 3])
    assert np.allclose(out.viewpoints[0], [1, 2, 4])
    assert np.allclose(out.normals[0], [np.cos(angle), np.sin(angle), 0])
    back = pc.transform(out, np.linalg.inv(T), "camera")
    assert np.allclose(back.points, cloud.points) and np.allclose(back.normals, cloud.normals)


def test_merge_reindexes_viewpoints():
    a = PointCloud(points=np.zeros((2, 3)), viewpoints=[[0, 0, 1]], stamp=1.0)
    b = PointCloud(points=np.ones((3, 3)), viewpoints=[[1, 0, 0], [0, 1, 0]], view_index=[1, 0, 1], stamp=2.0)
    out = pc.merge([a, b])
    assert out.view_index.tolist() == [0, 0, 2, 1, 2]
    assert np.allclose(out.viewpoints, [[0, 0, 1], [1, 0, 0], [0, 1, 0]])
    assert out.normals is None and out.stamp == 2.0
    with pytest.raises(ValueError):
        pc.merge([a, PointCloud(points=np.zeros((1, 3)), frame="camera")])


def test_normals_of_a_plane_point_toward_the_viewpoint_and_flip_with_it():
    points = grid_plane()
    above = pc.estimate_normals(PointCloud(points=points, viewpoints=[[0.05, 0.05, 1.0]]), 0.03)
    assert np.allclose(above.normals, [0, 0, 1], atol=1e-9)
    below = pc.estimate_normals(PointCloud(points=points, viewpoints=[[0.05, 0.05, -1.0]]), 0.03)
    assert np.allclose(below.normals, [0, 0, -1], atol=1e-9)


def test_normals_are_estimated_per_view_and_oriented_to_each_camera():
    points = grid_plane()
    views = np.arange(len(points)) % 2
    cloud = PointCloud(points=points, viewpoints=[[0, 0, 1], [0, 0, -1]], view_index=views)
    normals = pc.estimate_normals(cloud, 0.03).normals
    assert np.allclose(normals[views == 0], [0, 0, 1], atol=1e-9)
    assert np.allclose(normals[views == 1], [0, 0, -1], atol=1e-9)


def test_normals_on_a_sphere_point_outward_toward_an_outside_camera():
    rng = np.random.default_rng(0)
    d = rng.normal(size=(3000, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    d = d[d[:, 2] > 0.3]  # the cap the camera above can see
    cloud = PointCloud(points=0.1 * d, viewpoints=[[0, 0, 2.0]])
    normals = pc.estimate_normals(cloud, 0.03).normals
    assert np.mean(np.einsum("ij,ij->i", normals, d)) > 0.99


def test_normals_match_brute_force_pca():
    rng = np.random.default_rng(1)
    points = rng.uniform(-0.05, 0.05, (400, 3)) * [1, 1, 0.2]
    viewpoint = np.array([0.0, 0.0, 1.0])
    fast = pc.estimate_normals(PointCloud(points=points, viewpoints=viewpoint), 0.02).normals
    slow = brute_force_normals(points, viewpoint, 0.02)
    assert np.allclose(fast, slow, atol=1e-6)


def test_isolated_point_gets_direction_to_camera():
    cloud = PointCloud(points=[[0, 0, 0], [1, 0, 0]], viewpoints=[[0, 0, 2]])
    normals = pc.estimate_normals(cloud, 0.03).normals
    assert np.allclose(normals[0], [0, 0, 1])
    assert np.allclose(normals[1], np.array([-1, 0, 2]) / np.sqrt(5))


def test_seen_free_space_in_front_of_a_wall_but_not_behind_or_outside_it():
    wall = grid_plane(n=100, spacing=0.004, z=1.0) - [0.2, 0.2, 0.0]
    cloud = PointCloud(points=wall, viewpoints=[[0, 0, 0]])
    queries = np.array([[0.0, 0.0, 0.5], [0.0, 0.0, 1.5], [0.0, 0.0, 0.997], [1.0, 0.0, 0.5], [0, 0, -0.5]])
    free = pc.seen_free(cloud, queries, bin_angle=0.005, margin=0.005)
    assert free.tolist() == [True, False, False, False, False]


def test_seen_free_space_by_any_of_several_cameras():
    wall = grid_plane(n=100, spacing=0.004, z=1.0) - [0.2, 0.2, 0.0]
    view0 = PointCloud(points=wall, viewpoints=[[0, 0, 0]])
    view1 = PointCloud(points=wall - [0, 0, 1.0], viewpoints=[[0, 0, 2.0]])  # a wall at z = 0 seen from above
    merged = pc.merge([view0, view1])
    query = np.array([[0.0, 0.0, 0.5]])
    assert pc.seen_free(view0, query, 0.005, 0.005)[0]
    assert not pc.seen_free(view1, np.array([[0.0, 0.0, -0.5]]), 0.005, 0.005)[0]
    both = pc.seen_free(merged, np.array([[0.0, 0.0, 0.5], [0.0, 0.0, 1.5]]), 0.005, 0.005)
    assert both.tolist() == [True, True]  # z = 1.5 lies between camera 1 and its wall at z = 0


def test_grouped_neighbours_approximate_the_exact_normals():
    rng = np.random.default_rng(2)
    d = rng.normal(size=(6000, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    d = d[d[:, 2] > 0.2]
    cloud = PointCloud(points=0.08 * d, viewpoints=[[0, 0, 2.0]])
    exact = pc.estimate_normals(cloud, 0.03).normals
    grouped = pc.estimate_normals(cloud, 0.03, support_voxel=0.01).normals
    angle = np.degrees(np.arccos(np.clip(np.einsum("ij,ij->i", exact, grouped), -1, 1)))
    assert np.median(angle) < 1.0 and np.percentile(angle, 95) < 5.0
    plane = PointCloud(points=grid_plane(), viewpoints=[[0, 0, 1]])
    assert np.allclose(pc.estimate_normals(plane, 0.03, support_voxel=0.01).normals, [0, 0, 1], atol=1e-9)


def test_normals_at_a_subset_equal_the_full_estimate():
    rng = np.random.default_rng(4)
    d = rng.normal(size=(3000, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    views = (d[:, 0] > 0).astype(int)
    cloud = PointCloud(points=0.08 * d, viewpoints=[[-2.0, 0, 0], [2.0, 0, 0]], view_index=views)
    full = pc.estimate_normals(cloud, 0.03).normals
    subset = np.array([5, 17, 17, 400, 2999, 0])
    assert np.allclose(pc.normals_at(cloud, 0.03, subset), full[subset], atol=1e-9)
    grouped = pc.estimate_normals(cloud, 0.03, support_voxel=0.01).normals
    assert np.allclose(pc.normals_at(cloud, 0.03, subset, support_voxel=0.01), grouped[subset], atol=1e-9)
    assert pc.normals_at(cloud, 0.03, np.zeros(0, dtype=int)).shape == (0, 3)
