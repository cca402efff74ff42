"""How to arrive at a goal beside an obstacle: a staging pose and a straight drive in, and goals moved clear.

The robot works 1.35 m from the centre of the pile or the bin it faces, and its base (1.52 x 1.38 m) has a
circumscribed radius of 1.03 m: at the goal it cannot turn in place without sweeping a corner into what it
works at. navfn's plan carries no heading, so the local planner arrives along whatever direction the path
ends in and then turns in place to the goal's heading (TrajectoryPlannerROS's rotateToGoal); next to the
pile or the bin that turn collides, the controller fails, and move_base replans into the same pose (the
campaign's OSCILLATING aborts). Nav2's docking server solves the same problem by navigating to a *staging
pose* in front of the dock, where the robot can turn, and driving the last part straight; this module
chooses such a staging pose on the planning costmap:

- :func:`choose_approach` first checks the goal itself: when the footprint at the goal's pose overlaps an
  obstacle seen now (a pile object rolled out), the goal moves back along its heading, in steps, to the
  nearest pose that is clear (as the trial chooses the work poses, backing off along the approach).
- When the base can turn at every heading at the goal, nothing more is needed: the plan goes to the goal.
- Otherwise the staging pose lies behind the goal along its heading, the nearest (in steps) where the base can
  turn at every heading and from which the straight drive to the goal, facing along it, stays clear. The
  plan is then the global planner's path to the staging pose followed by that straight segment; the
  executive follows the first leg to the staging pose with the goal's heading, then the second.
- When there is no such staging pose either (the goal wedged between the bin and a wall behind it), the goal
  turns about the point it faces (``facing_distance`` ahead: where the robot works at the pile or the bin),
  in steps either way, to the nearest heading where the above works: the robot still works facing that
  point, from another side.

The checks test the base's footprint polygon, grown by a padding, over its whole area (points on a grid of
the costmap's resolution inside it) against the costmap's cells of ``collision_cost`` or more; unknown cells
do not count (the lidar sees nothing behind the robot). Written for autotrans; no library plans approaches on
a costmap.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from autotrans.config import GoalApproachConfig
from autotrans.interfaces import Pose2D
from autotrans.skills.navigation.executive import densify, footprint_hits
from autotrans.skills.navigation.grid import LETHAL_OBSTACLE, Costmap, inside_convex


@dataclass(frozen=True)
class Approach:
    """Where the plan ends and how it gets there.

    Attributes:
        goal: the pose the plan ends at: the goal asked for, or that goal moved back along its heading.
        staging: where the straight drive to ``goal`` begins (facing along it); None: plan straight to ``goal``.
        moved: how far ``goal`` lies behind the goal asked for (m).
    """

    goal: Pose2D
    staging: Pose2D | None
    moved: float


def grown_polygon(polygon: np.ndarray, padding: float) -> np.ndarray:
    """A convex polygon (counter-clockwise) with every edge moved outward by ``padding``."""
    corners = np.asarray(polygon, dtype=float).reshape(-1, 2)
    if padding <= 0.0:
        return corners
    edges = np.roll(corners, -1, axis=0) - corners
    normals = np.column_stack([edges[:, 1], -edges[:, 0]]) / np.hypot(edges[:, 0], edges[:, 1])[:, None]
    before = np.roll(normals, 1, axis=0)  # the normal of the edge that ends at each corner
    # The corner moves where both offset edges meet: along the normals' sum, by padding / cos(half the turn).
    return np.asarray(corners + padding * (before + normals) / (1.0 + np.sum(before * normals, axis=1))[:, None])


def footprint_points(polygon: np.ndarray, spacing: float) -> np.ndarray:
    """Points covering a convex polygon (base frame): its outline every ``spacing`` and a grid inside."""
    corners = np.asarray(polygon, dtype=float).reshape(-1, 2)
    low, high = corners.min(axis=0), corners.max(axis=0)
    xs = np.arange(low[0], high[0] + 1e-9, spacing)
    ys = np.arange(low[1], high[1] + 1e-9, spacing)
    grid = np.array(np.meshgrid(xs, ys)).reshape(2, -1).T
    return np.vstack([grid[inside_convex(grid, corners)], densify(np.vstack([corners, corners[:1]]), spacing)])


def _counter_clockwise(polygon: np.ndarray) -> np.ndarray:
    corners = np.asarray(polygon, dtype=float).reshape(-1, 2)
    area2 = float(np.sum(corners[:, 0] * np.roll(corners[:, 1], -1) - np.roll(corners[:, 0], -1) * corners[:, 1]))
    return corners if area2 > 0.0 else corners[::-1].copy()


class ApproachChooser:
    """Chooses goals and staging poses on a costmap for one footprint (see the module docstring).

    Args:
        footprint: (K, 2) the base's convex footprint polygon in its frame.
        config: the approach's parameters.
        collision_cost: a footprint point on a cell of this cost or more collides (unknown cells do not).
    """

    def __init__(
        self, footprint: np.ndarray, config: GoalApproachConfig, collision_cost: int = LETHAL_OBSTACLE
    ) -> None:
        self.config = config
        self.polygon = grown_polygon(_counter_clockwise(footprint), config.footprint_padding)
        self.collision_cost = collision_cost
        count = max(1, math.ceil(2.0 * math.pi / config.turn_check_step))
        self.turn_headings = np.arange(count) * (2.0 * math.pi / count)
        self._points: dict[float, np.ndarray] = {}

    def _points_for(self, resolution: float) -> np.ndarray:
        if resolution not in self._points:
            self._points[resolution] = footprint_points(self.polygon, resolution)
        return self._points[resolution]

    def collides(self, costmap: Costmap, x: np.ndarray, y: np.ndarray, yaw: np.ndarray) -> np.ndarray:
        """(P,) whether the footprint at each pose (x, y, yaw) covers a cell of ``collision_cost`` or more."""
        return footprint_hits(costmap, self._points_for(costmap.geometry.resolution), x, y, yaw, self.collision_cost)

    def can_turn(self, costmap: Costmap, x: float, y: float) -> bool:
        """Whether the base can turn in place at (x, y) through every heading."""
        n = len(self.turn_headings)
        return not bool(self.collides(costmap, np.full(n, x), np.full(n, y), self.turn_headings).any())

    def choose(self, costmap: Costmap, goal: Pose2D) -> Approach:
        """The goal to plan to and the staging pose before it (see the module docstring)."""
        cfg = self.config
        first, works = self._at_heading(costmap, goal)
        if works or cfg.max_facing_turn_deg <= 0.0:
            return first
        # Neither a turn nor a staged approach at the goal's heading: turn the goal about the point it faces.
        ahead_x = goal.x + cfg.facing_distance * math.cos(goal.yaw)
        ahead_y = goal.y + cfg.facing_distance * math.sin(goal.yaw)
        step = math.radians(cfg.facing_turn_step_deg)
        for k in range(1, int(math.floor(math.radians(cfg.max_facing_turn_deg) / step + 1e-9)) + 1):
            for turn in (k * step, -k * step):
                yaw = goal.yaw + turn
                c, s = math.cos(yaw), math.sin(yaw)
                turned = Pose2D(ahead_x - cfg.facing_distance * c, ahead_y - cfg.facing_distance * s, yaw)
                chosen, works = self._at_heading(costmap, turned)
                if works:
                    return chosen
        return first

    def _at_heading(self, costmap: Costmap, goal: Pose2D) -> tuple[Approach, bool]:
        """The approach to ``goal`` at its own heading, and whether it works.

        The goal moves back to the nearest clear pose; it works when the base can turn there (no staging
        pose) or a staging pose behind it can be driven from straight in. It does not work when no pose within
        the back-off is clear (the goal is kept) or no staging pose is found.
        """
        cfg = self.config
        c, s = math.cos(goal.yaw), math.sin(goal.yaw)
        backs = np.arange(0.0, cfg.max_goal_backoff + 1e-9, cfg.goal_backoff_step)
        blocked = self.collides(costmap, goal.x - backs * c, goal.y - backs * s, np.full(len(backs), goal.yaw))
        if blocked.all():
            return Approach(goal, None, 0.0), False
        moved = float(backs[int(np.argmin(blocked))])
        end = Pose2D(goal.x - moved * c, goal.y - moved * s, goal.yaw)
        if self.can_turn(costmap, end.x, end.y):
            return Approach(end, None, moved), True
        step = costmap.geometry.resolution
        distance = cfg.staging_step
        while distance <= cfg.max_staging_distance + 1e-9:
            staging = Pose2D(end.x - distance * c, end.y - distance * s, goal.yaw)
            along = np.arange(0.0, distance + 1e-9, step)
            heading = np.full(len(along), goal.yaw)
            straight_clear = not bool(
                self.collides(costmap, staging.x + along * c, staging.y + along * s, heading).any()
            )
            if straight_clear and self.can_turn(costmap, staging.x, staging.y):
                return Approach(end, staging, moved), True
            distance += cfg.staging_step
        return Approach(end, None, moved), False
