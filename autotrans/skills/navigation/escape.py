"""A way out of an enclosed start: plan through the low obstacles around the robot when nothing else leaves.

Ours, after Nav2's ClearCostmapAroundRobot (which forgets the marks within a reset distance of the robot).
A robot that worked at a pile stands among its objects; the cameras mark them in their own obstacle layer and
their inscribed bands enclose its start, so the planner finds no way out (the session-7 campaign's drop legs:
NO_PLAN with 0 plans). ROS navfn frees only the robot's own cell. These objects lie below the lidar's plane:
light things a 280 kg base pushes aside. When a goal's plan fails with "no path" and nothing farther than the
radius from the start is reachable (the start is enclosed, not the goal cut off), the cameras' marks within
the radius of the start become a pass-through zone of the local costmap for the rest of that goal
(forgotten, and not marked again there), and the plan is tried once more. What the lidar sees and the static
map always count; a new goal ends the zone.

With ``navigation_escape.last_resort`` the same zone is move_base's last resort
(:meth:`EscapingPlanner.open_zone`) when its recoveries are spent on a goal whose start was not enclosed for
the planner but is for the controller (every trajectory, turn and back-up out of it touches a mark), while the
robot is still within the radius of where it stood when the goal's first plan was asked for: a robot stopped
in front of a low obstacle on its way keeps it. Off by default: the cameras cannot tell a kerb (static, not in
the prior map) from a lying tool.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol

from autotrans.interfaces import Pose2D


class PassThroughCostmap(Protocol):
    """The local costmap's pass-through zone (see :class:`~autotrans.skills.navigation.costmap.LocalCostmap`)."""

    def pass_through(self, layer: str, x: float, y: float, radius: float) -> None:
        """Forget ``layer``'s marks within ``radius`` of (x, y) and mark none there until the zone ends."""
        ...

    def end_pass_through(self) -> None:
        """End the zone."""
        ...


class EscapingPlanner:
    """A planner that, when no path leaves the start, opens a pass-through zone around it and tries again.

    Args:
        plan: plans from a start to a goal on the current costmaps; raises ``no_path`` (or another exception)
            when it cannot.
        is_enclosed: whether an exception raised by ``plan`` says that no path leaves the start (given the
            exception and the radius).
        local: the local costmap whose layer is passed through.
        layer: the obstacle layer of the low obstacles (the cameras').
        radius: the zone's radius around the start (m).
    """

    def __init__(
        self,
        plan: Callable[[Pose2D, Pose2D], object],
        is_enclosed: Callable[[Exception, float], bool],
        local: PassThroughCostmap,
        layer: str,
        radius: float,
    ) -> None:
        self._plan = plan
        self._is_enclosed = is_enclosed
        self._local = local
        self._layer = layer
        self._radius = radius
        self._escaped_for: Pose2D | None = None
        self._goal: Pose2D | None = None
        self._goal_start: Pose2D | None = None  # where the robot stood when the goal's first plan was asked for
        self.escapes = 0
        """How many zones were opened (one at most per goal)."""

    def __call__(self, start: Pose2D, goal: Pose2D) -> object:
        """The plan from ``start`` to ``goal``, through the zone when the start is enclosed (once per goal)."""
        if self._goal != goal:
            self._goal, self._goal_start = goal, start
        if self._escaped_for is not None and self._escaped_for != goal:
            self._local.end_pass_through()  # the zone was for leaving the last goal's start
            self._escaped_for = None
        try:
            return self._plan(start, goal)
        except Exception as error:
            if self._escaped_for is not None or not self._is_enclosed(error, self._radius):
                raise
        self.open_zone(start, goal)
        return self._plan(start, goal)

    def open_zone(self, start: Pose2D, goal: Pose2D) -> bool:
        """Open the pass-through zone around ``start`` for ``goal``.

        False (nothing opened) when one is open for it already, or when ``start`` lies farther than the radius
        from where the robot stood when the goal's first plan was asked for.
        """
        if self._escaped_for == goal:
            return False
        began = self._goal_start if self._goal == goal else None
        if began is not None and began.distance_to(start) > self._radius:
            return False
        self._local.pass_through(self._layer, start.x, start.y, self._radius)
        self._escaped_for = goal
        self.escapes += 1
        return True
