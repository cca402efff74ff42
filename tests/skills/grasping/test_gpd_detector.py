import dataclasses
from pathlib import Path

import numpy as np
import pytest

from autotrans.config import Config, NormalScalesConfig
from autotrans.errors import InputError
from autotrans.interfaces import PointCloud
from autotrans.skills.grasping.detector import STAGES, _LazyNormals, detect_grasps
from autotrans.skills.grasping.scoring import PART_NAMES
from autotrans.skills.perception.cloud_io import read_cloud
from autotrans.skills.perception.pointcloud import merge, transform
from autotrans.skills.perception.synthetic import BOX, CYLINDER, floor_scene, grasp_on_shapes, render

CONFIG = Config()


def shared_data(start: Path, levels: int) -> Path:
    """The project's shared data folder, found beside the repository clone."""
    return start.resolve().parents[levels] / ".." / "shared" / "data"


def detect(cloud, seed=0, config=CONFIG.grasping):
    return detect_grasps(cloud, config, CONFIG.gripper, np.random.default_rng(seed))


def on_objects(grasps, shapes=(BOX, CYLINDER)) -> np.ndarray:
    return grasp_on_shapes(grasps, shapes, CONFIG.gripper.hand_depth)


@pytest.fixture(scope="module")
def floor():
    return floor_scene(rng=np.random.default_rng(5))


@pytest.fixture(scope="module")
def floor_result(floor):
    return detect(floor)


def test_objects_on_a_floor_give_many_candidates_and_the_best_lie_on_the_objects(floor_result):
    assert floor_result.candidates_total >= 150
    grasps = floor_result.grasps
    assert len(grasps) == CONFIG.grasping.top_k
    on = on_objects(grasps)
    assert on[:10].all()
    assert on.sum() >= 40


def test_grasps_are_ranked_well_formed_and_explained(floor_result, floor):
    scores = [g.score for g in floor_result.grasps]
    assert scores == sorted(scores, reverse=True)
    for g in floor_result.grasps:
        assert 0.0 <= g.score <= 1.0 and g.frame == floor.frame
        assert np.allclose(g.rotation.T @ g.rotation, np.eye(3), atol=1e-9)
        assert np.isclose(np.linalg.det(g.rotation), 1.0)
        assert CONFIG.grasping.min_width <= g.width <= CONFIG.gripper.max_width
        assert set(PART_NAMES) | {"label"} <= set(g.parts)
    assert set(floor_result.timings) == set(STAGES) | {"total"}
    counts = floor_result.counts
    assert counts["seeds"] == 500 and counts["hypotheses"] == 4000
    assert counts["valid"] == counts["scored"] + counts["width_out_of_range"]
    assert (
        counts["palm_collision"] + counts["no_free_placement"] + counts["empty_closing_region"] + counts["valid"]
        == counts["hypotheses"]
    )
    assert counts["normals_estimated"] == counts["processed_points"]  # 500 seeds read most of this cloud


def test_fingers_beside_objects_are_seen_free_in_the_whole_view(floor):
    # DetectGrasps hands over the objects alone (the floor removed) and the whole view for free space:
    # without it, every finger going down beside an object looks at no surface and scores visibility 0.
    objects = PointCloud(
        points=floor.points[floor.points[:, 2] > 0.005], frame=floor.frame, viewpoints=floor.viewpoints
    )
    few = dataclasses.replace(CONFIG.grasping, num_seeds=150)
    cut = detect(objects, config=few)
    whole = detect_grasps(objects, few, CONFIG.gripper, np.random.default_rng(0), free_space=floor)
    seen_cut = np.mean([g.parts["visibility"] for g in cut.grasps])
    seen_whole = np.mean([g.parts["visibility"] for g in whole.grasps])
    assert seen_whole > seen_cut + 0.2
    assert whole.grasps[0].score > cut.grasps[0].score
    assert on_objects(whole.grasps[:10]).all()


def lying_handle(rng: np.random.Generator) -> tuple[PointCloud, PointCloud]:
    """The seen upper half of a 30 mm handle lying along x on a floor, from a camera 0.9 m above: (handle, whole)."""
    camera = np.array([0.0, 0.0, 0.9])
    radius = 0.015
    along, around = np.meshgrid(np.arange(-0.3, 0.3, 0.002), np.linspace(0.0, np.pi, 60))
    handle = np.column_stack([along.ravel(), radius * np.cos(around.ravel()), radius + radius * np.sin(around.ravel())])
    handle += rng.normal(0.0, 0.0005, handle.shape)
    fx, fy = np.meshgrid(np.arange(-0.35, 0.35, 0.004), np.arange(-0.2, 0.2, 0.004))
    floor_points = np.column_stack([fx.ravel(), fy.ravel(), np.zeros(fx.size)])
    floor_points = floor_points[np.abs(floor_points[:, 1]) > radius]
    return PointCloud(points=handle, viewpoints=camera), PointCloud(
        points=np.vstack([handle, floor_points]), viewpoints=camera
    )


def test_fine_normals_on_a_thin_handle_give_its_sides_to_the_jaws():
    handle, whole = lying_handle(np.random.default_rng(0))
    few = dataclasses.replace(CONFIG.grasping, num_seeds=150)
    results = [
        detect_grasps(handle, few, CONFIG.gripper, np.random.default_rng(1), free_space=whole, normal_scales=scales)
        for scales in (None, NormalScalesConfig())
    ]
    supported = [
        sum(max(g.parts["viable_left"], g.parts["viable_right"]) >= 1 for g in result.grasps) for result in results
    ]
    antipodal = [np.mean([g.parts["antipodal"] for g in result.grasps]) for result in results]
    # GPD's 3 cm normals lean toward the camera over the whole 15 mm radius; the fine ones face the jaws.
    assert supported[1] > supported[0] + 10 and antipodal[1] > antipodal[0] + 0.2


def test_fine_normals_leave_a_flat_face_to_gpds_scale():
    rng = np.random.default_rng(3)
    gx, gy = np.meshgrid(np.arange(-0.1, 0.1, 0.003), np.arange(-0.1, 0.1, 0.003))
    flat = np.column_stack([gx.ravel(), gy.ravel(), rng.normal(0.0, 0.001, gx.size)])
    cloud = PointCloud(points=flat, viewpoints=np.array([0.0, 0.0, 0.9]))
    rows = np.arange(len(flat))
    gpd = _LazyNormals(cloud, CONFIG.grasping).at(rows)
    two_scales = _LazyNormals(cloud, CONFIG.grasping, NormalScalesConfig()).at(rows)
    assert np.array_equal(gpd, two_scales)
    only_gpd = _LazyNormals(cloud, CONFIG.grasping, NormalScalesConfig(fine_radius=0.0)).at(rows)
    assert np.array_equal(gpd, only_gpd)


def test_few_seeds_estimate_normals_only_where_they_are_read(floor):
    result = detect(floor, config=dataclasses.replace(CONFIG.grasping, num_seeds=40))
    assert 0 < result.counts["normals_estimated"] < 0.4 * result.counts["processed_points"]
    assert result.grasps and all(np.isfinite(list(g.parts.values())).all() for g in result.grasps)


def test_same_seed_same_grasps_other_seed_other_grasps(floor, floor_result):
    again = detect(floor, seed=0)
    assert [g.score for g in again.grasps] == [g.score for g in floor_result.grasps]
    assert np.array_equal(
        np.array([g.position for g in again.grasps]), np.array([g.position for g in floor_result.grasps])
    )
    other = detect(floor, seed=1)
    assert [g.score for g in other.grasps] != [g.score for g in floor_result.grasps]


def test_detection_works_in_any_frame(floor):
    # The same scene expressed in a tilted, shifted frame (as a camera frame would be).
    angle = 0.9
    T = np.eye(4)
    T[:3, :3] = [[1, 0, 0], [0, np.cos(angle), -np.sin(angle)], [0, np.sin(angle), np.cos(angle)]]
    T[:3, 3] = [0.3, -1.0, 2.0]
    moved = transform(floor, T, "camera")
    result = detect(moved)
    assert all(g.frame == "camera" for g in result.grasps)
    inverse = np.linalg.inv(T)
    back = [
        dataclasses.replace(
            g, position=inverse[:3, :3] @ g.position + inverse[:3, 3], rotation=inverse[:3, :3] @ g.rotation
        )
        for g in result.grasps
    ]
    on = on_objects(back)
    assert on[:10].all() and on.sum() >= 40


def test_wrong_viewpoint_is_worse_than_the_right_one(floor, floor_result):
    # A camera under the floor turns every normal inward: the antipodal part collapses.
    wrong = PointCloud(points=floor.points, frame=floor.frame, viewpoints=[[0.6, 0.05, -1.0]])
    right_parts = np.mean([g.parts["antipodal"] for g in floor_result.grasps[:10]])
    wrong_grasps = detect(wrong).grasps[:10]
    wrong_parts = np.mean([g.parts["antipodal"] for g in wrong_grasps]) if wrong_grasps else 0.0
    assert wrong_parts < right_parts


def test_two_merged_views_give_fully_antipodal_grasps(floor_result):
    # The paper's floor pick: two fixed cameras at the front sides, clouds merged in the base frame.
    views = [
        render(
            (0.0, side, 0.9),
            (0.6, 0.05, 0.0),
            [BOX, CYLINDER],
            200,
            150,
            fov_deg=25.0,
            noise=0.0005,
            rng=np.random.default_rng(i),
        )
        for i, side in enumerate((0.4, -0.4))
    ]
    result = detect(merge(views))
    assert result.counts["full_antipodal"] > 0 and floor_result.counts["full_antipodal"] == 0
    top = result.grasps[:10]
    assert on_objects(top).all()
    assert np.mean([g.parts["support"] for g in top]) > 0.5
    assert np.mean([g.parts["support"] for g in floor_result.grasps[:10]]) < 0.5


def test_empty_and_tiny_clouds():
    empty = detect(PointCloud(points=np.zeros((0, 3))))
    assert empty.grasps == [] and empty.candidates_total == 0 and empty.counts["seeds"] == 0
    tiny = detect(PointCloud(points=[[0, 0, 0], [0.01, 0, 0], [0, 0.01, 0]], viewpoints=[[0, 0, 1]]))
    assert tiny.counts["seeds"] == 3 and tiny.counts["processed_points"] == 3


def test_workspace_crop_removes_grasps_outside(floor):
    config = dataclasses.replace(CONFIG.grasping, workspace_min=(0.4, 0.07, -1.0), workspace_max=(0.8, 0.3, 1.0))
    result = detect(floor, config=config)
    assert result.counts["processed_points"] < len(floor)
    assert on_objects(result.grasps[:10], [CYLINDER]).all()  # only the cylinder is left inside the box


def test_a_reach_filter_spends_the_top_k_on_the_grasps_it_keeps(floor, floor_result):
    # Keep only hands on one side of the scene (y > 0.07: the cylinder's side, as the crop above).
    kept_side = []

    def reachable(positions: np.ndarray, rotations: np.ndarray) -> np.ndarray:
        assert positions.shape[1:] == (3,) and rotations.shape[1:] == (3, 3)
        kept_side.append(len(positions))
        return positions[:, 1] > 0.07

    result = detect_grasps(floor, CONFIG.grasping, CONFIG.gripper, np.random.default_rng(0), reachable=reachable)
    assert kept_side and result.counts["out_of_reach"] > 0
    assert all(g.position[1] > 0.07 for g in result.grasps)
    # The K best among those kept, more of them than the unfiltered detection has on that side.
    on_side = sum(g.position[1] > 0.07 for g in floor_result.grasps)
    assert len(result.grasps) > on_side
    assert floor_result.counts["out_of_reach"] == 0


# --------------------------------------------------------------------------------------------------
# Real data: GPD's tutorial scene (a mug on a table, one view, camera at the origin)
# --------------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def table_mug():
    path = shared_data(Path(__file__), 3) / "table_mug.pcd"
    if not path.exists():
        pytest.skip(f"../shared/data not present: {path}")
    return read_cloud(path)


def fit_table(points: np.ndarray, rng: np.random.Generator) -> tuple[np.ndarray, float]:
    """RANSAC plane, signed so the camera (origin) is on its positive side."""
    best, best_count = (np.zeros(3), 0.0), -1
    for _ in range(200):
        a, b, c = points[rng.choice(len(points), 3, replace=False)]
        normal = np.cross(b - a, c - a)
        if np.linalg.norm(normal) < 1e-12:
            continue
        normal /= np.linalg.norm(normal)
        offset = -normal @ a
        count = np.count_nonzero(np.abs(points @ normal + offset) < 0.005)
        if count > best_count:
            best, best_count = (normal, offset), count
    normal, offset = best
    return (normal, offset) if offset > 0 else (-normal, -offset)


def test_table_mug_gives_hundreds_of_candidates_mostly_on_the_mug(table_mug):
    assert len(table_mug) == 104_444
    normal, offset = fit_table(table_mug.points, np.random.default_rng(0))
    height = table_mug.points @ normal + offset
    mug = table_mug.points[height > 0.01]
    assert 5_000 < len(mug) < 30_000  # the mug stands out of the table
    lo, hi = np.percentile(mug, 1, axis=0) - 0.02, np.percentile(mug, 99, axis=0) + 0.02

    result = detect(table_mug)
    assert result.candidates_total >= 300
    centres = np.array([g.position + 0.5 * CONFIG.gripper.hand_depth * g.approach for g in result.grasps])
    on_mug = np.all((centres > lo) & (centres < hi), axis=1) & (centres @ normal + offset > 0.005)
    assert len(result.grasps) == 50
    # The best ten all on the mug, and at least half of all; the tail's share moves with small score changes.
    assert on_mug[:10].all() and on_mug.sum() >= 25
    assert on_mug[:5].all()


def test_inconsistent_configuration_is_refused_in_one_go():
    config = dataclasses.replace(
        CONFIG.grasping, init_bite=0.07, workspace_min=(1.0, 0.0, 0.0), workspace_max=(0.0, 1.0, 1.0)
    )
    with pytest.raises(InputError) as error:
        detect(PointCloud(points=np.zeros((3, 3))), config=config)
    assert len(error.value.problems) == 2
    assert "grasping.init_bite" in error.value.problems[0] and "workspace" in error.value.problems[1]
