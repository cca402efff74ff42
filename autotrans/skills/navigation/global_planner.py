"""The global planner: navfn's traversal costs on the global costmap, searched by Dijkstra.

Written here after ROS navfn (``navfn.cpp``, ``navfn_ros.cpp``); the search itself is scipy's
compiled Dijkstra (``scipy.sparse.csgraph.dijkstra``), since a heap in pure Python is far too slow
on a million cells.

- **Traversal cost** (navfn's ``setCostmap``): a cell of costmap value ``c < 253`` costs
  ``int(neutral_cost + cost_factor * c)`` (50 + 0.8 c, truncated as navfn's integer cells are),
  capped at 253; 253 and 254 are impassable; NO_INFORMATION costs 253 with ``allow_unknown``, else it
  is impassable. navfn's forced obstacle border is not copied: the grid's edge bounds the search anyway.
- **Search**: Dijkstra from the start cell over the 8-connected grid. A step between neighbours costs
  its length in cells times the mean of the two cells' costs (the convention of scikit-image's
  ``MCP_Geometric``), so a path's cost does not depend on its direction. navfn instead propagates a
  4-neighbour wavefront with a quadratic (Eikonal-like) interpolation; the 8-connected graph is the
  exact-optimum stand-in that a compiled library offers, and its optimum can be checked against any
  other Dijkstra. The graph of a costmap is built once (vectorised, without the impassable cells) and
  kept for the next plans on the same costs.
- **Start and goal**: off the map, or on a lethal cell, is a :class:`PlanningError`. As navfn's
  ``clearRobotCell``, the start cell itself is passable whatever its inflated cost (a robot whose centre
  lies in the inscribed band may still leave it if a neighbour is passable). A goal on an impassable or
  unreachable cell is an error unless ``default_tolerance`` > 0, when the path ends at the reachable
  cell nearest the goal within that square (navfn's ``makePlan``).
- **Path**: the cells back from the goal along Dijkstra's predecessors (the discrete steepest descent
  of its cost-to-come), smoothed by a moving average of ``smoothing_cells`` (a smoothed point that would
  fall on an impassable cell keeps its cell's centre), the exact start and goal at the ends, and
  points inserted so none are more than ``max_point_gap`` apart.
"""

from __future__ import annotations

import enum
import hashlib
import math
import time
from dataclasses import dataclass

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from autotrans.config import GlobalPlannerConfig
from autotrans.interfaces import Pose2D
from autotrans.skills.navigation.grid import INSCRIBED_INFLATED_OBSTACLE, LETHAL_OBSTACLE, NO_INFORMATION, Costmap

#: navfn's highest passable cell cost (COST_OBS - 1); 254 (COST_OBS) is impassable.
HIGHEST_PASSABLE_COST = 253.0

#: The 8 neighbours' (row, col) offsets.
NEIGHBOURS = ((-1, -1), (-1, 0), (-1, 1), (0, -1), (0, 1), (1, -1), (1, 0), (1, 1))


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
    """

    def __init__(self, code: PlanningErrorCode, message: str) -> None:
        self.code = code
        self.message = message
        super().__init__(message)


@dataclass(frozen=True)
class GlobalPath:
    """A global plan.

    Attributes:
        points: (N, 2) world points, start first, goal last, at most ``max_point_gap`` apart.
        length: the polyline's length (m).
        cost: the optimal path's cost in navfn units (cells crossed times their traversal cost).
        planning_time_s: wall time of the planning call (s), graph building included when it was needed.
    """

    points: np.ndarray
    length: float
    cost: float
    planning_time_s: float


def traversal_costs(costs: np.ndarray, config: GlobalPlannerConfig) -> np.ndarray:
    """The navfn per-cell cost for each costmap value; ``inf`` for impassable cells."""
    values = np.asarray(costs)
    cell = np.floor(config.neutral_cost + config.cost_factor * values.astype(float))
    cell = np.minimum(cell, HIGHEST_PASSABLE_COST)
    cell[values >= INSCRIBED_INFLATED_OBSTACLE] = np.inf
    if config.allow_unknown:
        cell[values == NO_INFORMATION] = HIGHEST_PASSABLE_COST
    return cell


@dataclass(frozen=True)
class _Graph:
    """The 8-connected graph over a costmap's passable cells (start cell forced passable)."""

    matrix: csr_matrix
    node_of_cell: np.ndarray  # (H*W,) node index per cell, -1 when impassable
    cell_of_node: np.ndarray  # (nodes,) flat cell index per node


def _build_graph(cell_cost: np.ndarray) -> _Graph:
    height, width = cell_cost.shape
    passable = np.isfinite(cell_cost).ravel()
    node_of_cell = np.full(height * width, -1, dtype=np.int64)
    cell_of_node = np.flatnonzero(passable)
    count = len(cell_of_node)
    node_of_cell[cell_of_node] = np.arange(count)
    # Neighbours are looked up in grids padded by one impassable cell, so none falls off the edge; only
    # steps between passable cells become edges (Dijkstra's time grows with the edges it relaxes).
    padded_width = width + 2
    padded_cost = np.pad(cell_cost, 1, constant_values=np.inf).ravel()
    padded_node = np.pad(node_of_cell.reshape(height, width), 1, constant_values=-1).ravel()
    rows, cols = np.divmod(cell_of_node, width)
    padded_index = (rows + 1) * padded_width + (cols + 1)
    offsets = np.array([dr * padded_width + dc for dr, dc in NEIGHBOURS])
    half_lengths = np.array([0.5 * math.hypot(dr, dc) for dr, dc in NEIGHBOURS])
    neighbours = padded_index[:, None] + offsets[None, :]
    targets = padded_node[neighbours]
    valid = targets >= 0
    weights = half_lengths[None, :] * (cell_cost.ravel()[cell_of_node][:, None] + padded_cost[neighbours])
    indptr = np.zeros(count + 1, dtype=np.int64)
    np.cumsum(valid.sum(axis=1), out=indptr[1:])
    matrix = csr_matrix((weights[valid], targets[valid].astype(np.int32), indptr), shape=(count, count))
    return _Graph(matrix, node_of_cell, cell_of_node)


class _GraphCache:
    """The graph of the last costmaps planned on, keyed by their costs' digest and the cost model."""

    def __init__(self, size: int) -> None:
        self._size = size
        self._entries: dict[tuple[object, ...], _Graph] = {}

    def clear(self) -> None:
        self._entries.clear()

    def get(self, cell_cost: np.ndarray, key: tuple[object, ...]) -> _Graph:
        graph = self._entries.pop(key, None)
        if graph is None:
            graph = _build_graph(cell_cost)
        self._entries[key] = graph  # most recent last
        while len(self._entries) > self._size:
            self._entries.pop(next(iter(self._entries)))
        return graph


# The global costmap changes rarely (it is the static map): keep the graph of the last one (a 1000 x 1000
# grid's graph holds about 80 MB).
_GRAPHS = _GraphCache(size=1)


def clear_graph_cache() -> None:
    """Forget the kept search graph, so the next plan builds its own (as a first plan on a new map does)."""
    _GRAPHS.clear()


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
    forced_start = None
    if not np.isfinite(cell_cost[start_cell]):
        # navfn's clearRobotCell: the robot's own cell is passable, even in the inscribed band.
        cell_cost[start_cell] = HIGHEST_PASSABLE_COST
        forced_start = start_cell
    digest = hashlib.blake2b(np.ascontiguousarray(costmap.costs).tobytes(), digest_size=16).digest()
    key = (costmap.costs.shape, digest, config.neutral_cost, config.cost_factor, config.allow_unknown, forced_start)
    graph = _GRAPHS.get(cell_cost, key)
    width = costmap.geometry.width
    source = int(graph.node_of_cell[start_cell[0] * width + start_cell[1]])
    distances, predecessors, _ = dijkstra(graph.matrix, indices=source, return_predecessors=True, min_only=True)
    end_node = _reached_goal(costmap, goal, goal_cell, graph, distances, config)
    nodes = [end_node]
    while nodes[-1] != source:
        nodes.append(int(predecessors[nodes[-1]]))
    cells = graph.cell_of_node[np.array(nodes[::-1])]
    rows, cols = np.divmod(cells, width)
    points = _path_points(costmap, cell_cost, rows, cols, start, config)
    if end_node == graph.node_of_cell[goal_cell[0] * width + goal_cell[1]]:
        # The exact goal ends the path (its own cell's centre is within half a cell of it).
        points = np.vstack([points, [goal.x, goal.y]]) if len(points) == 1 else points
        points[-1] = (goal.x, goal.y)
    points = _densify(points, config.max_point_gap)
    length = float(np.hypot(*np.diff(points, axis=0).T).sum()) if len(points) > 1 else 0.0
    return GlobalPath(points, length, float(distances[end_node]), time.perf_counter() - began)


def _reached_goal(
    costmap: Costmap,
    goal: Pose2D,
    goal_cell: tuple[int, int],
    graph: _Graph,
    distances: np.ndarray,
    config: GlobalPlannerConfig,
) -> int:
    """The node the path ends at: the goal's, or with a tolerance the reachable one nearest the goal."""
    width = costmap.geometry.width
    goal_node = int(graph.node_of_cell[goal_cell[0] * width + goal_cell[1]])
    if goal_node >= 0 and np.isfinite(distances[goal_node]):
        return goal_node
    if config.default_tolerance > 0.0:
        reach = math.ceil(config.default_tolerance / costmap.geometry.resolution)
        rows, cols = np.mgrid[
            max(0, goal_cell[0] - reach) : min(costmap.geometry.height, goal_cell[0] + reach + 1),
            max(0, goal_cell[1] - reach) : min(width, goal_cell[1] + reach + 1),
        ]
        nodes = graph.node_of_cell[(rows * width + cols).ravel()]
        ok = nodes >= 0
        ok[ok] = np.isfinite(distances[nodes[ok]])
        if ok.any():
            centres = costmap.geometry.cell_to_world(rows.ravel()[ok], cols.ravel()[ok])
            nearest = int(np.argmin(np.hypot(centres[:, 0] - goal.x, centres[:, 1] - goal.y)))
            return int(nodes[ok][nearest])
    raise PlanningError(
        PlanningErrorCode.NO_PATH,
        f"no path to the goal ({goal.x:g}, {goal.y:g}): obstacles or their inscribed bands cut it off from the start",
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
