import math

import numpy as np
import pytest

from autotrans.interfaces import Pose2D
from autotrans.skills.navigation.grid import GridGeometry, OccupancyGrid


def test_cells_and_world_points_round_trip_with_a_turned_origin():
    geometry = GridGeometry(40, 30, 0.05, Pose2D(1.0, -2.0, math.pi / 6))
    rows, cols = np.array([0, 7, 29]), np.array([0, 13, 39])
    centres = geometry.cell_to_world(rows, cols)
    back_rows, back_cols = geometry.world_to_cell(centres)
    assert back_rows.tolist() == rows.tolist() and back_cols.tolist() == cols.tolist()
    # cell (0, 0)'s centre is half a cell along both grid axes from the origin corner
    expected = np.array([1.0, -2.0]) + 0.025 * np.array(
        [math.cos(math.pi / 6) - math.sin(math.pi / 6), math.sin(math.pi / 6) + math.cos(math.pi / 6)]
    )
    assert centres[0] == pytest.approx(expected)


def test_points_off_the_grid_are_not_contained():
    geometry = GridGeometry(10, 5, 0.1, Pose2D(0.0, 0.0))
    assert geometry.contains_point(0.95, 0.45)
    assert not geometry.contains_point(1.0, 0.2) and not geometry.contains_point(-0.01, 0.2)
    assert not geometry.contains_point(0.5, 0.5)


def test_bad_grids_are_refused():
    with pytest.raises(ValueError):
        GridGeometry(0, 5, 0.1)
    with pytest.raises(ValueError):
        GridGeometry(3, 5, float("nan"))
    with pytest.raises(ValueError):
        OccupancyGrid(GridGeometry(3, 2, 0.1), np.zeros((3, 2)))
    with pytest.raises(ValueError):
        OccupancyGrid(GridGeometry(3, 2, 0.1), np.full((2, 3), 101))


def test_occupied_and_unknown_cells():
    grid = OccupancyGrid(GridGeometry(3, 1, 0.1), np.array([[-1, 0, 100]]))
    assert grid.occupied().tolist() == [[False, False, True]]
    assert grid.unknown().tolist() == [[True, False, False]]


def test_costmap_cost_at_points_on_and_off_the_grid():
    from autotrans.skills.navigation.grid import NO_INFORMATION, Costmap

    costmap = Costmap(GridGeometry(2, 1, 1.0), np.array([[7, 254]]))
    assert costmap.cost_at(np.array([[0.5, 0.5], [1.5, 0.2], [2.5, 0.5]])).tolist() == [7, 254, NO_INFORMATION]
