"""Grasps from above in the basket: which the arm can reach, approach, lift and move to from home.

The basket lies behind the arm's mount (the arm reaches back over its own base), so its far side is
near the UR10's reach and its near side folds the arm. These tests pin down what SelectGrasp's checks
allow there, as ExecuteGrasp moves: the pre-grasp over the rim, the straight approach, the lift.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from autotrans.behaviours.grasping import checked_config, pregrasp_distances
from autotrans.config import Config
from autotrans.interfaces import Grasp
from autotrans.skills.grasping.feasibility import approach_path, feasible_grasps, lift_path
from autotrans.skills.grasping.rank import RankConstants
from autotrans.skills.manipulation.collision import CollisionScene
from autotrans.skills.manipulation.kinematics import base_to_arm, forward
from autotrans.skills.manipulation.motion import MotionOutcome, plan_motion

CONFIG = Config()
DECK = CONFIG.robot.base_size[2]
RIM = DECK + CONFIG.robot.basket_size[2]
#: How far inside the basket's inner walls the grasps lie (m): a fruit of 6 cm diameter against a wall.
INSET = 0.06


@pytest.fixture(scope="module")
def basket() -> CollisionScene:
    return CollisionScene.from_config(checked_config(CONFIG, "basket"))


def top_grasp(x: float, y: float, height: float, closing_yaw: float, width: float = 0.06) -> Grasp:
    """A grasp straight down with its hand base ``height`` over the deck, closing at ``closing_yaw``."""
    closing = np.array([math.cos(closing_yaw), math.sin(closing_yaw), 0.0])
    approach = np.array([0.0, 0.0, -1.0])
    return Grasp(
        position=np.array([x, y, DECK + height]),
        rotation=np.column_stack([approach, closing, np.cross(approach, closing)]),
        width=width,
    )


def corners_and_middles() -> list[tuple[float, float]]:
    centre = np.asarray(CONFIG.robot.basket_xy)
    half = np.asarray(CONFIG.robot.basket_size[:2]) / 2.0 - INSET
    steps = (-1, 0, 1)
    return [(float(centre[0] + fx * half[0]), float(centre[1] + fy * half[1])) for fx in steps for fy in steps]


@pytest.mark.parametrize("height", [0.08, 0.28])
def test_every_corner_and_wall_of_the_basket_is_reachable_with_the_fingers_along_or_across_the_walls(basket, height):
    home = np.array(CONFIG.arm.home)
    rng = np.random.default_rng(0)
    mount = base_to_arm(CONFIG.arm)
    for x, y in corners_and_middles():
        for yaw in (0.0, math.pi / 2):
            grasp = top_grasp(x, y, height, yaw)
            records = feasible_grasps(
                [grasp],
                basket,
                DECK,
                RankConstants.from_config(CONFIG),
                home,
                pregrasp_distances=pregrasp_distances(CONFIG, [grasp], "basket"),
            )
            assert records, f"no free pre-grasp and grasp at ({x:.3f}, {y:.3f}) m, {height} m up, yaw {yaw:.2f}"
            [record] = records
            # The pre-grasp holds the open fingertips over the rim.
            tips = (mount @ forward(record.q_pregrasp, CONFIG.arm))[2, 3] - CONFIG.gripper.palm_offset
            assert tips - CONFIG.gripper.hand_depth >= RIM + CONFIG.grip.rim_clearance - 1e-6
            assert approach_path(record, basket, CONFIG.motion).outcome is MotionOutcome.PLANNED
            assert lift_path(record, basket, CONFIG.motion).outcome is MotionOutcome.PLANNED
            opening = grasp.width + basket.feasibility.width_margin
            there = plan_motion(basket, home, record.q_pregrasp, opening, CONFIG.motion, CONFIG.arm, rng)
            assert there.planned, f"no joint move from home to the pre-grasp at ({x:.3f}, {y:.3f}): {there.reason}"


def test_a_diagonal_hand_near_a_wall_is_refused_for_its_palm_corner(basket):
    # The palm is a box 10.5 cm across the fingers and 7.5 cm thick: turned 45 degrees, its corner reaches
    # 6.5 cm from the hand's axis, past a wall 6 cm away.
    x, y = corners_and_middles()[1]  # the far wall's middle
    grasp = top_grasp(x, y, 0.08, math.pi / 4)
    assert not feasible_grasps(
        [grasp],
        basket,
        DECK,
        RankConstants.from_config(CONFIG),
        pregrasp_distances=pregrasp_distances(CONFIG, [grasp], "basket"),
    )
