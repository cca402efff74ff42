"""The approach to a goal beside an obstacle: goals moved clear, staging poses where the base can turn."""

from __future__ import annotations

import math

import numpy as np
import pytest

from autotrans.config import GlobalPlannerConfig, GoalApproachConfig
from autotrans.interfaces import Pose2D
from autotrans.skills.navigation.approach import ApproachChooser, footprint_points, grown_polygon
from autotrans.skills.navigation.global_planner import plan_path, with_straight_end
from autotrans.skills.navigation.grid import LETHAL_OBSTACLE, NO_INFORMATION, Costmap, GridGeometry

FOOTPRINT = np.array([[0.76, 0.69], [-0.76, 0.69], [-0.76, -0.69], [0.76, -0.69]])  # the Warthog's


def costmap_with_box(x0: float, y0: float, x1: float, y1: float) -> Costmap:
    """A 12 x 12 m free map at 0.05 m around the origin, with one lethal box."""
    geometry = GridGeometry(240, 240, 0.05, Pose2D(-6.0, -6.0, 0.0))
    rows, cols = np.indices(geometry.shape)
    centres = geometry.cell_to_world(rows.ravel(), cols.ravel())
    inside = (centres[:, 0] >= x0) & (centres[:, 0] <= x1) & (centres[:, 1] >= y0) & (centres[:, 1] <= y1)
    costs = np.zeros(geometry.shape, dtype=np.uint8)
    costs.ravel()[inside] = LETHAL_OBSTACLE
    return Costmap(geometry, costs)


def test_a_grown_rectangle_moves_each_edge_out_by_the_padding():
    grown = grown_polygon(FOOTPRINT, 0.1)  # counter-clockwise
    assert np.abs(grown).max(axis=0) == pytest.approx([0.86, 0.79])


def test_footprint_points_cover_the_polygon_inside_and_on_its_outline():
    points = footprint_points(FOOTPRINT, 0.05)
    assert points[:, 0].min() == pytest.approx(-0.76) and points[:, 0].max() == pytest.approx(0.76)
    assert (np.abs(points) <= [0.76 + 1e-9, 0.69 + 1e-9]).all()
    assert len(points) > (1.52 / 0.05) * (1.38 / 0.05) * 0.9  # the inside, not the outline only


def test_a_goal_in_open_space_is_planned_to_directly():
    chooser = ApproachChooser(FOOTPRINT, GoalApproachConfig())
    chosen = chooser.choose(costmap_with_box(4.0, 4.0, 4.5, 4.5), Pose2D(0.0, 0.0, 0.3))
    assert chosen.staging is None and chosen.moved == 0.0 and chosen.goal == Pose2D(0.0, 0.0, 0.3)


def test_a_goal_facing_a_bin_gets_a_staging_pose_behind_it_where_the_base_can_turn():
    # A 0.6 m bin centred 1.35 m ahead of the goal (as the trial's drop goal): the turn at the goal would hit it.
    costmap = costmap_with_box(1.05, -0.3, 1.65, 0.3)
    chooser = ApproachChooser(FOOTPRINT, GoalApproachConfig())
    goal = Pose2D(0.0, 0.0, 0.0)
    assert chooser.collides(costmap, [0.0], [0.0], [0.0]).tolist() == [False]  # the goal itself is clear
    assert not chooser.can_turn(costmap, 0.0, 0.0)
    chosen = chooser.choose(costmap, goal)
    assert chosen.goal == goal and chosen.staging is not None
    assert chosen.staging.y == pytest.approx(0.0) and chosen.staging.yaw == 0.0
    assert -1.0 <= chosen.staging.x < 0.0  # the nearest step behind the goal that is clear
    assert chooser.can_turn(costmap, chosen.staging.x, chosen.staging.y)
    assert not chooser.can_turn(costmap, chosen.staging.x + 0.25, chosen.staging.y)


def test_a_goal_whose_footprint_covers_an_obstacle_moves_back_along_its_heading_to_the_nearest_clear_pose():
    costmap = costmap_with_box(0.6, -0.1, 0.8, 0.1)  # an object under the goal's front edge
    chosen = ApproachChooser(FOOTPRINT, GoalApproachConfig()).choose(costmap, Pose2D(0.0, 0.0, 0.0))
    # Back until the grown front edge (0.90 m ahead) clears the box's near side (its cells from 0.575 m).
    assert 0.3 <= chosen.moved <= 0.4 and chosen.goal.x == pytest.approx(-chosen.moved)
    assert chosen.goal.yaw == 0.0


def test_unknown_cells_do_not_block_the_turn():
    costmap = costmap_with_box(1.05, -0.3, 1.65, 0.3)
    costs = costmap.costs.copy()
    costs[costs == LETHAL_OBSTACLE] = NO_INFORMATION
    chooser = ApproachChooser(FOOTPRINT, GoalApproachConfig())
    assert chooser.can_turn(Costmap(costmap.geometry, costs), 0.0, 0.0)


def test_a_staged_path_ends_with_the_straight_drive_and_marks_where_it_begins():
    costmap = costmap_with_box(4.0, 4.0, 4.5, 4.5)
    config = GlobalPlannerConfig()
    staging, goal = Pose2D(-1.0, 2.0, 0.0), Pose2D(0.0, 2.0, 0.0)
    first = plan_path(costmap, Pose2D(-3.0, -3.0, 0.0), staging, config)
    path = with_straight_end(first, staging, goal, config)
    assert path.staging_index == len(first.points) - 1
    assert path.points[path.staging_index] == pytest.approx([-1.0, 2.0])
    assert path.points[-1] == pytest.approx([0.0, 2.0]) and path.end == goal
    assert np.allclose(path.points[path.staging_index :, 1], 2.0)
    assert path.length == pytest.approx(first.length + 1.0)
    assert np.hypot(*np.diff(path.points, axis=0).T).max() <= config.max_point_gap + 1e-9


def test_a_goal_wedged_between_a_bin_and_a_wall_behind_it_turns_about_the_bin_to_a_side_that_has_an_approach():
    # The bin 1.35 m ahead (east), a wall 0.34 m behind the goal's back edge: no turn, no staging pose behind.
    costmap = costmap_with_box(1.05, -0.3, 1.65, 0.3)
    costs = costmap.costs.copy()
    wall = costmap_with_box(-1.2, -1.5, -1.1, 1.5).costs
    costs[wall == LETHAL_OBSTACLE] = LETHAL_OBSTACLE
    costmap = Costmap(costmap.geometry, costs)
    goal = Pose2D(0.0, 0.0, 0.0)
    chooser = ApproachChooser(FOOTPRINT, GoalApproachConfig())
    chosen = chooser.choose(costmap, goal)
    assert chosen.staging is not None and chosen.goal.yaw != 0.0
    # Still facing the bin from 1.35 m.
    ahead = (chosen.goal.x + 1.35 * math.cos(chosen.goal.yaw), chosen.goal.y + 1.35 * math.sin(chosen.goal.yaw))
    assert ahead == pytest.approx((1.35, 0.0), abs=1e-9)
    assert abs(chosen.goal.yaw) <= math.radians(120.0) + 1e-9
    # Without the turn about the bin there is no approach that works.
    kept = ApproachChooser(FOOTPRINT, GoalApproachConfig(max_facing_turn_deg=0.0)).choose(costmap, goal)
    assert kept.staging is None and kept.goal == goal


def test_a_goal_facing_its_target_disc_is_approached_staged_from_the_first_plan_without_moving():
    from autotrans.config import WorkTargetConfig
    from autotrans.skills.navigation.assembly import target_disc

    goal = Pose2D(0.0, 0.0, 0.3)
    config = GoalApproachConfig()
    disc = target_disc(goal, config.facing_distance, WorkTargetConfig().disc_radius, 0.05)
    centre = np.array([config.facing_distance * math.cos(0.3), config.facing_distance * math.sin(0.3)])
    assert np.hypot(*(disc - centre).T).max() <= WorkTargetConfig().disc_radius + 1e-9 and len(disc) > 100
    free = costmap_with_box(5.0, 5.0, 5.1, 5.1)
    chooser = ApproachChooser(FOOTPRINT, config)
    assert chooser.choose(free, goal).staging is None  # nothing seen: the base turns at the goal
    rows, cols = free.geometry.world_to_cell(disc)
    costs = free.costs.copy()
    costs[rows, cols] = LETHAL_OBSTACLE
    chosen = chooser.choose(Costmap(free.geometry, costs), goal)
    # The disc keeps clear of the footprint at the goal (not moved) but bars the turn there: a staged approach.
    assert chosen.moved == 0.0 and chosen.goal == goal and chosen.staging is not None
    assert chosen.staging.yaw == goal.yaw and chosen.staging.distance_to(goal) <= config.max_staging_distance
