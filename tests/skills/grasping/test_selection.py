"""Grasp selection among good grasps: jaw support, long objects near their centroid, fruit closed below the top."""

from __future__ import annotations

import math

import numpy as np
import pytest

from autotrans.config import Config, SelectionConfig, SlenderObjectConfig
from autotrans.interfaces import Grasp
from autotrans.skills.grasping.feasibility import FeasibleGrasp, pair_configurations
from autotrans.skills.grasping.selection import (
    grasp_on_object,
    has_jaw_support,
    is_long,
    object_shape,
    select_grasps,
)

CONFIG = Config()
DOWN = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])  # approach down, closing along y


def top_down(x: float, y: float, tip_z: float, score: float = 0.5, contacts=(3, 3)) -> Grasp:
    """A top-down grasp whose fingertips reach ``tip_z``."""
    position = np.array([x, y, tip_z + CONFIG.gripper.hand_depth])
    parts = {"viable_left": float(contacts[0]), "viable_right": float(contacts[1])}
    return Grasp(position, DOWN.copy(), width=0.07, score=score, parts=parts)


def feasible(grasp: Grasp, rank: float) -> FeasibleGrasp:
    return FeasibleGrasp(grasp, np.zeros(6), np.zeros(6), 1.0, 1.0, 1.0, rank, 0)


def sphere(centre, radius: float, count: int = 4000) -> np.ndarray:
    rng = np.random.default_rng(0)
    directions = rng.normal(size=(count, 3))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    return np.asarray(centre) + radius * directions


def bar(length: float, centre_x: float) -> np.ndarray:
    """A 3 cm square bar lying along x on the floor."""
    rng = np.random.default_rng(1)
    return np.column_stack(
        [
            rng.uniform(centre_x - length / 2, centre_x + length / 2, 6000),
            rng.uniform(-0.015, 0.015, 6000),
            rng.uniform(0.0, 0.03, 6000),
        ]
    )


def test_jaw_support_needs_a_viable_contact_on_a_jaw_and_both_are_preferred():
    assert not has_jaw_support(top_down(1, 0, 0, contacts=(0, 0)), 1)
    assert has_jaw_support(top_down(1, 0, 0, contacts=(2, 0)), 1)
    assert not has_jaw_support(top_down(1, 0, 0, contacts=(2, 0)), 1, both=True)
    assert has_jaw_support(top_down(1, 0, 0, contacts=(0, 0)), 0)
    none, one, both = (feasible(top_down(1, 0, 0, contacts=c), r) for c, r in (((0, 0), 9), ((1, 0), 5), ((1, 1), 1)))
    config = SelectionConfig(prefer_centroid=False, prefer_widest=False, score_fraction=0.0)
    assert select_grasps([none, one, both], [], config, CONFIG.gripper, 0.005).ordered == [both]
    config = SelectionConfig(prefer_centroid=False, prefer_widest=False, score_fraction=0.0, prefer_both_jaws=False)
    assert select_grasps([none, one, both], [], config, CONFIG.gripper, 0.005).ordered == [one, both]


def test_rank_orders_only_grasps_scoring_near_the_best():
    good_low_rank = feasible(top_down(1, 0, 0, score=0.9), rank=0.01)
    good_high_rank = feasible(top_down(1, 0.2, 0, score=0.8), rank=0.02)
    poor_top_rank = feasible(top_down(1, 0.4, 0, score=0.3), rank=0.05)
    grasps = [good_low_rank, good_high_rank, poor_top_rank]
    config = SelectionConfig(prefer_centroid=False, prefer_widest=False)
    assert select_grasps(grasps, [], config, CONFIG.gripper, 0.005).ordered == [good_high_rank, good_low_rank]
    paper = SelectionConfig(prefer_centroid=False, prefer_widest=False, score_fraction=0.0)
    assert select_grasps(grasps, [], paper, CONFIG.gripper, 0.005).ordered[0] is poor_top_rank


def test_a_fruit_is_closed_at_its_equator_not_on_its_cap():
    apple = object_shape(sphere((1.2, 0.0, 0.04), 0.04), SelectionConfig())
    assert apple.widest_top == pytest.approx(0.05, abs=0.006)
    cap = top_down(1.2, 0.0, tip_z=0.065)  # fingertips 2.5 cm under the top: above the equator
    deep = top_down(1.2, 0.0, tip_z=0.03)  # the fingers reach past the equator
    on_cap = grasp_on_object(cap, [apple], CONFIG.gripper, 0.005)
    assert on_cap.cluster == 0 and on_cap.closing_height > 0.055
    assert grasp_on_object(deep, [apple], CONFIG.gripper, 0.005).closing_height < 0.05
    grasps = [feasible(cap, rank=0.05), feasible(deep, rank=0.01)]
    config = SelectionConfig(score_fraction=0.0)
    assert [g.grasp for g in select_grasps(grasps, [apple], config, CONFIG.gripper, 0.005).ordered] == [deep]
    # Without the preference the paper's rank (higher is better) takes the cap.
    off = SelectionConfig(score_fraction=0.0, prefer_widest=False)
    assert select_grasps(grasps, [apple], off, CONFIG.gripper, 0.005).ordered[0].grasp is cap


def test_a_long_tool_is_held_near_its_centroid_and_a_short_one_anywhere():
    tool = object_shape(bar(1.2, 1.3), SelectionConfig())
    assert tool.length == pytest.approx(1.2, abs=0.02)
    end = feasible(top_down(1.8, 0.0, 0.0), rank=0.05)
    middle = feasible(top_down(1.32, 0.0, 0.0), rank=0.01)
    config = SelectionConfig(score_fraction=0.0)
    assert select_grasps([end, middle], [tool], config, CONFIG.gripper, 0.005).ordered == [middle]
    short = object_shape(bar(0.3, 1.3), SelectionConfig())
    end_of_short = feasible(top_down(1.44, 0.0, 0.0), rank=0.05)
    assert select_grasps([end_of_short, middle], [short], config, CONFIG.gripper, 0.005).ordered[0] is end_of_short


def test_a_slender_tool_cut_off_by_the_basket_walls_is_held_near_its_centroid_a_bag_anywhere():
    # A handle's 0.45 m inside the basket (the rest beyond its walls), tilted across the rim: slender.
    cut_off = bar(0.45, 1.3)
    tilt = math.radians(15.0)
    x = cut_off[:, 0] - 1.3
    cut_off = np.column_stack([1.3 + x * math.cos(tilt), cut_off[:, 1], cut_off[:, 2] + x * math.sin(tilt)])
    tool = object_shape(cut_off, SelectionConfig())
    assert tool.length < SelectionConfig().long_object_length and tool.thickness < 0.06
    assert is_long(tool, SelectionConfig(), SlenderObjectConfig()) and not is_long(tool, SelectionConfig())
    end, middle = feasible(top_down(1.5, 0.0, 0.0), rank=0.05), feasible(top_down(1.31, 0.0, 0.0), rank=0.01)
    config = SelectionConfig(score_fraction=0.0)
    slender = SlenderObjectConfig()
    assert select_grasps([end, middle], [tool], config, CONFIG.gripper, 0.005, slender=slender).ordered == [middle]
    assert select_grasps([end, middle], [tool], config, CONFIG.gripper, 0.005).ordered[0] is end
    off = SlenderObjectConfig(length_to_thickness=0.0)
    assert select_grasps([end, middle], [tool], config, CONFIG.gripper, 0.005, slender=off).ordered[0] is end
    rng = np.random.default_rng(2)
    bag = object_shape(rng.uniform([1.1, -0.17, 0.0], [1.55, 0.17, 0.25], (4000, 3)), SelectionConfig())
    assert not is_long(bag, SelectionConfig(), slender)
    assert select_grasps([end, middle], [bag], config, CONFIG.gripper, 0.005, slender=slender).ordered[0] is end


def test_on_a_long_tool_held_nowhere_near_its_centroid_the_nearest_grasps_are_preferred():
    tool = object_shape(bar(1.2, 1.3), SelectionConfig())
    far, nearer = feasible(top_down(1.8, 0.0, 0.0), rank=0.05), feasible(top_down(1.0, 0.0, 0.0), rank=0.04)
    selection = select_grasps([far, nearer], [tool], SelectionConfig(score_fraction=0.0), CONFIG.gripper, 0.005)
    assert selection.ordered == [nearer]


def test_when_no_grasp_meets_a_preference_the_grasps_stay_as_they_are():
    apple = object_shape(sphere((1.2, 0.0, 0.04), 0.04), SelectionConfig())
    caps = [feasible(top_down(1.2, 0.0, 0.07), rank=0.05), feasible(top_down(1.21, 0.0, 0.068), rank=0.04)]
    selection = select_grasps(caps, [apple], SelectionConfig(score_fraction=0.0), CONFIG.gripper, 0.005)
    assert selection.ordered == caps and selection.counts["preferred"] == 0


def test_pre_grasp_and_grasp_are_wrapped_together_near_the_limits():
    arm = CONFIG.arm
    pre = np.array([6.2, -1.0, 1.0, -1.5, -1.57, 0.0])
    grasp_alone = np.array([6.7 - 2 * math.pi, -1.1, 1.1, -1.5, -1.57, 0.0])  # as wrapping it alone gave
    paired_pre, paired_grasp, ok = pair_configurations(pre, grasp_alone, arm)
    assert ok
    assert np.max(np.abs(paired_grasp - paired_pre)) < 0.6
    assert paired_pre[0] == pytest.approx(6.2 - 2 * math.pi) and paired_grasp[0] == pytest.approx(0.417, abs=1e-3)
    # Away from the limits nothing moves.
    same_pre, same_grasp, ok = pair_configurations(np.zeros(6), np.full(6, 0.3), arm)
    assert ok and np.allclose(same_pre, 0.0) and np.allclose(same_grasp, 0.3)


def test_a_grasp_without_score_parts_has_unknown_support_and_is_kept():
    assert has_jaw_support(Grasp(np.zeros(3), DOWN.copy(), 0.05), 1)


def test_a_level_closing_axis_is_preferred_when_any_grasp_has_one():
    from autotrans.config import GripConfig
    from autotrans.skills.grasping.selection import closing_tilt_deg

    tilt = math.radians(30.0)
    # Approach down, the closing axis turned 30 deg out of the horizontal about the hand's axis.
    tilted_rotation = np.array([[0.0, 0.0, 1.0], [0.0, math.cos(tilt), 0.0], [-1.0, math.sin(tilt), 0.0]])
    tilted_rotation[:, 0] = np.cross(tilted_rotation[:, 1], tilted_rotation[:, 2])
    tilted = Grasp(
        np.array([1.0, 0.0, 0.1]),
        tilted_rotation,
        width=0.07,
        score=0.5,
        parts={"viable_left": 3.0, "viable_right": 3.0},
    )
    level = top_down(1, 0, 0.04)
    assert closing_tilt_deg(tilted) == pytest.approx(30.0) and closing_tilt_deg(level) == pytest.approx(0.0)
    config = SelectionConfig(prefer_centroid=False, prefer_widest=False, score_fraction=0.0)
    grasps = [feasible(tilted, 9.0), feasible(level, 1.0)]
    assert select_grasps(grasps, [], config, CONFIG.gripper, 0.005, GripConfig()).ordered[0].grasp is level
    # Off, or with no level grasp at all, R decides.
    off = GripConfig(prefer_level_closing=False)
    assert select_grasps(grasps, [], config, CONFIG.gripper, 0.005, off).ordered[0].grasp is tilted
    assert select_grasps(grasps[:1], [], config, CONFIG.gripper, 0.005, GripConfig()).ordered[0].grasp is tilted
