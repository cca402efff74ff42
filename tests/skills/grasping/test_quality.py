import dataclasses
import math

import numpy as np
import pytest
import trimesh

from autotrans.config import Config, GripperConfig, QualityConfig
from autotrans.interfaces import Grasp
from autotrans.skills.grasping.quality import GraspQuality, MeshScene, average_precision, evaluate_grasps

GRIPPER = GripperConfig()
# approach +x (into the object from -x), closing +y, hand axis +z
LEVEL = np.eye(3)


def _box(extents=(0.04, 0.04, 0.1), centre=(0.0, 0.0, 0.05)) -> trimesh.Trimesh:
    mesh = trimesh.creation.box(extents)
    mesh.apply_translation(centre)
    return mesh


def _cylinder(radius=0.03, height=0.12) -> trimesh.Trimesh:
    mesh = trimesh.creation.cylinder(radius, height, sections=128)
    mesh.apply_translation((0.0, 0.0, height / 2.0))
    return mesh


def _tilted(degrees: float) -> np.ndarray:
    """Approach +x; closing turned by ``degrees`` out of the horizontal about the approach."""
    t = math.radians(degrees)
    approach = np.array([1.0, 0.0, 0.0])
    closing = np.array([0.0, math.cos(t), math.sin(t)])
    return np.column_stack([approach, closing, np.cross(approach, closing)])


def _grasp(position, rotation=LEVEL, width=0.04) -> Grasp:
    return Grasp(position=np.asarray(position, dtype=float), rotation=rotation, width=width)


def test_centred_grasp_across_a_box_needs_the_least_friction():
    (quality,) = evaluate_grasps([_grasp([-0.047, 0.0, 0.05])], [_box()], GRIPPER)
    assert quality.mu_min == 0.2
    assert not quality.colliding and not quality.empty and not quality.too_wide
    np.testing.assert_allclose(np.abs(quality.contacts[:, 1]), [0.02, 0.02], atol=1e-9)
    np.testing.assert_allclose(quality.normals, [[0, -1, 0], [0, 1, 0]], atol=1e-9)
    assert quality.friction_needed == pytest.approx(0.0, abs=1e-9)


def test_diametral_grasp_across_a_cylinder_needs_the_least_friction():
    (quality,) = evaluate_grasps([_grasp([-0.0375, 0.0, 0.06])], [_cylinder()], GRIPPER)
    assert quality.mu_min == 0.2
    assert quality.friction_needed < 0.05  # facet normals only


def test_grasp_tilted_by_20_degrees_across_a_cylinder_needs_tan_20():
    (quality,) = evaluate_grasps([_grasp([-0.0375, 0.0, 0.06], _tilted(20.0), 0.065)], [_cylinder()], GRIPPER)
    assert not quality.colliding and not quality.empty
    assert quality.friction_needed == pytest.approx(math.tan(math.radians(20.0)), abs=0.03)
    assert quality.mu_min == 0.4


def test_steep_tilt_fails_every_friction():
    (quality,) = evaluate_grasps([_grasp([-0.0375, 0.0, 0.06], _tilted(55.0), 0.05)], [_cylinder(0.012)], GRIPPER)
    assert not quality.colliding and not quality.empty
    assert quality.friction_needed > 1.2
    assert quality.mu_min is None


def test_finger_penetrating_the_box_collides():
    (quality,) = evaluate_grasps([_grasp([-0.047, 0.03, 0.05])], [_box()], GRIPPER)
    assert quality.colliding
    assert quality.mu_min is None


def test_finger_buried_inside_a_large_box_collides():
    big = _box((0.3, 0.3, 0.2), (0.1, 0.0, 0.1))
    (quality,) = evaluate_grasps([_grasp([0.0, 0.0, 0.1])], [big], GRIPPER)
    assert quality.colliding


def test_palm_hitting_the_object_collides():
    (quality,) = evaluate_grasps([_grasp([-0.01, 0.0, 0.05])], [_box()], GRIPPER)
    assert quality.colliding and quality.mu_min is None


def test_floor_collision_and_no_floor():
    low = _grasp([-0.047, 0.0, 0.005])
    (on_floor,) = evaluate_grasps([low], [_box()], GRIPPER, floor_z=0.0)
    (no_floor,) = evaluate_grasps([low], [_box()], GRIPPER, floor_z=None)
    assert on_floor.colliding and on_floor.mu_min is None
    assert not no_floor.colliding and no_floor.mu_min == 0.2


def test_grasp_in_empty_space_is_empty():
    (quality,) = evaluate_grasps([_grasp([1.0, 1.0, 0.5])], [_box()], GRIPPER)
    assert quality.empty and not quality.colliding
    assert quality.mu_min is None and quality.contacts is None


def test_grasp_closing_on_one_side_only_is_empty():
    # the box sits beside the fingers' closing region: rays of both jaws pass it on one side only
    (quality,) = evaluate_grasps([_grasp([-0.047, 0.0, 0.05])], [_box(centre=(0.0, 0.0, 0.2))], GRIPPER)
    assert quality.empty


def test_grasp_wider_than_the_max_width_fails():
    (quality,) = evaluate_grasps([_grasp([-0.047, 0.0, 0.05], width=0.1)], [_box()], GRIPPER)
    assert quality.too_wide and quality.mu_min is None
    assert not quality.colliding and not quality.empty


def test_contacts_farther_apart_than_the_max_width_are_empty():
    # Rays start ray_offset outside the open fingers, so faces just beyond the opening are still found.
    (quality,) = evaluate_grasps([_grasp([-0.047, 0.0, 0.05], width=0.08)], [_box((0.04, 0.086, 0.1))], GRIPPER)
    assert quality.empty and quality.mu_min is None
    assert quality.contacts is not None


def test_batch_keeps_order_and_matches_single_evaluation():
    grasps = [_grasp([-0.047, 0.0, 0.05]), _grasp([1.0, 1.0, 0.5]), _grasp([-0.047, 0.03, 0.05])]
    batch = evaluate_grasps(grasps, [_box()], GRIPPER)
    singles = [evaluate_grasps([g], [_box()], GRIPPER)[0] for g in grasps]
    assert [q.mu_min for q in batch] == [q.mu_min for q in singles] == [0.2, None, None]
    assert [q.empty for q in batch][:2] == [False, True]
    assert [q.colliding for q in batch] == [False, False, True]
    assert evaluate_grasps([], [_box()], GRIPPER) == []


def test_friction_set_comes_from_config():
    config = dataclasses.replace(QualityConfig(), friction_coefficients=(0.5, 1.0))
    (quality,) = evaluate_grasps(
        [_grasp([-0.0375, 0.0, 0.06], _tilted(20.0), 0.065)], [_cylinder()], GRIPPER, config=config
    )
    assert quality.mu_min == 0.5


def _q(mu):
    return GraspQuality(mu_min=mu, colliding=mu is None, empty=False)


def test_average_precision_of_a_hand_made_ranking():
    ranking = [_q(0.2), _q(None), _q(0.6), _q(1.2)]
    result = average_precision(ranking, mus=(0.4, 0.8, 1.2), top_k=4)
    # precision@k for k = 1..4: mu 0.4: 1, 1/2, 1/3, 1/4; mu 0.8: 1, 1/2, 2/3, 2/4; mu 1.2: 1, 1/2, 2/3, 3/4
    by_hand = {
        0.4: (1 + 1 / 2 + 1 / 3 + 1 / 4) / 4,
        0.8: (1 + 1 / 2 + 2 / 3 + 2 / 4) / 4,
        1.2: (1 + 1 / 2 + 2 / 3 + 3 / 4) / 4,
    }
    for mu, value in by_hand.items():
        assert result.ap_by_mu[mu] == pytest.approx(value)
    assert result.ap == pytest.approx(sum(by_hand.values()) / 3)
    assert result.ap04 == pytest.approx(by_hand[0.4])
    assert result.ap08 == pytest.approx(by_hand[0.8])
    np.testing.assert_allclose(result.precision[:, 2], [1, 1 / 2, 2 / 3, 3 / 4])


def test_average_precision_counts_missing_grasps_as_negatives():
    result = average_precision([_q(0.2), _q(0.2)], mus=(0.2,), top_k=4)
    assert result.ap == pytest.approx((1 + 1 + 2 / 3 + 2 / 4) / 4)
    assert average_precision([], mus=(0.2,), top_k=3).ap == 0.0


def test_average_precision_defaults_follow_graspnet():
    result = average_precision([_q(0.2)] * 60)
    assert result.top_k == 50 and result.mus == (0.2, 0.4, 0.6, 0.8, 1.0, 1.2)
    assert result.ap == pytest.approx(1.0)
    with pytest.raises(ValueError):
        average_precision([_q(0.2)], top_k=0)


def test_quality_section_is_in_the_config():
    assert Config().quality == QualityConfig()
    assert Config().quality.friction_coefficients == (0.2, 0.4, 0.6, 0.8, 1.0, 1.2)


def _sphere(radius=0.03, centre=(0.0, 0.0, 0.1)) -> trimesh.Trimesh:
    mesh = trimesh.creation.icosphere(subdivisions=4, radius=radius)
    mesh.apply_translation(centre)
    return mesh


def test_grasps_through_a_sphere_centre_need_little_friction_in_any_orientation():
    rng = np.random.default_rng(7)
    grasps = []
    for _ in range(10):
        rotation, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        rotation[:, 2] = np.cross(rotation[:, 0], rotation[:, 1])
        grasps.append(_grasp(np.array([0.0, 0.0, 0.1]) - 0.0375 * rotation[:, 0], rotation, 0.06))
    qualities = evaluate_grasps(grasps, [_sphere()], GRIPPER, floor_z=None)
    assert [q.mu_min for q in qualities] == [0.2] * 10


def test_off_centre_chord_of_a_sphere_needs_tan_30_degrees():
    # the centre line passes 15 mm from the centre of a 30 mm sphere, so the normals lean asin(1/2) = 30 degrees
    position = np.array([-0.0375, 0.0, 0.1 - 0.015])
    (quality,) = evaluate_grasps([_grasp(position, LEVEL, 0.05)], [_sphere()], GRIPPER)
    assert quality.friction_needed == pytest.approx(math.tan(math.radians(30.0)), abs=0.03)
    assert quality.mu_min == 0.6


def test_a_prepared_scene_gives_the_same_result():
    grasps = [_grasp([-0.047, 0.0, 0.05]), _grasp([-0.047, 0.03, 0.05])]
    scene = MeshScene([_box()])
    first = evaluate_grasps(grasps, scene, GRIPPER)
    again = evaluate_grasps(grasps, scene, GRIPPER)
    fresh = evaluate_grasps(grasps, [_box()], GRIPPER)
    assert [q.mu_min for q in first] == [q.mu_min for q in again] == [q.mu_min for q in fresh] == [0.2, None]
    assert [q.colliding for q in first] == [False, True]


def test_no_meshes_means_every_grasp_is_empty():
    (quality,) = evaluate_grasps([_grasp([-0.047, 0.0, 0.05])], [], GRIPPER)
    assert quality.empty and not quality.colliding
