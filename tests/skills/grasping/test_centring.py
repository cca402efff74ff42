"""Centring a grasp on its object's section: moved along the closing axis only, only when the section fits."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from autotrans.config import Config
from autotrans.interfaces import Grasp
from autotrans.skills.grasping.centring import centred, centred_on_clusters, section_ends

CONFIG = Config()
CENTRING = dataclasses.replace(CONFIG.hand_fit, centre=True)
GRIPPER = CONFIG.gripper
DOWN = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])  # approach down, closing along y


def lying_cylinder(diameter: float, y: float = 0.0, count: int = 3000) -> np.ndarray:
    """The upper half of a cylinder lying along x on the floor, its axis at height diameter / 2, centred at y."""
    rng = np.random.default_rng(5)
    angle = rng.uniform(0.0, np.pi, count)
    radius = diameter / 2
    x = rng.uniform(0.9, 1.1, count)
    return np.column_stack([x, y + radius * np.cos(angle), radius + radius * np.sin(angle)])


def top_down(y: float, diameter: float) -> Grasp:
    """A grasp over the cylinder's axis at (1, y), the hand base 1 cm above its top."""
    return Grasp(np.array([1.0, y, diameter + 0.01]), DOWN.copy(), width=diameter)


def test_a_grasp_off_the_middle_is_centred_along_its_closing_axis():
    can = lying_cylinder(0.066)
    grasp = top_down(0.012, 0.066)
    low, high = section_ends(grasp, can, GRIPPER, CENTRING.end_share)
    assert high - low == pytest.approx(0.066, abs=0.004)
    moved = centred(grasp, can, GRIPPER, GRIPPER.max_width, CENTRING)
    assert moved.position[1] == pytest.approx(0.0, abs=0.002)
    assert moved.position[[0, 2]] == pytest.approx(grasp.position[[0, 2]])
    np.testing.assert_array_equal(moved.rotation, grasp.rotation)
    assert moved.width == grasp.width and moved.score == grasp.score


def test_the_shift_is_bounded_and_a_section_too_wide_for_the_hand_is_left_alone():
    can = lying_cylinder(0.066)
    far = centred(top_down(0.03, 0.066), can, GRIPPER, GRIPPER.max_width, CENTRING)
    assert far.position[1] == pytest.approx(0.03 - CENTRING.max_shift)
    cup_mouth = lying_cylinder(0.084)  # 0.5 mm a side in the 85 mm hand: no room to centre it in
    grasp = top_down(0.01, 0.084)
    assert centred(grasp, cup_mouth, GRIPPER, GRIPPER.max_width, CENTRING) is grasp


def test_without_points_in_the_hand_or_switched_off_nothing_moves():
    grasp = top_down(0.01, 0.066)
    assert centred(grasp, lying_cylinder(0.066, y=1.0), GRIPPER, GRIPPER.max_width, CENTRING) is grasp
    off = dataclasses.replace(CENTRING, centre=False)
    assert centred_on_clusters([grasp], [lying_cylinder(0.066)], GRIPPER, [GRIPPER.max_width], off) == (
        [grasp],
        [True],
        [False],
    )


def test_each_grasp_is_centred_on_the_cluster_between_its_fingers():
    left, right = lying_cylinder(0.066, y=-0.2), lying_cylinder(0.066, y=0.2)
    grasps = [top_down(-0.21, 0.066), top_down(0.19, 0.066), top_down(0.6, 0.066)]
    moved, fits, long = centred_on_clusters(grasps, [left, right], GRIPPER, [GRIPPER.max_width] * 3, CENTRING)
    assert fits == [True, True, True] and long == [False, False, False]
    assert [g.position[1] for g in moved[:2]] == [pytest.approx(-0.2, abs=0.002), pytest.approx(0.2, abs=0.002)]
    assert moved[2] is grasps[2]  # over nothing
    # Counted as long objects (longer than 0.1 m), they are left where they are.
    kept, _, long = centred_on_clusters(grasps, [left, right], GRIPPER, [GRIPPER.max_width] * 3, CENTRING, 0.1)
    assert long == [True, True, False] and all(k is g for k, g in zip(kept, grasps, strict=True))


def test_a_section_wider_than_the_open_hand_does_not_fit():
    from autotrans.skills.grasping.centring import grasp_cluster, section_fits

    rim = lying_cylinder(0.09)  # a paper cup's 9 cm rim: only a chord of it fits the 85 mm hand
    grasp = top_down(0.02, 0.09)
    assert grasp_cluster(grasp, [lying_cylinder(0.066, y=0.5), rim], GRIPPER) is rim
    assert not section_fits(grasp, rim, GRIPPER, GRIPPER.max_width, CENTRING)
    assert section_fits(top_down(0.0, 0.066), lying_cylinder(0.066), GRIPPER, GRIPPER.max_width, CENTRING)
    assert section_fits(grasp, None, GRIPPER, GRIPPER.max_width, CENTRING)
    [same], [fits], [long] = centred_on_clusters([grasp], [rim], GRIPPER, [GRIPPER.max_width], CENTRING)
    assert same is grasp and not fits and not long
