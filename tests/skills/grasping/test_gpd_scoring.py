import dataclasses
import math

import numpy as np
import pytest
from scipy.spatial import cKDTree
from test_gpd_candidates import FS, GRIPPER, IDENTITY_LOCAL, ONE_ORIENTATION

from autotrans.errors import InputError
from autotrans.interfaces import PointCloud
from autotrans.skills.grasping import candidates as cand
from autotrans.skills.grasping.scoring import (
    LABEL_FULL,
    LABEL_HALF,
    grasp_angle,
    non_maximum_suppression,
    score_candidates,
)

CAMERA = np.array([-1.0, 0.0, 0.0])  # in front of the hand, looking along +x (the approach)


def face(y: float, normal, x=(0.0025, 0.03), z=(-0.01, 0.01), step=0.0025):
    xs, zs = np.arange(x[0], x[1] + 1e-9, step), np.arange(z[0], z[1] + 1e-9, step)
    gx, gz = np.meshgrid(xs, zs)
    points = np.column_stack([gx.ravel(), np.full(gx.size, y), gz.ravel()])
    return points, np.tile(normal, (len(points), 1))


def back_wall():
    ys, zs = np.arange(-0.15, 0.15, 0.004), np.arange(-0.06, 0.06, 0.004)
    gy, gz = np.meshgrid(ys, zs)
    points = np.column_stack([np.full(gy.size, 0.2), gy.ravel(), gz.ravel()])
    return points, np.tile([-1.0, 0.0, 0.0], (len(points), 1))


def scene(*parts):
    """Seed at the origin (normal toward the camera), then the given (points, normals) parts."""
    points = np.vstack([np.zeros((1, 3))] + [p for p, _ in parts])
    normals = np.vstack([[[-1.0, 0.0, 0.0]]] + [n for _, n in parts])
    cloud = PointCloud(points=points, viewpoints=CAMERA, normals=normals)
    found, _ = cand.hand_search(cloud, cKDTree(points), np.array([0]), IDENTITY_LOCAL[None], ONE_ORIENTATION, GRIPPER)
    assert len(found) == 1
    scores, parts_ = score_candidates(found, cloud, ONE_ORIENTATION, GRIPPER)
    return found, scores[0], {k: v[0] for k, v in parts_.items()}


def test_two_sided_slab_seen_from_both_sides_scores_full():
    found, score, parts = scene(face(-0.01, [0, -1, 0]), face(0.01, [0, 1, 0]), back_wall())
    assert parts["antipodal"] == pytest.approx(1.0)
    assert parts["support"] == 1.0 and parts["label"] == LABEL_FULL
    assert parts["bite"] == 1.0 and parts["aperture"] == 1.0 and parts["clearance"] == 1.0
    assert parts["visibility"] == 1.0
    assert score == pytest.approx(1.0)
    assert found.widths[0] == pytest.approx(0.02)


def test_one_sided_view_is_half_antipodal_and_graded():
    front_points = np.column_stack([np.full(9, 0.0025), np.linspace(-0.01, 0.01, 9), np.zeros(9)])
    front_normals = np.tile([-1.0, 0.0, 0.0], (9, 1))
    _, score, parts = scene(face(-0.01, [0, -1, 0]), (front_points, front_normals), back_wall())
    assert parts["label"] == LABEL_HALF and parts["support"] == 0.0
    assert parts["viable_left"] > 6 and parts["viable_right"] == 0
    assert 0.25 < parts["antipodal"] < 0.5  # the left jaw is good, the right sees only the front face
    assert 0.0 < score < 1.0


def test_fingers_in_unseen_space_lower_the_score():
    sides = (face(-0.01, [0, -1, 0]), face(0.01, [0, 1, 0]))
    _, seen, _ = scene(*sides, back_wall())
    _, unseen, parts = scene(*sides)  # nothing behind the fingers: the camera never saw that space
    assert parts["visibility"] == 0.0 and unseen == 0.0 < seen


def test_fingers_are_seen_free_in_the_whole_view_the_object_was_cut_from():
    # The object alone (its support removed, as DetectGrasps hands it over): nothing lies behind the fingers.
    sides = (face(-0.01, [0, -1, 0]), face(0.01, [0, 1, 0]))
    found, cut, parts = scene(*sides)
    assert parts["visibility"] == 0.0 and cut == 0.0
    wall_points, _ = back_wall()
    whole = PointCloud(points=np.vstack([found.closing_points, wall_points]), viewpoints=CAMERA)
    object_only = PointCloud(points=np.vstack([np.zeros((1, 3)), sides[0][0], sides[1][0]]), viewpoints=CAMERA)
    scores, seen = score_candidates(found, object_only, ONE_ORIENTATION, GRIPPER, free_space=whole)
    assert seen["visibility"][0] == 1.0 and scores[0] > 0.0


def test_aperture_margin_and_clearance_near_the_limit():
    ys = np.linspace(-0.0415, 0.0415, 25)
    points = np.column_stack([np.full(25, 0.01), ys, np.zeros(25)])
    normals = np.tile([-1.0, 0.0, 0.0], (25, 1))
    found, _, parts = scene((points, normals), back_wall())
    assert found.placement[0] == 4 and found.widths[0] == pytest.approx(0.083)
    assert parts["aperture"] == pytest.approx((0.085 - 0.083) / 0.005)
    gap = min(FS[4] - 0.0415, 0.0415 - (FS[4] - 0.085))
    assert parts["clearance"] == pytest.approx(gap / 0.005)


def test_bite_saturates_at_the_pad_length():
    short = face(-0.01, [0, -1, 0], x=(0.05, 0.055)), face(0.01, [0, 1, 0], x=(0.05, 0.055))
    found, _, parts = scene(*short, back_wall())
    assert parts["bite"] == pytest.approx((found.top[0] - 0.05) / GRIPPER.pad_size[2])
    assert parts["bite"] < 1.0


def test_all_zero_weights_are_refused():
    config = dataclasses.replace(
        ONE_ORIENTATION,
        weight_antipodal=0.0,
        weight_support=0.0,
        weight_bite=0.0,
        weight_clearance=0.0,
        weight_aperture=0.0,
    )
    with pytest.raises(InputError):
        score_candidates(cand._empty_set("base"), PointCloud(points=np.zeros((0, 3))), config, GRIPPER)


def rot_x(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def test_grasp_angle_treats_a_half_turn_about_the_approach_as_the_same_grasp():
    others = np.stack([np.eye(3), rot_x(math.radians(30)), rot_x(math.pi), rot_x(math.radians(170))])
    assert np.allclose(np.degrees(grasp_angle(np.eye(3), others)), [0, 30, 0, 10], atol=1e-6)


def test_nms_drops_near_duplicates_of_a_better_grasp():
    positions = np.array([[0, 0, 0], [0.005, 0, 0], [0.005, 0, 0], [0.03, 0, 0], [0, 0, 0]], float)
    rotations = np.stack([np.eye(3), rot_x(math.radians(10)), rot_x(math.radians(40)), np.eye(3), rot_x(math.pi)])
    scores = np.array([0.9, 0.8, 0.7, 0.6, 0.95])
    kept = non_maximum_suppression(positions, rotations, scores, 0.02, math.radians(20), 50)
    # 4 is best; 0 is its half-turn twin and 1 is 10 degrees off: both dropped; 2 (40 deg) and 3 (3 cm) stay.
    assert kept.tolist() == [4, 2, 3]
    assert non_maximum_suppression(positions, rotations, scores, 0.02, math.radians(20), 2).tolist() == [4, 2]
    assert non_maximum_suppression(positions, rotations, scores, 0.0, 0.0, 50).tolist() == [4, 0, 1, 2, 3]


def lying_cylinder_front(radius: float = 0.03, step_deg: float = 3.0):
    """The camera's half of a cylinder lying across the closing direction, its front at the seed."""
    theta = np.radians(np.arange(-90.0, 90.0 + 1e-9, step_deg))
    zs = np.arange(-0.01, 0.01 + 1e-9, 0.0025)
    gt, gz = np.meshgrid(theta, zs)
    gt, gz = gt.ravel(), gz.ravel()
    points = np.column_stack([radius - radius * np.cos(gt), radius * np.sin(gt), gz])
    normals = np.column_stack([-np.cos(gt), np.sin(gt), np.zeros_like(gt)])
    return points, normals


def wall_at(x: float):
    points, normals = back_wall()
    return points + [x - 0.2, 0.0, 0.0], normals


@pytest.mark.parametrize(("wall", "wraps"), [(0.015, False), (0.2, True)])
def test_wrap_tells_whether_the_fingertips_reach_past_the_widest_section(wall, wraps):
    # A support 1.5 cm behind the cylinder's front stops the hand with its tips 1.5 cm short of the
    # equator: every contact lies where the closing region is cut, facing the jaws well enough, and the
    # squeeze would push the cylinder out of the hand. Without the support the tips pass the equator.
    found, score, parts = scene(lying_cylinder_front(), wall_at(wall))
    assert found.top[0] == pytest.approx(min(wall, GRIPPER.hand_depth))
    assert parts["antipodal"] > 0.8
    if wraps:
        assert parts["wrap"] == 1.0 and score > 0.9
    else:
        assert parts["wrap"] == 0.0 and score == 0.0
