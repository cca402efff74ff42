"""Costmaps: the inflation formula cell by cell, the static layer, the obstacle layer's clear-then-mark, the window."""

import math

import numpy as np
import pytest

from autotrans.config import GlobalCostmapConfig, LocalCostmapConfig
from autotrans.interfaces import Pose2D
from autotrans.skills.navigation.costmap import (
    LocalCostmap,
    Observation,
    bresenham_cells,
    footprint_polygon,
    global_costmap,
    inflate,
    inscribed_radius,
)
from autotrans.skills.navigation.grid import (
    INSCRIBED_INFLATED_OBSTACLE,
    LETHAL_OBSTACLE,
    NO_INFORMATION,
    GridGeometry,
    OccupancyGrid,
)


def test_footprint_and_inscribed_radius_of_the_warthog():
    polygon = footprint_polygon(1.52, 1.38)
    assert polygon.shape == (4, 2)
    assert inscribed_radius(polygon) == pytest.approx(0.69)
    # Off-centre origin: the nearest edge decides.
    assert inscribed_radius(polygon + [0.2, 0.0]) == pytest.approx(0.76 - 0.2)


def test_inflation_of_a_single_obstacle_follows_the_formula_cell_by_cell():
    geometry = GridGeometry(61, 61, 0.05)
    lethal = np.zeros(geometry.shape, dtype=bool)
    lethal[30, 30] = True
    r_ins, r_inf, k = 0.3, 1.0, 4.0
    costs = inflate(lethal, geometry, r_ins, r_inf, k)
    rows, cols = np.indices(geometry.shape)
    distance = np.hypot(rows - 30, cols - 30) * 0.05
    for d, cost in zip(distance.ravel(), costs.ravel(), strict=True):
        if d == 0:
            expected = LETHAL_OBSTACLE
        elif d <= r_ins:
            expected = INSCRIBED_INFLATED_OBSTACLE
        elif d <= r_inf + 1e-9:
            expected = int(252 * math.exp(-k * (d - r_ins)))
        else:
            expected = 0
        assert cost == expected, (d, cost, expected)
    assert costs[30, 30 + 20] == int(252 * math.exp(-k * 0.7))  # 1.0 m away: still inside the band
    assert costs[30, 30 + 21] == 0  # past the radius


def test_two_obstacles_combine_by_the_nearest():
    geometry = GridGeometry(40, 10, 0.1)
    lethal = np.zeros(geometry.shape, dtype=bool)
    lethal[5, 5] = lethal[5, 30] = True
    costs = inflate(lethal, geometry, 0.2, 2.0, 3.0)
    # Midway, both obstacles are 1.25 m away; elsewhere the nearer one sets the cost (a maximum).
    assert costs[5, 17] == int(252 * math.exp(-3.0 * (1.2 - 0.2)))
    assert costs[5, 20] == int(252 * math.exp(-3.0 * (1.0 - 0.2)))
    assert inflate(np.zeros(geometry.shape, bool), geometry, 0.2, 2.0, 3.0).max() == 0


def test_global_costmap_static_layer_and_unknown_space():
    data = np.zeros((20, 30), dtype=np.int8)
    data[10, 10] = 100
    data[:, 25:] = -1
    data[2, 2] = 70  # below the lethal threshold 100 in a trinary costmap: free
    grid = OccupancyGrid(GridGeometry(30, 20, 0.1), data)
    tracked = global_costmap(grid, GlobalCostmapConfig(inflation_radius=0.5, cost_scaling_factor=4.0), 0.2)
    assert tracked.costs[10, 10] == LETHAL_OBSTACLE
    assert tracked.costs[10, 12] == INSCRIBED_INFLATED_OBSTACLE
    assert tracked.costs[10, 14] == int(252 * math.exp(-4.0 * 0.2))
    assert tracked.costs[2, 2] == 0
    assert (tracked.costs[:, 25:] == NO_INFORMATION).all()
    untracked = global_costmap(grid, GlobalCostmapConfig(track_unknown=False, lethal_threshold=65), 0.2)
    assert (untracked.costs[:, 26:] == 0).all() and untracked.costs[2, 2] == LETHAL_OBSTACLE


def test_unknown_cells_take_only_inscribed_costs_from_inflation():
    data = np.full((10, 30), -1, dtype=np.int8)
    data[:, :5] = 0
    data[5, 4] = 100
    grid = OccupancyGrid(GridGeometry(30, 10, 0.1), data)
    costs = global_costmap(grid, GlobalCostmapConfig(inflation_radius=1.0), 0.2).costs
    assert costs[5, 6] == INSCRIBED_INFLATED_OBSTACLE  # unknown, inside the inscribed radius
    assert costs[5, 8] == NO_INFORMATION  # unknown, in the decaying band: stays unknown
    assert 0 < costs[5, 0] < INSCRIBED_INFLATED_OBSTACLE  # known, in the band


def test_bresenham_lines_step_one_cell_along_the_major_axis():
    cols, rows = bresenham_cells(np.array([0, 0]), np.array([[5, 2], [0, -3], [0, 0]]))
    cells = list(zip(cols.tolist(), rows.tolist(), strict=True))
    assert cells[:6] == [(0, 0), (1, 0), (2, 1), (3, 1), (4, 2), (5, 2)]
    assert cells[6:10] == [(0, 0), (0, -1), (0, -2), (0, -3)]
    assert cells[10:] == [(0, 0)]


def local_config(**overrides) -> LocalCostmapConfig:
    values = {
        "window_size": 4.0,
        "window_resolution": 0.1,
        "window_inflation_radius": 0.0,
        "obstacle_range": 1.8,
        "raytrace_range": 2.0,
    }
    return LocalCostmapConfig(**{**values, **overrides})


def test_obstacle_layer_clears_along_rays_then_marks_hits():
    local = LocalCostmap(local_config(), inscribed_radius=0.0)
    robot = Pose2D(0.0, 0.0, 0.0)
    local.update(robot, [Observation((0.0, 0.0), [[1.05, 0.05]], [[1.05, 0.05]])])
    costmap = local.costmap()
    assert costmap.cost_at(np.array([[1.05, 0.05]]))[0] == LETHAL_OBSTACLE
    # The object moves away: a ray through its old cell to a farther hit clears it and marks the new one.
    local.update(robot, [Observation((0.0, 0.0), [[1.55, 0.05]], [[1.55, 0.05]])])
    costs = local.costmap().cost_at(np.array([[1.05, 0.05], [1.55, 0.05]]))
    assert costs.tolist() == [0, LETHAL_OBSTACLE]
    # A hit beyond obstacle_range is not marked, but its ray still clears.
    local.update(robot, [Observation((0.0, 0.0), [[1.95, 0.05]], [[1.95, 0.05]])])
    costs = local.costmap().cost_at(np.array([[1.55, 0.05], [1.95, 0.05]]))
    assert costs.tolist() == [0, 0]
    assert (local.costmap().costs == 0).all()


def test_rays_clear_only_within_raytrace_range_and_marks_come_after_clearing():
    local = LocalCostmap(local_config(obstacle_range=3.0, raytrace_range=1.0), inscribed_radius=0.0)
    robot = Pose2D(0.0, 0.0, 0.0)
    local.update(robot, [Observation((0.0, 0.0), [[1.55, 0.05], [0.55, 0.05]], [])])
    # One observation's ray runs through another's hit: clearing comes first, so the hit stays.
    local.update(robot, [Observation((0.0, 0.0), [[0.55, 0.05]], []), Observation((0.0, 0.0), [], [[1.95, 0.05]])])
    costs = local.costmap().cost_at(np.array([[0.55, 0.05], [1.55, 0.05]]))
    # The mark at 1.55 m lies beyond the 1.0 m raytrace range: the ray stops short of it.
    assert costs.tolist() == [LETHAL_OBSTACLE, LETHAL_OBSTACLE]
    local.update(robot, [Observation((0.0, 0.0), [], [[1.95, 0.05]])])
    assert local.costmap().cost_at(np.array([[0.55, 0.05], [1.55, 0.05]])).tolist() == [0, LETHAL_OBSTACLE]


def test_a_layers_rays_clear_only_its_own_marks_and_every_layer_rolls_and_resets():
    local = LocalCostmap(local_config(), inscribed_radius=0.0)
    robot = Pose2D(0.0, 0.0, 0.0)
    # A can on the floor, seen by a camera; the lidar's plane passes over it to a wall behind.
    local.update(robot, [Observation((0.0, 0.0), [[1.05, 0.05]], [[1.05, 0.05]], layer="cameras")])
    wall = Observation((0.0, 0.0), [[1.75, 0.05]], [[1.75, 0.05]], layer="lidar")
    local.update(robot, [wall])
    assert local.costmap().cost_at(np.array([[1.05, 0.05], [1.75, 0.05]])).tolist() == [LETHAL_OBSTACLE] * 2
    # The same ray in the camera's own layer clears it (the can was taken away).
    local.update(robot, [wall, Observation((0.0, 0.0), [], [[1.75, 0.05]], layer="cameras")])
    assert local.costmap().cost_at(np.array([[1.05, 0.05], [1.75, 0.05]])).tolist() == [0, LETHAL_OBSTACLE]
    # Both layers keep their marks' world cells as the window rolls, and a reset forgets every layer.
    local.update(robot, [Observation((0.0, 0.0), [[1.05, 0.05]], [], layer="cameras")])
    local.update(Pose2D(0.3, 0.2, 0.0), [])
    assert local.costmap().cost_at(np.array([[1.05, 0.05], [1.75, 0.05]])).tolist() == [LETHAL_OBSTACLE] * 2
    local.clear()
    assert (local.costmap().costs == 0).all()


def test_window_rolls_with_the_robot_and_keeps_marks_in_place():
    local = LocalCostmap(local_config(), inscribed_radius=0.0)
    local.update(Pose2D(0.0, 0.0, 0.0), [Observation((0.0, 0.0), [[1.0, 1.0]], [])])
    first = local.costmap()
    assert first.geometry.origin.x == pytest.approx(-2.0) and first.geometry.origin.y == pytest.approx(-2.0)
    local.update(Pose2D(1.23, -0.5, 1.0), [])
    moved = local.costmap()
    assert moved.geometry.origin.x == pytest.approx(-0.8) and moved.geometry.origin.y == pytest.approx(-2.5)
    assert moved.cost_at(np.array([[1.0, 1.0]]))[0] == LETHAL_OBSTACLE
    assert (moved.costs == LETHAL_OBSTACLE).sum() == 1
    # Far away the mark leaves the window; coming back it is forgotten.
    local.update(Pose2D(10.0, 0.0, 0.0), [])
    local.update(Pose2D(0.0, 0.0, 0.0), [])
    assert (local.costmap().costs == 0).all()


def test_static_walls_are_in_the_window_before_they_are_seen_and_survive_clear():
    data = np.zeros((100, 100), dtype=np.int8)
    data[:, 60] = 100  # a wall at x = 1.0 .. 1.05 on a map whose corner is (-5, -5)
    grid = OccupancyGrid(GridGeometry(100, 100, 0.1, Pose2D(-5.0, -5.0, 0.0)), data)
    local = LocalCostmap(local_config(window_inflation_radius=0.3), inscribed_radius=0.69, static_map=grid)
    local.update(Pose2D(0.0, 0.0, 0.0), [Observation((0.0, 0.0), [[-1.0, 0.5]], [])])
    costmap = local.costmap()
    assert costmap.cost_at(np.array([[1.05, 0.0]]))[0] == LETHAL_OBSTACLE
    assert costmap.cost_at(np.array([[0.85, 0.0]]))[0] == INSCRIBED_INFLATED_OBSTACLE  # 0.5 m band < r_ins: 253
    assert costmap.cost_at(np.array([[-1.0, 0.5]]))[0] == LETHAL_OBSTACLE
    local.clear()
    costmap = local.costmap()
    assert costmap.cost_at(np.array([[-1.0, 0.5]]))[0] == 0
    assert costmap.cost_at(np.array([[1.05, 0.0]]))[0] == LETHAL_OBSTACLE


def test_marks_under_the_footprint_are_cleared():
    footprint = footprint_polygon(1.0, 0.6)
    local = LocalCostmap(local_config(), inscribed_radius=0.3, footprint=footprint)
    robot = Pose2D(0.0, 0.0, math.pi / 2)  # the long side along y
    hits = [[0.05, 0.45], [0.45, 0.05], [0.05, 0.75]]
    local.update(robot, [Observation((0.0, 0.0), hits, [])])
    costs = local.costmap().cost_at(np.array(hits)).tolist()
    # (0.05, 0.45) lies under the turned footprint, (0.45, 0.05) beside it, (0.05, 0.75) ahead of it.
    assert costs == [0, LETHAL_OBSTACLE, LETHAL_OBSTACLE]


def test_clear_keeps_the_square_around_the_robot_as_clear_costmap_recovery():
    local = LocalCostmap(local_config(obstacle_range=3.0, raytrace_range=3.0), inscribed_radius=0.0)
    near, far = [1.05, 0.05], [1.95, 0.05]  # inside and outside a 3 m square around the robot at the origin
    local.update(Pose2D(0.0, 0.0, 0.0), [Observation((0.0, 0.0), [near, far], [])])

    def marked() -> list[bool]:
        return (local.costmap().cost_at(np.array([near, far])) == LETHAL_OBSTACLE).tolist()

    assert marked() == [True, True]
    local.clear(keep=(0.0, 0.0, 3.0))
    assert marked() == [True, False]
    local.clear()
    assert marked() == [False, False]


def test_a_pass_through_zone_forgets_one_layers_marks_near_a_point_and_marks_none_there_until_it_ends():
    local = LocalCostmap(local_config(obstacle_range=3.0, raytrace_range=3.0), inscribed_radius=0.0)
    robot = Pose2D(0.0, 0.0, 0.0)
    can, far_can, wall = [0.95, 0.05], [1.85, 0.05], [0.95, -0.55]
    cameras = Observation((0.0, 0.0), [can, far_can], [], layer="cameras")
    lidar = Observation((0.0, 0.0), [wall], [], layer="lidar")
    local.update(robot, [cameras, lidar])

    def marked() -> list[bool]:
        return (local.costmap().cost_at(np.array([can, far_can, wall])) == LETHAL_OBSTACLE).tolist()

    assert marked() == [True, True, True]
    local.pass_through("cameras", 0.0, 0.0, 1.5)
    assert local.pass_zone == ("cameras", 0.0, 0.0, 1.5)
    assert marked() == [False, True, True]  # the lidar's mark inside the zone stays
    hits = np.concatenate([o.points for o in local.last_observations if o.layer == "cameras"])
    np.testing.assert_allclose(hits, [far_can])  # the planner's overlay does not see it either
    local.update(robot, [cameras, lidar])
    assert marked() == [False, True, True]  # seen again, not marked inside the zone
    local.end_pass_through()
    assert marked() == [False, True, True]  # back only when seen again
    local.update(robot, [cameras, lidar])
    assert marked() == [True, True, True]
    with pytest.raises(ValueError, match="radius"):
        local.pass_through("cameras", 0.0, 0.0, math.nan)
