"""SelectGrasp passes over grasps whose straight approach or lift fails, and says so."""

from __future__ import annotations

import math

import pytest

from autotrans.config import Config
from autotrans.interfaces import Grasp
from autotrans.testing import F, S, make_node, read_blackboard, seed_blackboard, tick
from tests.behaviours.test_select_grasp import grasp_at

CONFIG = Config()
DECK = CONFIG.robot.base_size[2]


def near_wall() -> Grasp:
    """Both poses free, closing level, the pre-grasp over the +y wall: the wrist meets the wall on the way in."""
    tilt = math.radians(35.0)
    y = CONFIG.robot.basket_xy[1] + CONFIG.robot.basket_size[1] / 2 - 0.12
    return grasp_at((CONFIG.robot.basket_xy[0], y, DECK + 0.09), (0.0, -math.sin(tilt), -math.cos(tilt)), (1, 0, 0))


def select(grasps: list[Grasp]):
    seed_blackboard({"grasps": grasps})
    node = make_node(
        "SelectGrasp", ports={"grasps": "{grasps}", "support": "basket", "grasp": "{g}"}, resources={"config": CONFIG}
    )
    return node, tick(node)


def test_the_best_ranked_grasp_is_passed_over_when_its_approach_sweeps_a_wall():
    # Ranked first by R = w * h * v (the lower grasp straight down ranks below), but its approach collides.
    low_in_the_middle = grasp_at((*CONFIG.robot.basket_xy, DECK + 0.07))
    node, status = select([near_wall(), low_in_the_middle])
    assert status == S
    chosen = read_blackboard("g").grasp
    # The same grasp, its fingertips 1 cm over the deck backed off to reach.clear_support's clearance.
    assert chosen.position[:2] == pytest.approx(low_in_the_middle.position[:2])
    assert chosen.position[2] - CONFIG.gripper.hand_depth == pytest.approx(DECK + CONFIG.grip.support_clearance)
    assert "1 passed over for their approach or lift" in node.feedback_message


def test_fails_none_reachable_when_no_approach_is_free():
    node, status = select([near_wall()])
    assert status == F
    assert node.error_code == 304
    assert "has a free approach and lift (the best: approach: collision" in node.feedback_message
