"""The local planner's goal distance goes around obstacles (base_local_planner's MapGrid), not through them."""

from __future__ import annotations

import numpy as np

from autotrans.config import LocalPlannerConfig
from autotrans.interfaces import Pose2D
from autotrans.skills.navigation.grid import LETHAL_OBSTACLE, NO_INFORMATION, Costmap, GridGeometry
from autotrans.skills.navigation.local_planner import TrajectoryRollout

RESOLUTION = 0.05
FOOTPRINT = np.array([[0.76, 0.69], [-0.76, 0.69], [-0.76, -0.69], [0.76, -0.69]])


def costmap_with_wall() -> Costmap:
    """10 x 10 m around the origin; a lethal wall 1.8 <= x <= 2.2 from the bottom edge up to y = 1."""
    geometry = GridGeometry(200, 200, RESOLUTION, Pose2D(-5.0, -5.0, 0.0))
    costs = np.zeros(geometry.shape, dtype=np.uint8)
    centres = geometry.cell_to_world(*np.indices(geometry.shape).reshape(2, -1))
    x, y = (centres[:, i].reshape(geometry.shape) for i in (0, 1))
    costs[(x >= 1.8) & (x <= 2.2) & (y <= 1.0)] = LETHAL_OBSTACLE
    costs[(x < -4.0)] = NO_INFORMATION  # unseen space is crossed
    return Costmap(geometry, costs)


def field_to(costmap: Costmap, goal: tuple[float, float]) -> tuple[np.ndarray, GridGeometry]:
    rollout = TrajectoryRollout(LocalPlannerConfig(), FOOTPRINT, 1.0 / 40.0)
    view = rollout._view(costmap)
    rows, cols = costmap.geometry.world_to_cell(np.array([goal]))
    return rollout._goal_field(view, (int(rows[0]), int(cols[0]))), costmap.geometry


def at(field: np.ndarray, geometry: GridGeometry, x: float, y: float) -> float:
    rows, cols = geometry.world_to_cell(np.array([[x, y]]))
    return float(field[rows[0], cols[0]])


def test_the_goal_distance_behind_a_wall_is_the_way_around_it():
    field, geometry = field_to(costmap_with_wall(), (3.0, 0.0))
    assert at(field, geometry, 3.5, 0.0) == 10.0  # same side: straight, in cells
    # 1.5 m straight through the wall, but at least 1.5 m plus twice the 1 m climb over its end around it.
    assert at(field, geometry, 1.5, 0.0) >= (1.5 + 2 * 1.0) / RESOLUTION
    assert at(field, geometry, -4.5, 0.0) < np.inf  # across unknown cells
    assert np.isinf(at(field, geometry, 2.0, 0.0))  # in the wall


def test_a_local_goal_walled_in_an_obstacle_falls_back_to_the_straight_line():
    field, geometry = field_to(costmap_with_wall(), (2.0, -1.0))  # inside the wall: the path runs through it
    assert at(field, geometry, 1.0, -1.0) == 20.0
