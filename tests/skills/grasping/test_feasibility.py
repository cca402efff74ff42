import dataclasses

import numpy as np
import pytest

from autotrans.config import Config
from autotrans.interfaces import Grasp
from autotrans.skills.grasping.feasibility import feasible_grasps, grasp_flange_poses
from autotrans.skills.grasping.rank import RankConstants
from autotrans.skills.manipulation import kinematics as kin
from autotrans.skills.manipulation.collision import CollisionScene

CONFIG = Config()
RANK = RankConstants.from_config(CONFIG)


def floor_and_can(rng: np.random.Generator, center=(1.1, 0.0), height=0.1, radius=0.03) -> np.ndarray:
    floor = np.column_stack(
        [rng.uniform(0.8, 1.6, 20000), rng.uniform(-0.5, 0.5, 20000), rng.normal(0.0, 0.001, 20000)]
    )
    angle = rng.uniform(0, 2 * np.pi, 2000)
    z = rng.uniform(0, height, 2000)
    can = np.column_stack([center[0] + radius * np.cos(angle), center[1] + radius * np.sin(angle), z])
    return np.concatenate([floor, can])


def grasp_at(position, approach=(0.0, 0.0, -1.0), closing=(0.0, 1.0, 0.0), width=0.06) -> Grasp:
    a = np.asarray(approach, dtype=float)
    a /= np.linalg.norm(a)
    c = np.asarray(closing, dtype=float)
    c -= a * (c @ a)
    c /= np.linalg.norm(c)
    return Grasp(
        position=np.asarray(position, dtype=float), rotation=np.column_stack([a, c, np.cross(a, c)]), width=width
    )


@pytest.fixture(scope="module")
def scene() -> CollisionScene:
    return CollisionScene.from_config(CONFIG, cloud=floor_and_can(np.random.default_rng(0)))


def test_a_top_grasp_on_a_can_is_feasible(scene):
    grasp = grasp_at((1.1, 0.0, 0.11))
    [record] = feasible_grasps([grasp], scene, 0.0, RANK)
    assert record.grasp is grasp
    mount = kin.base_to_arm(CONFIG.arm)
    flange, pregrasp = grasp_flange_poses([grasp], scene)
    np.testing.assert_allclose(mount @ kin.forward(record.q_grasp), flange[0], atol=1e-9)
    np.testing.assert_allclose(mount @ kin.forward(record.q_pregrasp), pregrasp[0], atol=1e-9)
    np.testing.assert_allclose(pregrasp[0][:3, 3] - flange[0][:3, 3], [0, 0, CONFIG.feasibility.pregrasp_distance])
    opening = grasp.width + CONFIG.feasibility.width_margin
    assert not scene.in_collision(record.q_grasp, opening)
    assert not scene.in_collision(record.q_pregrasp, opening)
    # Same branch: same shoulder root, wrist sign and elbow sign; and no full turn on the way in.
    assert np.sign(np.sin(record.q_grasp[4])) == np.sign(np.sin(record.q_pregrasp[4]))
    assert np.sign(record.q_grasp[2]) == np.sign(record.q_pregrasp[2])
    assert np.abs(record.q_grasp - record.q_pregrasp).max() < 1.0
    assert (record.w, record.v) == (pytest.approx(1.0), pytest.approx(0.25))
    assert record.h == pytest.approx(0.125 * 0.11)
    assert record.rank == pytest.approx(record.w * record.h * record.v)


def test_kept_branch_is_the_feasible_one_closest_to_the_reference(scene):
    grasp = grasp_at((1.1, 0.0, 0.11))
    flange, pregrasp = grasp_flange_poses([grasp], scene)
    to_arm = np.linalg.inv(kin.base_to_arm(CONFIG.arm))
    for reference in (np.array(CONFIG.arm.home), np.array([0.5, -1.0, 1.0, -1.5, -1.5, 3.0])):
        [record] = feasible_grasps([grasp], scene, 0.0, RANK, q_reference=reference)
        pre = kin.inverse(to_arm @ pregrasp[0], CONFIG.arm, q_ref=reference)
        free = [q for q in pre if not scene.in_collision(q, 0.07)]
        best = min(np.linalg.norm(q - reference) for q in free)
        assert np.linalg.norm(record.q_pregrasp - reference) <= best + 1e-9


def test_unreachable_and_colliding_grasps_are_pruned(scene):
    far = grasp_at((3.0, 0.0, 0.11))
    into_can = grasp_at((1.1, 0.0, 0.03))  # palm inside the can
    into_floor = grasp_at((1.3, 0.2, -0.02))
    good = grasp_at((1.1, 0.0, 0.11))
    records = feasible_grasps([far, into_can, into_floor, good], scene, 0.0, RANK)
    assert [r.grasp for r in records] == [good]


def test_obstacle_over_the_approach_prunes_the_grasp():
    rng = np.random.default_rng(1)
    cloud = floor_and_can(rng)
    grasp = grasp_at((1.1, 0.0, 0.11))
    scene = CollisionScene.from_config(CONFIG, cloud=cloud)
    assert len(feasible_grasps([grasp], scene, 0.0, RANK)) == 1
    # A shelf where the pre-grasp's palm would be.
    pregrasp_palm = np.array([1.1, 0.0, 0.11 + CONFIG.feasibility.pregrasp_distance + 0.05])
    scene.set_bin((pregrasp_palm, (0.3, 0.3, 0.02)))
    assert feasible_grasps([grasp], scene, 0.0, RANK) == []


def test_results_are_sorted_by_rank(scene):
    tilted = grasp_at((1.1, 0.0, 0.11), approach=(0.4, 0.0, -1.0))
    vertical = grasp_at((1.1, 0.0, 0.11))
    narrow = grasp_at((1.1, 0.0, 0.11), width=0.007)
    records = feasible_grasps([narrow, tilted, vertical], scene, 0.0, RANK)
    assert [r.grasp for r in records] == [vertical, tilted, narrow]
    assert all(a.rank >= b.rank for a, b in zip(records, records[1:], strict=False))


def test_wider_margin_can_make_a_grasp_collide(scene):
    grasp = grasp_at((1.1, 0.0, 0.11), width=0.04)
    wall = np.array([1.1, 0.035 + CONFIG.gripper.finger_width / 2, 0.08])
    narrow_scene = CollisionScene.from_config(
        CONFIG, cloud=floor_and_can(np.random.default_rng(0)), bin_box=(wall, (0.05, 0.004, 0.02))
    )
    assert len(feasible_grasps([grasp], narrow_scene, 0.0, RANK)) == 1  # opens to 5 cm
    wide = dataclasses.replace(CONFIG, feasibility=dataclasses.replace(CONFIG.feasibility, width_margin=0.03))
    wide_scene = CollisionScene.from_config(
        wide, cloud=floor_and_can(np.random.default_rng(0)), bin_box=(wall, (0.05, 0.004, 0.02))
    )
    assert feasible_grasps([grasp], wide_scene, 0.0, RANK) == []


def test_grasps_must_be_in_the_base_frame(scene):
    grasp = dataclasses.replace(grasp_at((1.1, 0.0, 0.11)), frame="camera")
    with pytest.raises(ValueError):
        feasible_grasps([grasp], scene, 0.0, RANK)
    assert feasible_grasps([], scene, 0.0, RANK) == []
