"""The global planner: navfn's traversal costs on the global costmap, the cheapest path found by A*.

Written here after ROS navfn (``navfn.cpp``, ``navfn_ros.cpp``); the search is
:mod:`~autotrans.skills.navigation.grid_search`'s compiled A*.

- **Traversal cost** (navfn's ``setCostmap``): a cell of costmap value ``c < 253`` costs
  ``int(neutral_cost + cost_factor * c)`` (50 + 0.8 c, truncated as navfn's integer cells are),
  capped at 253; 253 and 254 are impassable; NO_INFORMATION costs 253 with ``allow_unknown``, else it
  is impassable. navfn's forced obstacle border is not copied: the grid's edge bounds the search anyway.
- **Search**: the cheapest path over the 8-connected grid. A step between neighbours costs
  its length in cells times the mean of the two cells' costs (the convention of scikit-image's
  ``MCP_Geometric``), so a path's cost does not depend on its direction. navfn instead propagates a
  4-neighbour wavefront with a quadratic (Eikonal-like) interpolation; the 8-connected grid gives an
  exact optimum that can be checked against any other Dijkstra. The paper's planner is Dijkstra's: A*
  with a consistent heuristic returns the same optimal cost while settling only the cells it needs
  (a plan on a million cells in tens of milliseconds instead of hundreds).
- **Start and goal**: off the map, or on a lethal cell, is a :class:`PlanningError`. As navfn's
  ``clearRobotCell``, the start cell itself is passable whatever its inflated cost (a robot whose centre
  lies in the inscribed band may still leave it if a neighbour is passable). A goal on an impassable or
  unreachable cell is an error unless ``default_tolerance`` > 0, when the path ends at the reachable
  cell nearest the goal within that square (navfn's ``makePlan``).
- **Path**: the cells back from the goal along the search's predecessors (a cheapest path), smoothed
  by a moving average of ``smoothing_cells`` (a smoothed point that would fall on an impassable cell
  keeps its cell's centre), the exact start and goal at the ends, and points inserted so none are more
  than ``max_point_gap`` apart.
"""

from __future__ import annotations

import enum
import math
import time
from dataclasses import dataclass

import numpy as np

from autotrans.config import GlobalPlannerConfig
from autotrans.interfaces import Pose2D
from autotrans.skills.navigation.grid import INSCRIBED_INFLATED_OBSTACLE, LETHAL_OBSTACLE, NO_INFORMATION, Costmap
from autotrans.skills.navigation.grid_search import shortest_paths

#: navfn's highest passable cell cost (COST_OBS - 1); 254 (COST_OBS) is impassable.
HIGHEST_PASSABLE_COST = 253.0


class PlanningErrorCode(enum.IntEnum):
    """Why no global path: the start or goal off the map or in an obstacle, or no way between them."""

    START_OFF_MAP = 1
    GOAL_OFF_MAP = 2
    START_IN_OBSTACLE = 3
    GOAL_IN_OBSTACLE = 4
    NO_PATH = 5


class PlanningError(Exception):
    """No global path, with its machine-readable code.

    Args:
        code: why.
        message: one line for a person.
        reach: with NO_PATH, how far (m) the farthest cell reachable from the start lies from it (a start the
            obstacles around it enclose reaches little); None otherwise.
    """

    def __init__(self, code: PlanningErrorCode, message: str, reach: float | None = None) -> None:
        self.code = code
        self.message = message
        self.reach = reach
        super().__init__(message)


@dataclass(frozen=True)
class GlobalPath:
    """A global plan.

    Attributes:
        points: (N, 2) world points, start first, goal last, at most ``max_point_gap`` apart.
        length: the polyline's length (m).
        cost: the optimal path's cost in navfn units (cells crossed times their traversal cost).
        planning_time_s: wall time of the planning call (s).
        staging_index: with a staged approach, the index of the point where the straight drive in begins
            (the executive follows the path to it first, arriving with the goal's heading); None without.
        end: the pose the path ends at, when it is not the goal asked for (moved clear of an obstacle).
    """

    points: np.ndarray
    length: float
    cost: float
    planning_time_s: float
    staging_index: int | None = None
    end: Pose2D | None = None


def traversal_costs(costs: np.ndarray, config: GlobalPlannerConfig) -> np.ndarray:
    """The navfn per-cell cost for each costmap value; ``inf`` for impassable cells."""
    values = np.arange(256)
    # One entry per costmap value (costs are uint8): a table look-up is several times faster on a
    # million cells than the arithmetic per cell.
    table = np.minimum(np.floor(config.neutral_cost + config.cost_factor * values.astype(float)), HIGHEST_PASSABLE_COST)
    table[values >= INSCRIBED_INFLATED_OBSTACLE] = np.inf
    if config.allow_unknown:
        table[NO_INFORMATION] = HIGHEST_PASSABLE_COST
    return table[np.asarray(costs, dtype=np.uint8)]


def _cell_of(costmap: Costmap, pose: Pose2D) -> tuple[int, int] | None:
    rows, cols = costmap.geometry.world_to_cell(np.array([[pose.x, pose.y]]))
    if not costmap.geometry.contains(rows, cols)[0]:
        return None
    return int(rows[0]), int(cols[0])


def _span(costmap: Costmap, axis: int) -> str:
    """The map's extent along a world axis, e.g. ``-10..9.2``."""
    geometry = costmap.geometry
    corners = geometry.cell_to_world(
        np.array([0, 0, geometry.height - 1, geometry.height - 1]),
        np.array([0, geometry.width - 1, 0, geometry.width - 1]),
    )
    half = geometry.resolution / 2.0
    return f"{corners[:, axis].min() - half:g}..{corners[:, axis].max() + half:g}"


def _check_ends(costmap: Costmap, start: Pose2D, goal: Pose2D) -> tuple[tuple[int, int], tuple[int, int]]:
    extent = f"the map (x {_span(costmap, 0)}, y {_span(costmap, 1)} m)"
    start_cell, goal_cell = _cell_of(costmap, start), _cell_of(costmap, goal)
    if start_cell is None:
        raise PlanningError(PlanningErrorCode.START_OFF_MAP, f"the start ({start.x:g}, {start.y:g}) lies off {extent}")
    if goal_cell is None:
        raise PlanningError(PlanningErrorCode.GOAL_OFF_MAP, f"the goal ({goal.x:g}, {goal.y:g}) lies off {extent}")
    if costmap.costs[start_cell] == LETHAL_OBSTACLE:
        raise PlanningError(
            PlanningErrorCode.START_IN_OBSTACLE, f"the start ({start.x:g}, {start.y:g}) lies in an obstacle"
        )
    return start_cell, goal_cell


def plan_path(costmap: Costmap, start: Pose2D, goal: Pose2D, config: GlobalPlannerConfig) -> GlobalPath:
    """The cheapest path from ``start`` to ``goal`` on the global costmap (see the module's docstring).

    Raises:
        PlanningError: start or goal off the map or in an obstacle, or no path between them.
    """
    began = time.perf_counter()
    start_cell, goal_cell = _check_ends(costmap, start, goal)
    cell_cost = traversal_costs(costmap.costs, config)
    if not np.isfinite(cell_cost[goal_cell]) and config.default_tolerance <= 0.0:
        what = "an obstacle" if costmap.costs[goal_cell] == LETHAL_OBSTACLE else "an obstacle's inscribed band"
        if costmap.costs[goal_cell] == NO_INFORMATION:
            what = "unknown space (the planner's allow_unknown is off)"
        raise PlanningError(PlanningErrorCode.GOAL_IN_OBSTACLE, f"the goal ({goal.x:g}, {goal.y:g}) lies in {what}")
    if not np.isfinite(cell_cost[start_cell]):
        # navfn's clearRobotCell: the robot's own cell is passable, even in the inscribed band.
        cell_cost[start_cell] = HIGHEST_PASSABLE_COST
    search = shortest_paths(cell_cost, start_cell, goal_cell)
    width = costmap.geometry.width
    goal_index = goal_cell[0] * width + goal_cell[1]
    end_cell = _reached_goal(costmap, start_cell, goal, goal_cell, search.cost_to_come, config)
    rows, cols = np.divmod(search.path_to(end_cell), width)
    points = _path_points(costmap, cell_cost, rows, cols, start, config)
    if end_cell == goal_index:
        # The exact goal ends the path (its own cell's centre is within half a cell of it).
        points = np.vstack([points, [goal.x, goal.y]]) if len(points) == 1 else points
        points[-1] = (goal.x, goal.y)
    points = _densify(points, config.max_point_gap)
    length = float(np.hypot(*np.diff(points, axis=0).T).sum()) if len(points) > 1 else 0.0
    return GlobalPath(points, length, float(search.cost_to_come[end_cell]), time.perf_counter() - began)


def with_straight_end(path: GlobalPath, staging: Pose2D, goal: Pose2D, config: GlobalPlannerConfig) -> GlobalPath:
    """``path`` (which ends at ``staging``) followed by the straight drive from ``staging`` to ``goal``."""
    segment = _densify(np.array([[staging.x, staging.y], [goal.x, goal.y]]), config.max_point_gap)
    points = np.vstack([path.points, segment[1:]])
    length = path.length + float(np.hypot(goal.x - staging.x, goal.y - staging.y))
    return GlobalPath(points, length, path.cost, path.planning_time_s, len(path.points) - 1, goal)


def _reached_goal(
    costmap: Costmap,
    start_cell: tuple[int, int],
    goal: Pose2D,
    goal_cell: tuple[int, int],
    cost_to_come: np.ndarray,
    config: GlobalPlannerConfig,
) -> int:
    """The flat cell the path ends at: the goal's, or with a tolerance the reachable one nearest the goal.

    When the goal was not reached the search settled every reachable cell, so their costs are final.
    """
    width = costmap.geometry.width
    goal_index = goal_cell[0] * width + goal_cell[1]
    if np.isfinite(cost_to_come[goal_index]):
        return goal_index
    if config.default_tolerance > 0.0:
        reach = math.ceil(config.default_tolerance / costmap.geometry.resolution)
        rows, cols = np.mgrid[
            max(0, goal_cell[0] - reach) : min(costmap.geometry.height, goal_cell[0] + reach + 1),
            max(0, goal_cell[1] - reach) : min(width, goal_cell[1] + reach + 1),
        ]
        cells = (rows * width + cols).ravel()
        ok = np.isfinite(cost_to_come[cells])
        if ok.any():
            centres = costmap.geometry.cell_to_world(rows.ravel()[ok], cols.ravel()[ok])
            nearest = int(np.argmin(np.hypot(centres[:, 0] - goal.x, centres[:, 1] - goal.y)))
            return int(cells[ok][nearest])
    reached_rows, reached_cols = np.divmod(np.flatnonzero(np.isfinite(cost_to_come)), width)
    farthest = np.hypot(reached_rows - start_cell[0], reached_cols - start_cell[1]).max()
    start_reach = float(farthest) * costmap.geometry.resolution
    raise PlanningError(
        PlanningErrorCode.NO_PATH,
        f"no path to the goal ({goal.x:g}, {goal.y:g}): obstacles or their inscribed bands cut it off from the start "
        f"(reachable within {start_reach:.1f} m of it)",
        start_reach,
    )


def _path_points(
    costmap: Costmap,
    cell_cost: np.ndarray,
    rows: np.ndarray,
    cols: np.ndarray,
    start: Pose2D,
    config: GlobalPlannerConfig,
) -> np.ndarray:
    """The cell path as world points, smoothed where that stays on passable cells, starting at ``start``."""
    centres = costmap.geometry.cell_to_world(rows, cols)
    centres[0] = (start.x, start.y)
    window = min(config.smoothing_cells, len(centres))
    if window < 3:
        return centres
    half = window // 2
    padded = np.concatenate([np.repeat(centres[:1], half, axis=0), centres, np.repeat(centres[-1:], half, axis=0)])
    kernel = np.ones(2 * half + 1) / (2 * half + 1)
    smooth = np.column_stack([np.convolve(padded[:, k], kernel, mode="valid") for k in (0, 1)])
    smooth_rows, smooth_cols = costmap.geometry.world_to_cell(smooth)
    inside = costmap.geometry.contains(smooth_rows, smooth_cols)
    ok = inside.copy()
    ok[inside] = np.isfinite(cell_cost[smooth_rows[inside], smooth_cols[inside]])
    smooth[~ok] = centres[~ok]
    smooth[0], smooth[-1] = centres[0], centres[-1]
    return smooth


def _densify(points: np.ndarray, max_gap: float) -> np.ndarray:
    """Insert evenly spaced points on every segment longer than ``max_gap``."""
    if len(points) < 2:
        return points
    gaps = np.hypot(*np.diff(points, axis=0).T)
    pieces = np.maximum(1, np.ceil(gaps / max_gap - 1e-9)).astype(int)
    if (pieces == 1).all():
        return points
    parts = [points[:1]]
    for a, b, n in zip(points[:-1], points[1:], pieces, strict=True):
        fractions = np.arange(1, n + 1)[:, None] / n
        parts.append(a + fractions * (b - a))
    return np.concatenate(parts)
