"""The navigation stack built from the real parts: costmaps, global planner, AMCL, local planner, readjust.

:func:`build_navigation_stack` is the one place that knows the concrete classes; everything else
sees them through the Protocols of :mod:`~autotrans.skills.navigation.executive` and
:mod:`~autotrans.skills.navigation.navigation_stack`. The parts' modules are
imported here and nowhere else in the stack.
"""

from __future__ import annotations

import dataclasses
import math
import time
from typing import Any

import numpy as np

from autotrans.config import Config
from autotrans.interfaces import LaserScan, PointCloud, Pose2D, Robot
from autotrans.skills.navigation import amcl, approach, escape, local_planner, readjust
from autotrans.skills.navigation import costmap as costmaps
from autotrans.skills.navigation import global_planner as planner_module
from autotrans.skills.navigation.executive import (
    BackUpSettings,
    MoveBase,
    NavigationError,
    PlanFailure,
    PlannedPath,
    StallSettings,
)
from autotrans.skills.navigation.grid import OccupancyGrid
from autotrans.skills.navigation.navigation_stack import CAMERA_LAYER, NavigationParts, NavigationStack, ObstacleOverlay
from autotrans.skills.perception import cloud_to_scan as to_scan

#: The global planner's PlanningErrorCode names, as the executive's codes.
PLANNING_CODES = {
    "START_OFF_MAP": NavigationError.START_OFF_MAP,
    "GOAL_OFF_MAP": NavigationError.GOAL_OFF_MAP,
    "START_IN_OBSTACLE": NavigationError.START_IN_OBSTACLE,
    "GOAL_IN_OBSTACLE": NavigationError.GOAL_IN_OBSTACLE,
    "NO_PATH": NavigationError.NO_PLAN,
}


def target_disc(goal: Pose2D, facing_distance: float, radius: float, spacing: float) -> np.ndarray:
    """(N, 2) points filling a disc of ``radius`` centred ``facing_distance`` ahead of ``goal``, ``spacing`` apart.

    The target a pick or drop goal faces (the pile, the bin), as if the cameras saw it (see WorkTargetConfig).
    """
    centre = np.array([goal.x + facing_distance * math.cos(goal.yaw), goal.y + facing_distance * math.sin(goal.yaw)])
    offsets = np.arange(-radius, radius + 1e-9, spacing)
    grid = np.array(np.meshgrid(offsets, offsets)).reshape(2, -1).T
    return np.asarray(centre + grid[np.hypot(grid[:, 0], grid[:, 1]) <= radius + 1e-9])


def build_navigation_stack(
    robot: Robot, grid: OccupancyGrid, config: Config, rng: np.random.Generator
) -> NavigationStack:
    """The navigation stack of ``robot`` on the prior map ``grid`` (localisation not yet initialised).

    Args:
        robot: the robot's devices.
        grid: the prior map.
        config: the run's configuration.
        rng: the localiser's random source.
    """
    global_config = config.global_costmap
    planner_config = config.global_planner
    readjust_config = config.readjust
    scan_config = config.cloud_to_scan

    length, width = config.robot.base_size[0], config.robot.base_size[1]
    footprint = costmaps.footprint_polygon(length, width)
    inscribed = float(costmaps.inscribed_radius(footprint))
    static = costmaps.global_costmap(grid, global_config, inscribed)
    local = costmaps.LocalCostmap(
        config.local_costmap,
        inscribed,
        static_map=grid,
        static_lethal_threshold=global_config.lethal_threshold,
        footprint=footprint,  # costmap_2d's footprint_clearing_enabled (default true): the robot's own cells are free
    )

    def reinflate(lethal: np.ndarray) -> np.ndarray:
        return np.asarray(
            costmaps.inflate(
                lethal, static.geometry, inscribed, global_config.inflation_radius, global_config.cost_scaling_factor
            )
        )

    overlay = ObstacleOverlay(static, reinflate, global_config.obstacle_range, global_config.static_tolerance)

    chooser = approach.ApproachChooser(footprint, config.goal_approach)

    target_config = config.work_target
    expected: dict[str, str | None] = {"target": None}

    def expect_target(target: str | None) -> None:
        expected["target"] = target if target_config.anticipate else None

    def expected_observations(goal: Pose2D) -> list[costmaps.Observation]:
        target = expected["target"]
        if target is None:
            return []
        disc = target_disc(
            goal, config.goal_approach.facing_distance, target_config.disc_radius, static.geometry.resolution
        )
        centre = (float(disc[:, 0].mean()), float(disc[:, 1].mean())) if len(disc) else (goal.x, goal.y)
        return [costmaps.Observation(origin=centre, points=disc, clear_to=disc)]

    def attempt(start: Pose2D, goal: Pose2D) -> PlannedPath:
        costmap = overlay.costmap(local.costmap(), [*local.last_observations, *expected_observations(goal)])
        if not config.goal_approach.enabled:
            return planner_module.plan_path(costmap, start, goal, planner_config)
        began = time.perf_counter()
        chosen = chooser.choose(costmap, goal)
        if chosen.staging is not None:
            try:
                to_staging = planner_module.plan_path(costmap, start, chosen.staging, planner_config)
                staged = planner_module.with_straight_end(to_staging, chosen.staging, chosen.goal, planner_config)
                return dataclasses.replace(staged, planning_time_s=time.perf_counter() - began)
            except planner_module.PlanningError:
                pass  # no way to the staging pose: plan to the goal itself
        path = planner_module.plan_path(costmap, start, chosen.goal, planner_config)
        end = chosen.goal if chosen.moved > 0.0 else None
        return dataclasses.replace(path, end=end, planning_time_s=time.perf_counter() - began)

    escape_config = config.navigation_escape
    # Only the cameras' own layer holds nothing but low obstacles; shared with the lidar's, it holds walls too.
    planner: Any = attempt
    last_resort = None
    if escape_config.pass_through and config.low_obstacles.camera_obstacle_layer:
        planner = escape.EscapingPlanner(
            attempt,
            lambda error, radius: (
                isinstance(error, planner_module.PlanningError)
                and error.code == planner_module.PlanningErrorCode.NO_PATH
                and error.reach is not None
                and error.reach <= radius
            ),
            local,
            CAMERA_LAYER,
            escape_config.radius,
        )
        last_resort = planner.open_zone if escape_config.last_resort else None

    def plan(start: Pose2D, goal: Pose2D) -> PlannedPath:
        try:
            path: PlannedPath = planner(start, goal)
        except planner_module.PlanningError as error:
            raise PlanFailure(PLANNING_CODES.get(error.code.name, NavigationError.NO_PLAN), error.message) from None
        return path

    period = 1.0 / config.engine.tick_rate_hz
    local_config = config.local_planner
    controller = local_planner.TrajectoryRollout(
        local_config,
        footprint,
        period,
        config.base,
        slow_final_approach=config.rollout_extras.slow_near_goal,
        keep_start_clearance=config.rollout_extras.keep_start_clearance,
    )
    recovery_config = config.navigation_recovery
    low = config.low_obstacles
    # RotateRecovery turns within the local planner's in-place limits (it reads them from its namespace).
    move_base = MoveBase(
        plan,
        controller,
        local,
        config.move_base,
        footprint,
        max_rotation_speed=min(local_config.max_vel_theta, config.base.max_angular),
        rotation_acceleration=config.base.angular_acceleration,
        min_rotation_speed=local_config.min_in_place_vel_theta,
        collision_cost=local_config.lethal_cost_threshold,
        path_clearance=max(inscribed - config.move_base.blocked_path_tolerance, 0.0),
        max_controller_replans=recovery_config.max_controller_replans,
        back_up=BackUpSettings(
            recovery_config.backup_distance,
            recovery_config.backup_speed,
            recovery_config.backup_timeout_s,
            config.local_costmap.window_resolution,
        )
        if recovery_config.back_up
        else None,
        stall=StallSettings(
            low.stall_timeout_s, low.stall_command_linear, low.stall_command_angular, low.stall_fraction
        )
        if low.stall_timeout_s > 0.0
        else None,
        last_resort=last_resort,
    )

    def cloud_to_scan(cloud: PointCloud) -> LaserScan:
        scan: LaserScan = to_scan.cloud_to_scan(cloud, scan_config)
        return scan

    def mean_distance(scan: LaserScan, origin: tuple[float, float]) -> float:
        return float(readjust.mean_scan_distance(scan, origin))

    def make_readjuster(target: str) -> Any:
        # The rule is the same toward the objects and toward the bin (the paper); the target names what is seen.
        return readjust.BaseReadjuster(readjust_config)

    parts = NavigationParts(
        localiser=amcl.ParticleFilter(grid, config.amcl, rng),
        local_costmap=local,
        move_base=move_base,
        cloud_to_scan=cloud_to_scan,
        mean_distance=mean_distance,
        make_readjuster=make_readjuster,
        make_observation=costmaps.Observation,
        expect_target=expect_target,
    )
    return NavigationStack(robot, parts, config)
