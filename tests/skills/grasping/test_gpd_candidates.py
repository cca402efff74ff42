"""Each GPD step on constructed inputs.

The hand-search tests use one orientation (-90 degrees) and a local frame chosen so that the hand
frame equals the world axes: x = approach, y = closing, z = hand axis, seed at the origin. With the
85 mm hand: finger width 0.01, outer diameter 0.105, depth 0.06, init bite 0.01, and placement k puts
the right finger at y in (fs_k, fs_k + 0.01) and the left one at (fs_k - 0.095, fs_k - 0.085), with
fs = linspace(0, 0.095, 10).
"""

import dataclasses

import numpy as np
import pytest
from scipy.spatial import cKDTree

from autotrans.config import Config
from autotrans.interfaces import PointCloud
from autotrans.skills.grasping import candidates as cand

CONFIG = Config()
GRIPPER = CONFIG.gripper
ONE_ORIENTATION = dataclasses.replace(CONFIG.grasping, num_orientations=1)
FS = np.linspace(0.0, 0.095, 10)
# Local frame whose -90 degree hand frame is the identity.
IDENTITY_LOCAL = cand.orientation_rotations(1)[0].T


def block(x_range=(0.0, 0.03), y_range=(-0.01, 0.01), step=0.0025) -> np.ndarray:
    xs = np.arange(x_range[0], x_range[1] + 1e-9, step)
    ys = np.arange(y_range[0], y_range[1] + 1e-9, step)
    x, y = np.meshgrid(xs, ys)
    return np.column_stack([x.ravel(), y.ravel(), np.zeros(x.size)])


def search(points: np.ndarray, config=ONE_ORIENTATION):
    points = np.asarray(points, float)
    normals = np.tile([-1.0, 0.0, 0.0], (len(points), 1))
    cloud = PointCloud(points=points, viewpoints=[[-1.0, 0.0, 0.0]], normals=normals)
    seed = np.flatnonzero(np.all(np.isclose(points, 0.0), axis=1))[:1]
    frames = IDENTITY_LOCAL[None, :, :]
    return cand.hand_search(cloud, cKDTree(points), seed, frames, config, GRIPPER)


def test_orientation_angles_are_gpds():
    assert np.allclose(np.degrees(cand.orientation_angles(8)), [-90, -67.5, -45, -22.5, 0, 22.5, 45, 67.5])


def test_orientations_turn_about_the_curvature_axis_and_approach_into_the_surface():
    turns = cand.orientation_rotations(8)
    for turn in turns:
        assert np.allclose(turn.T @ turn, np.eye(3)) and np.isclose(np.linalg.det(turn), 1.0)
        assert np.allclose(turn[:, 2], [0, 0, -1])  # the hand axis is the curvature axis
    # At 0 degrees the approach is minus the normal: into the surface.
    assert np.allclose(turns[4][:, 0], [-1, 0, 0])


def test_search_radius_for_the_85_mm_hand():
    assert cand.search_radius(GRIPPER) == pytest.approx(0.095)


def test_finger_slots_span_the_aperture():
    left, right = cand.finger_slots(GRIPPER, 10)
    assert np.allclose(right, FS)
    assert np.allclose(right - (left + GRIPPER.finger_width), 0.085)


def test_local_frame_of_a_plane_and_a_cylinder():
    u, v = np.meshgrid(np.linspace(-0.02, 0.02, 15), np.linspace(-0.02, 0.02, 15))
    plane = np.column_stack([u.ravel(), v.ravel(), np.zeros(u.size)])
    cloud = PointCloud(points=plane, normals=np.tile([0, 0, 1.0], (len(plane), 1)))
    frame = cand.local_frames(cloud, cKDTree(plane), np.array([112]), 0.01)[0]
    assert np.allclose(frame[:, 0], [0, 0, 1])
    assert np.allclose(frame.T @ frame, np.eye(3)) and np.isclose(np.linalg.det(frame), 1.0)
    # On a cylinder along x, the curvature axis is the cylinder axis.
    angle, x = np.meshgrid(np.linspace(0, 2 * np.pi, 120, endpoint=False), np.linspace(-0.02, 0.02, 15))
    normals = np.column_stack([np.zeros(x.size), np.cos(angle.ravel()), np.sin(angle.ravel())])
    points = np.column_stack([x.ravel(), 0.02 * normals[:, 1], 0.02 * normals[:, 2]])
    cloud = PointCloud(points=points, normals=normals)
    seed = int(np.argmin(np.linalg.norm(points - [0, 0, 0.02], axis=1)))
    frame = cand.local_frames(cloud, cKDTree(points), np.array([seed]), 0.01)[0]
    assert abs(frame[0, 2]) == pytest.approx(1.0, abs=1e-6)
    assert frame[2, 0] > 0.99  # the normal follows the surface normal at the seed (+z)


def test_block_between_the_fingers_gives_one_candidate_with_gpds_geometry():
    found, counts = search(block())
    assert counts.valid == 1 and len(found) == 1
    # Placements 1..7 keep both fingers off the block (|y| <= 0.01); GPD takes the middle one.
    assert found.placement[0] == 4
    # The palm never meets a point, so the hand goes all the way: fingertips at the hand depth.
    assert found.top[0] == pytest.approx(GRIPPER.hand_depth)
    assert found.bottom[0] == pytest.approx(0.0)
    # Width = lateral extent of the closing-region points.
    assert found.widths[0] == pytest.approx(0.02)
    points = found.closing_points
    assert found.widths[0] == pytest.approx(points[:, 1].max() - points[:, 1].min())
    assert np.all((points[:, 0] > found.bottom[0]) & (points[:, 0] < found.top[0]))
    # Position = centre of the hand base: x at the palm, y midway between the fingers.
    centre = 0.5 * ((FS[4] - 0.095 + 0.01) + FS[4])
    assert np.allclose(found.positions[0], [found.bottom[0], centre, 0.0])
    assert np.allclose(found.rotations[0], np.eye(3))


def test_deepening_stops_when_a_finger_would_hit_a_point():
    # A point in the right finger's slot of placement 4, beyond the initial bite.
    obstacle = [0.032, FS[4] + 0.005, 0.0]
    found, _ = search(np.vstack([block(), obstacle]))
    assert found.placement[0] == 4
    assert found.top[0] == pytest.approx(0.03)  # 0.01 + 4 steps of 5 mm; the next step would reach 0.035 > 0.032


def test_deepening_stops_when_the_palm_would_hit_a_point():
    # A point 4.5 cm behind the seed (inside the left slot of placement 1 only): fine at the initial
    # bite, but the palm reaches it once the fingertips pass 0.015.
    behind = [-0.045, -0.08, 0.0]
    found, _ = search(np.vstack([block(), behind]))
    assert found.top[0] == pytest.approx(0.015)


def test_a_point_behind_the_palm_rejects_the_orientation():
    behind = [-0.055, 0.05, 0.0]  # x < init_bite - depth = -0.05
    found, counts = search(np.vstack([block(), behind]))
    assert len(found) == 0 and counts.palm_collision == 1


def test_points_beyond_the_search_radius_are_ignored():
    inside = [-0.06, -0.07, 0.0]  # 0.092 m from the seed, behind the palm: rejects the orientation
    outside = [-0.06, -0.075, 0.0]  # 0.096 m: not part of the hand's neighbourhood
    assert len(search(np.vstack([block(), inside]))[0]) == 0
    found, _ = search(np.vstack([block(), outside]))
    assert len(found) == 1 and found.placement[0] == 4


def test_a_finger_slot_holding_a_point_makes_that_placement_infeasible():
    # Inside the right finger slot of placement 4 at x < bite: placement 4 is out, so the middle of
    # {1, 2, 3, 5, 6, 7} is placement 3.
    in_slot = [0.005, FS[4] + 0.005, 0.0]
    found, _ = search(np.vstack([block(), in_slot]))
    assert found.placement[0] == 3


def test_points_above_the_hand_height_are_ignored():
    high = [0.005, FS[4] + 0.005, 0.025]  # |z| >= hand height: outside the slab
    found, _ = search(np.vstack([block(), high]))
    assert found.placement[0] == 4


def test_no_free_placement_when_every_slot_is_blocked():
    wall = block(x_range=(0.0, 0.0), y_range=(-0.09, 0.09), step=0.002)
    found, counts = search(wall)
    assert len(found) == 0 and counts.no_free_placement == 1


def test_empty_closing_region_is_not_a_candidate():
    found, counts = search(np.zeros((1, 3)))  # the seed alone ends up at the palm (x = bottom)
    assert len(found) == 0 and counts.empty_closing_region == 1


def test_select_keeps_each_candidates_points():
    points = np.vstack([block(), block() + [0, 0, 0.01]])
    normals = np.tile([-1.0, 0.0, 0.0], (len(points), 1))
    cloud = PointCloud(points=points, viewpoints=[[-1.0, 0.0, 0.0]], normals=normals)
    seeds = np.array([0, len(block())])
    frames = np.repeat(IDENTITY_LOCAL[None], 2, axis=0)
    found, _ = cand.hand_search(cloud, cKDTree(points), seeds, frames, ONE_ORIENTATION, GRIPPER)
    assert len(found) == 2
    second = found.select(np.array([1]))
    assert len(second) == 1
    start, end = found.closing_offsets[1], found.closing_offsets[2]
    assert np.array_equal(second.closing_index, found.closing_index[start:end])
    assert np.array_equal(second.closing_offsets, [0, end - start])
    assert found.select(np.array([True, False])).seed.tolist() == [0]


def test_sample_seeds_is_deterministic_and_without_replacement():
    a = cand.sample_seeds(1000, 500, np.random.default_rng(7))
    b = cand.sample_seeds(1000, 500, np.random.default_rng(7))
    assert np.array_equal(a, b) and len(np.unique(a)) == 500
    assert np.array_equal(cand.sample_seeds(10, 500, np.random.default_rng(7)), np.arange(10))


def test_each_orientation_turns_the_hand_about_its_axis():
    found, counts = search(block(), config=CONFIG.grasping)
    assert counts.hypotheses == 8 and len(found) >= 2
    turns = cand.orientation_rotations(8)
    for rotation, k in zip(found.rotations, found.orientation, strict=True):
        assert np.allclose(rotation, IDENTITY_LOCAL @ turns[k])
        assert np.allclose(rotation[:, 2], [0, 0, 1])
