"""Grasping in the basket: its inside, grasps from above, pre-grasps over the rim, the detector's approach limit."""

from __future__ import annotations

import math

import numpy as np
import pytest

from autotrans.behaviours.grasping import approach_limit, from_above, pregrasp_distances, support_region
from autotrans.config import Config
from autotrans.interfaces import Grasp
from autotrans.randomness import RandomStreams
from autotrans.skills.grasping.detector import detect_grasps
from autotrans.skills.perception.synthetic import floor_scene

CONFIG = Config()
DOWN = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])  # approach down, closing along y


def grasp_at(z: float, tilt_deg: float = 0.0) -> Grasp:
    """A grasp over the basket centre, its approach tilted ``tilt_deg`` from straight down (about y)."""
    t = math.radians(tilt_deg)
    turn = np.array([[math.cos(t), 0.0, math.sin(t)], [0.0, 1.0, 0.0], [-math.sin(t), 0.0, math.cos(t)]])
    x, y = CONFIG.robot.basket_xy
    return Grasp(np.array([x, y, z]), turn @ DOWN, width=0.05)


def test_the_basket_inside_keeps_clear_of_the_walls_and_the_floor_has_no_bound():
    low, high = support_region(CONFIG, "basket")
    centre = np.asarray(CONFIG.robot.basket_xy)
    inside = np.asarray(CONFIG.robot.basket_size[:2]) / 2.0 - CONFIG.grip.basket_inside_margin
    np.testing.assert_allclose(low, centre - inside)
    np.testing.assert_allclose(high, centre + inside)
    assert support_region(CONFIG, "floor") is None


def test_only_grasps_from_above_are_tried_in_the_basket():
    limit = CONFIG.grip.basket_max_approach_deg
    steep, sideways = grasp_at(1.0, limit - 5.0), grasp_at(1.0, limit + 5.0)
    assert from_above(CONFIG, [steep, sideways], "basket") == [steep]
    assert from_above(CONFIG, [steep, sideways], "floor") == [steep, sideways]


def test_basket_pre_grasps_put_the_fingertips_over_the_rim():
    deck = CONFIG.robot.base_size[2]
    low = grasp_at(deck + 0.1)  # fingertips 4 cm over the bottom
    high = grasp_at(deck + 0.6)
    distances = pregrasp_distances(CONFIG, [low, high], "basket")
    assert distances is not None
    tips = deck + 0.1 - CONFIG.gripper.hand_depth
    rim = deck + CONFIG.robot.basket_size[2] + CONFIG.grip.rim_clearance
    assert distances[0] == pytest.approx(rim - tips)
    assert distances[1] == pytest.approx(CONFIG.feasibility.pregrasp_distance)
    assert pregrasp_distances(CONFIG, [low], "floor") is None


def test_the_detector_returns_only_grasps_within_the_approach_limit():
    cloud = floor_scene(rng=np.random.default_rng(5))
    limit = approach_limit(CONFIG, "basket")
    assert limit is not None and approach_limit(CONFIG, "floor") is None
    direction, angle = limit
    free = detect_grasps(cloud, CONFIG.grasping, CONFIG.gripper, RandomStreams(3)("grasp_detection"))
    limited = detect_grasps(cloud, CONFIG.grasping, CONFIG.gripper, RandomStreams(3)("grasp_detection"), limit)
    steepness = [float(g.approach @ direction) for g in limited.grasps]
    assert limited.grasps and min(steepness) >= math.cos(angle) - 1e-9
    assert min(float(g.approach @ direction) for g in free.grasps) < math.cos(angle)  # the limit did something
