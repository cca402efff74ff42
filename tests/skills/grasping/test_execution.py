"""How deep the executed approach goes: bounded by the palm's, the fingertips' and the support's room."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from autotrans.config import Config
from autotrans.interfaces import Grasp
from autotrans.skills.grasping.execution import clear_of_support, deepened, depth_room, support_room

CONFIG = Config()
GRIP = CONFIG.grip
DOWN = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])  # approach down, closing along y


def hand_over(tip_z: float) -> Grasp:
    """A top-down grasp at (1, 0) whose fingertips reach ``tip_z``."""
    return Grasp(np.array([1.0, 0.0, tip_z + CONFIG.gripper.hand_depth]), DOWN.copy(), width=0.06)


def lid(z: float, count: int = 200, noise: float = 0.0) -> np.ndarray:
    """Points of a 6 cm disc at height ``z`` under the hand."""
    rng = np.random.default_rng(3)
    angle, radius = rng.uniform(0, 2 * np.pi, count), 0.03 * np.sqrt(rng.uniform(0, 1, count))
    return np.column_stack([1.0 + radius * np.cos(angle), radius * np.sin(angle), z + rng.normal(0, noise, count)])


def test_an_open_hand_high_over_the_floor_goes_the_full_extra_depth():
    assert depth_room(hand_over(0.5), None, 0.0, CONFIG.gripper, GRIP) == pytest.approx(GRIP.extra_depth)


def test_the_fingertips_stop_short_of_the_support():
    room = depth_room(hand_over(0.03), None, 0.0, CONFIG.gripper, GRIP)
    assert room == pytest.approx(0.03 - GRIP.support_clearance)
    assert depth_room(hand_over(0.005), None, 0.0, CONFIG.gripper, GRIP) == 0.0
    # The basket's bottom is a support as the floor is.
    assert depth_room(hand_over(0.85), None, 0.83, CONFIG.gripper, GRIP) == pytest.approx(0.02 - GRIP.support_clearance)


def test_the_palm_stops_short_of_a_lid_between_the_fingers_with_noise_set_aside():
    grasp = hand_over(0.0)  # the hand base 6 cm over the floor level 0
    palm = grasp.position[2]
    room = depth_room(grasp, lid(palm - 0.025), -1.0, CONFIG.gripper, GRIP)
    assert room == pytest.approx(0.025 - GRIP.palm_clearance)
    # A few noisy points nearer the palm do not hold it back; a noisy lid as a whole does.
    noisy = np.vstack([lid(palm - 0.025), lid(palm - 0.005, count=20)])
    assert depth_room(grasp, noisy, -1.0, CONFIG.gripper, GRIP) == pytest.approx(room)
    strict = dataclasses.replace(GRIP, noise_share=0.0)
    assert depth_room(grasp, noisy, -1.0, CONFIG.gripper, strict) == pytest.approx(0.0)


def test_points_in_front_of_a_finger_limit_the_depth_and_points_beside_the_hand_do_not():
    grasp = hand_over(0.5)
    finger_y = 0.5 * CONFIG.gripper.max_width + 0.5 * CONFIG.gripper.finger_width
    below_finger = np.array([[1.0, finger_y, 0.5 - 0.02]] * 10)
    room = depth_room(grasp, below_finger, 0.0, CONFIG.gripper, GRIP)
    assert room == pytest.approx(0.02 - GRIP.finger_clearance)
    beside = np.array([[1.0, 0.2, 0.45]] * 10)
    assert depth_room(grasp, beside, 0.0, CONFIG.gripper, GRIP) == pytest.approx(GRIP.extra_depth)


def test_deepened_moves_the_hand_base_along_the_approach():
    grasp = hand_over(0.2)
    deeper = deepened(grasp, 0.03)
    np.testing.assert_allclose(deeper.position, grasp.position + [0.0, 0.0, -0.03])
    np.testing.assert_allclose(deeper.rotation, grasp.rotation)
    assert deeper.width == grasp.width


def blade(top: float, count: int = 300) -> np.ndarray:
    """Points of a flat blade 6 cm across lying on the floor, ``top`` high, under the hand at (1, 0)."""
    rng = np.random.default_rng(5)
    return np.column_stack(
        [1.0 + rng.uniform(-0.03, 0.03, count), rng.uniform(-0.02, 0.02, count), rng.uniform(0.0, top, count)]
    )


def test_a_grasp_with_its_fingertips_in_the_floor_is_backed_off_until_they_clear_it():
    grasp = hand_over(-0.02)  # the detector deepened past the removed floor
    assert support_room(grasp, 0.0, CONFIG.gripper, GRIP) == pytest.approx(-0.02 - GRIP.support_clearance)
    backed = clear_of_support(grasp, blade(0.03), 0.0, CONFIG.gripper, GRIP)
    assert backed.position[2] == pytest.approx(GRIP.support_clearance + CONFIG.gripper.hand_depth)
    np.testing.assert_allclose(backed.position[:2], grasp.position[:2])
    assert support_room(backed, 0.0, CONFIG.gripper, GRIP) == pytest.approx(0.0, abs=1e-12)
    # The same on the basket's bottom; a grasp clear already is returned as it is.
    raised = dataclasses.replace(grasp, position=grasp.position + [0.0, 0.0, 0.83])
    assert clear_of_support(raised, blade(0.03) + [0.0, 0.0, 0.83], 0.83, CONFIG.gripper, GRIP).position[
        2
    ] == pytest.approx(0.83 + GRIP.support_clearance + CONFIG.gripper.hand_depth)
    clear = hand_over(0.02)
    assert clear_of_support(clear, blade(0.03), 0.0, CONFIG.gripper, GRIP) is clear


def test_a_grasp_is_not_backed_off_off_its_object():
    # A blade 5 mm thin: with the fingertips 12 mm over the floor no point of it is left between the fingers.
    grasp = hand_over(-0.02)
    assert clear_of_support(grasp, blade(0.005), 0.0, CONFIG.gripper, GRIP) is grasp
    assert clear_of_support(grasp, blade(0.03), 0.0, CONFIG.gripper, GRIP, min_points=10**6) is grasp
    # A sideways approach does not descend: nothing to back off.
    side = Grasp(np.array([1.0, 0.0, 0.05]), np.eye(3), width=0.04)
    assert support_room(side, 0.0, CONFIG.gripper, GRIP) == float("inf")
