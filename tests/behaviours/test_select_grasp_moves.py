"""SelectGrasp passes over grasps whose straight approach or lift fails, and says so."""

from __future__ import annotations

import math

import numpy as np

from autotrans.config import Config
from autotrans.interfaces import Grasp
from autotrans.testing import F, S, make_node, read_blackboard, seed_blackboard, tick

CONFIG = Config()
DECK = CONFIG.robot.base_size[2]


def grasp_at(position, approach=(0.0, 0.0, -1.0), closing=(0.0, 1.0, 0.0), width=0.06) -> Grasp:
    a = np.asarray(approach, dtype=float) / np.linalg.norm(approach)
    c = np.asarray(closing, dtype=float)
    c = c - a * (c @ a)
    c /= np.linalg.norm(c)
    return Grasp(
        position=np.asarray(position, dtype=float),
        rotation=np.column_stack([a, c, np.cross(a, c)]),
        width=width,
        score=0.5,
        parts={"viable_left": 3.0, "viable_right": 3.0},
    )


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
    assert read_blackboard("g").grasp is low_in_the_middle
    assert "1 passed over for their approach or lift" in node.feedback_message


def test_fails_none_reachable_when_no_approach_is_free():
    node, status = select([near_wall()])
    assert status == F
    assert node.error_code == 304
    assert "has a free approach and lift (the best: approach: collision" in node.feedback_message
