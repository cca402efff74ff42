"""Leaving a contact: the nearest free configuration a small hand shift away (skills.grasping.contact_escape)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from autotrans.config import Config
from autotrans.skills.grasping.contact_escape import free_nearby, shift_offsets
from autotrans.skills.manipulation.kinematics import base_to_arm, forward

CONFIG = Config()
ARM = CONFIG.arm
# A reachable arm pose with the hand over the deck, as after a grasp in the basket.
START = np.array([3.09, -1.2, 0.68, -1.05, -1.57, -0.05])


def flange(q: np.ndarray) -> np.ndarray:
    return base_to_arm(ARM) @ forward(q, ARM)


def test_the_shifts_go_shortest_first_and_up_first_among_equals():
    offsets = shift_offsets(CONFIG.contact_escape)
    lengths = np.linalg.norm(offsets, axis=1)
    assert np.all(np.diff(lengths) >= -1e-12)
    assert np.allclose(offsets[0], [0.0, 0.0, min(CONFIG.contact_escape.distances)])
    assert len(offsets) == 9 * len(CONFIG.contact_escape.distances)


def test_a_hand_8_mm_into_a_wall_behind_it_leaves_by_the_shortest_shift_that_clears_it():
    here = flange(START)
    wall = here[0, 3] + 0.008  # the wall's face: everything with the flange short of it is "in collision"

    def in_collision(q: np.ndarray) -> bool:
        return bool(flange(q)[0, 3] < wall)

    free = free_nearby(START, in_collision, ARM, CONFIG.contact_escape)
    assert free is not None and not in_collision(free)
    shift = flange(free)[:3, 3] - here[:3, 3]
    # 5 mm along x falls short; 10 mm along +x is the first that clears it (and keeps the hand's height).
    assert shift == pytest.approx([0.01, 0.0, 0.0], abs=1e-6)
    assert np.allclose(flange(free)[:3, :3], here[:3, :3], atol=1e-6)  # the held object keeps its orientation
    assert np.max(np.abs(free - START)) <= CONFIG.contact_escape.max_joint_change


def test_no_free_configuration_within_the_shifts_gives_none():
    assert free_nearby(START, lambda q: True, ARM, CONFIG.contact_escape) is None
    # A joint change bound of zero allows no shift at all.
    still = dataclasses.replace(CONFIG.contact_escape, max_joint_change=0.0)
    assert free_nearby(START, lambda q: bool(np.allclose(q, START)), ARM, still) is None


def test_the_config_refuses_shifts_out_of_range():
    from autotrans import config_loading

    with pytest.raises(Exception, match="contact_escape"):
        config_loading.load(overrides=["contact_escape.max_joint_change=-1"])
