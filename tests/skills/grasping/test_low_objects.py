"""Crushed objects lying flat: hand turns about the normal, and levelling grasps on low objects."""

import dataclasses
import math

import numpy as np
import pytest
from scipy.spatial import cKDTree

from autotrans import config_loading
from autotrans.config import Config
from autotrans.errors import InputError
from autotrans.interfaces import Grasp, PointCloud
from autotrans.skills.grasping import candidates as cand
from autotrans.skills.grasping.low_objects import fitted, levelled, low_object_grasps, object_height

CONFIG = Config()
GRIPPER, FLAT, END = CONFIG.gripper, CONFIG.flat_objects, CONFIG.hand_fit.end_share


def flat_top(length: float = 0.14, width: float = 0.07, step: float = 0.003) -> np.ndarray:
    """A flat object 3 cm thick under its top at x = 0, long along y, narrow along z, seen from +x."""
    ys = step * np.arange(-round(length / 2 / step), round(length / 2 / step) + 1)
    zs = step * np.arange(-round(width / 2 / step), round(width / 2 / step) + 1)
    y, z = np.meshgrid(ys, zs)
    return np.concatenate(
        [np.column_stack([np.full(y.size, -depth), y.ravel(), z.ravel()]) for depth in (0, 0.015, 0.03)]
    )


def closings_straight_in(normal_turns: int) -> list[np.ndarray]:
    points = flat_top()
    cloud = PointCloud(points=points, viewpoints=[[1.0, 0.0, 0.0]], normals=np.tile([1.0, 0.0, 0.0], (len(points), 1)))
    seed = np.flatnonzero(np.all(np.isclose(points, 0.0), axis=1))[:1]
    frames = np.eye(3)[None]  # normal +x, binormal +y, curvature axis +z
    found, counts = cand.hand_search(cloud, cKDTree(points), seed, frames, CONFIG.grasping, GRIPPER, normal_turns)
    assert counts.hypotheses == CONFIG.grasping.num_orientations + max(normal_turns - 1, 0)
    return [r[:, 1] for r in found.rotations if np.allclose(r[:, 0], [-1.0, 0.0, 0.0])]


def test_turns_about_the_normal_approach_into_the_surface_and_are_rotations():
    turns = cand.normal_rotations(8)
    assert len(turns) == 7  # the zero turn is the curvature axis' own
    for turn in turns:
        assert np.allclose(turn.T @ turn, np.eye(3)) and np.isclose(np.linalg.det(turn), 1.0)
        assert np.allclose(turn[:, 0], [-1, 0, 0])
    assert len(cand.normal_rotations(0)) == 0 and len(cand.hand_rotations(CONFIG.grasping)) == 8


def test_a_hand_straight_into_a_flat_top_closes_across_its_narrow_width_only_with_turns_about_the_normal():
    # About the curvature axis alone the straight-in hand closes along the 14 cm length: no room for the fingers.
    assert closings_straight_in(0) == []
    closings = closings_straight_in(8)
    assert closings and all(abs(c[2]) > 0.99 for c in closings)  # across the 7 cm width


def test_a_leaning_grasp_is_levelled_with_its_fingertips_at_the_support_clearance():
    tilt = math.radians(15.0)
    approach = np.array([math.sin(tilt), 0.0, -math.cos(tilt)])
    closing = np.array([0.0, math.cos(0.2), math.sin(0.2)])
    closing -= (closing @ approach) * approach
    closing /= np.linalg.norm(closing)
    rotation = np.column_stack([approach, closing, np.cross(approach, closing)])
    grasp = Grasp(np.array([1.0, 0.0, 0.08]), rotation, width=0.07)
    flat = levelled(grasp, 0.0, GRIPPER, FLAT.tip_clearance, FLAT.level_max_tilt_deg)
    assert flat is not None
    assert np.allclose(flat.approach, [0, 0, -1]) and abs(flat.closing[2]) < 1e-12
    assert np.isclose(np.linalg.det(flat.rotation), 1.0)
    assert flat.position[2] + GRIPPER.hand_depth * flat.approach[2] == pytest.approx(FLAT.tip_clearance)
    tip = grasp.position + GRIPPER.hand_depth * approach
    assert np.allclose(flat.position[:2], tip[:2])
    steep = np.column_stack(
        [[0.0, 0.0, -1.0], [0.0, math.cos(0.7), math.sin(0.7)], [0.0, -math.sin(0.7), math.cos(0.7)]]
    )
    assert (
        levelled(Grasp(grasp.position, steep, width=0.07), 0.0, GRIPPER, FLAT.tip_clearance, 30.0) is None
    )  # closing 40 deg


def lying_can(centre=(1.0, 0.0), length=0.11, width=0.075, height=0.03, step=0.003) -> np.ndarray:
    """A crushed can's seen top: long along x, narrow along y, ``height`` over the floor."""
    xs = np.arange(-length / 2, length / 2 + 1e-9, step)
    ys = np.arange(-width / 2, width / 2 + 1e-9, step)
    x, y = np.meshgrid(xs, ys)
    return np.column_stack([x.ravel() + centre[0], y.ravel() + centre[1], np.full(x.size, height)])


def down(closing_y: float = 1.0) -> np.ndarray:
    closing = np.array([math.sqrt(1 - closing_y**2), closing_y, 0.0])
    approach = np.array([0.0, 0.0, -1.0])
    return np.column_stack([approach, closing, np.cross(approach, closing)])


def test_a_levelled_grasp_slides_to_the_centroid_and_centres_the_section_or_is_refused():
    can = lying_can()
    near_end = Grasp(np.array([1.05, 0.01, 0.072]), down(), width=0.07)
    placed = fitted(near_end, can, GRIPPER, GRIPPER.max_width, FLAT, END)
    assert placed is not None and np.allclose(placed.position[:2], [1.0, 0.0], atol=2e-3)
    wide = lying_can(width=0.084)
    assert (
        fitted(Grasp(np.array([1.0, 0.0, 0.072]), down(), width=0.08), wide, GRIPPER, GRIPPER.max_width, FLAT, END)
        is None
    )


def test_low_objects_get_levelled_grasps_tilted_ones_deferred_tall_objects_untouched():
    can = lying_can()
    assert object_height(can, 0.0, FLAT.top_share) == pytest.approx(0.03)
    leaning = levelled(Grasp(np.array([1.0, 0.0, 0.09]), down(), width=0.07), 0.0, GRIPPER, FLAT.tip_clearance, 30.0)
    assert leaning is not None
    tilt = math.radians(50.0)
    approach = np.array([0.0, math.sin(tilt), -math.cos(tilt)])
    closing = np.array([0.0, math.cos(tilt), math.sin(tilt)])
    side = Grasp(np.array([1.0, -0.04, 0.07]), np.column_stack([approach, closing, np.cross(approach, closing)]), 0.06)
    straight = Grasp(np.array([1.0, 0.0, 0.08]), down(), width=0.07)
    result = low_object_grasps([straight, side], [can], 0.0, GRIPPER, FLAT, [GRIPPER.max_width] * 2, END)
    assert result.suited == [True, False] and result.deferred == [False, True]
    assert result.grasps[0].position[2] == pytest.approx(FLAT.tip_clearance + GRIPPER.hand_depth)
    assert result.grasps[1] is side
    tall = can + np.array([0.0, 0.0, 0.09])  # a standing can's top, 12 cm up
    result = low_object_grasps([straight], [tall], 0.0, GRIPPER, FLAT, [GRIPPER.max_width], END)
    assert result.grasps[0] is straight and result.suited == [False] and result.deferred == [False]
    off = dataclasses.replace(FLAT, prefer_low_pads=False)
    result = low_object_grasps([straight, side], [can], 0.0, GRIPPER, off, [GRIPPER.max_width] * 2, END)
    assert result.grasps == [straight, side] and not any(result.deferred)


@pytest.mark.parametrize(
    "override",
    [
        "flat_objects.normal_turns=-1",
        "flat_objects.max_height=nan",
        "flat_objects.level_max_tilt_deg=95",
        "flat_objects.room_a_side=-1",
    ],
)
def test_flat_object_settings_refuse_bad_values(override):
    with pytest.raises(InputError):
        config_loading.load(overrides=[override])
