"""The global planner: optimal against an independent Dijkstra, clear of impassable cells, dense, its errors."""

import heapq
import math

import numpy as np
import pytest

from autotrans.config import GlobalCostmapConfig, GlobalPlannerConfig
from autotrans.interfaces import Pose2D
from autotrans.skills.navigation.costmap import global_costmap
from autotrans.skills.navigation.global_planner import (
    PlanningError,
    PlanningErrorCode,
    plan_path,
    traversal_costs,
)
from autotrans.skills.navigation.grid import (
    INSCRIBED_INFLATED_OBSTACLE,
    LETHAL_OBSTACLE,
    NO_INFORMATION,
    Costmap,
    GridGeometry,
    OccupancyGrid,
)


def heap_dijkstra(costs: np.ndarray, start: tuple[int, int], goal: tuple[int, int]) -> float:
    """A plain heapq Dijkstra of the same cost model: navfn cell costs, 8 neighbours, step = length * mean cost."""

    def cell_cost(c: int) -> float:
        if c == NO_INFORMATION:
            return 253.0
        if c >= INSCRIBED_INFLATED_OBSTACLE:
            return math.inf
        return float(min(int(50 + 0.8 * c), 253))

    height, width = costs.shape
    best = {start: 0.0}
    queue = [(0.0, start)]
    while queue:
        d, (r, c) = heapq.heappop(queue)
        if (r, c) == goal:
            return d
        if d > best[(r, c)]:
            continue
        here = cell_cost(int(costs[r, c])) if (r, c) != start else min(cell_cost(int(costs[r, c])), 253.0)
        for dr in (-1, 0, 1):
            for dc in (-1, 0, 1):
                nr, nc = r + dr, c + dc
                if (dr or dc) and 0 <= nr < height and 0 <= nc < width:
                    there = cell_cost(int(costs[nr, nc]))
                    if math.isinf(there):
                        continue
                    nd = d + 0.5 * (here + there) * math.hypot(dr, dc)
                    if nd < best.get((nr, nc), math.inf):
                        best[(nr, nc)] = nd
                        heapq.heappush(queue, (nd, (nr, nc)))
    return math.inf


def random_costmap(rng: np.random.Generator, shape=(30, 40), resolution=0.1) -> Costmap:
    data = np.zeros(shape, dtype=np.int8)
    for _ in range(6):
        r, c = rng.integers(0, shape[0]), rng.integers(0, shape[1])
        data[r : r + rng.integers(1, 8), c : c + rng.integers(1, 8)] = 100
    data[rng.random(shape) < 0.03] = -1
    grid = OccupancyGrid(GridGeometry(shape[1], shape[0], resolution, Pose2D(-1.0, 0.5, 0.0)), data)
    return global_costmap(grid, GlobalCostmapConfig(inflation_radius=0.8, cost_scaling_factor=3.0), 0.15)


def free_cell(rng: np.random.Generator, costmap: Costmap) -> tuple[int, int]:
    rows, cols = np.nonzero(costmap.costs < INSCRIBED_INFLATED_OBSTACLE)
    pick = rng.integers(len(rows))
    return int(rows[pick]), int(cols[pick])


@pytest.mark.parametrize("seed", range(12))
def test_paths_are_optimal_clear_of_obstacles_and_dense(seed):
    rng = np.random.default_rng(seed)
    costmap = random_costmap(rng)
    config = GlobalPlannerConfig()
    start_cell, goal_cell = free_cell(rng, costmap), free_cell(rng, costmap)
    (sx, sy), (gx, gy) = costmap.geometry.cell_to_world(
        np.array([start_cell[0], goal_cell[0]]), np.array([start_cell[1], goal_cell[1]])
    )
    expected = heap_dijkstra(costmap.costs, start_cell, goal_cell)
    if math.isinf(expected):
        with pytest.raises(PlanningError) as caught:
            plan_path(costmap, Pose2D(sx, sy, 0.0), Pose2D(gx, gy, 0.0), config)
        assert caught.value.code == PlanningErrorCode.NO_PATH
        return
    path = plan_path(costmap, Pose2D(sx, sy, 0.0), Pose2D(gx, gy, 0.0), config)
    assert path.cost == pytest.approx(expected, rel=1e-9)
    assert path.points[0].tolist() == pytest.approx([sx, sy]) and path.points[-1].tolist() == pytest.approx([gx, gy])
    gaps = np.hypot(*np.diff(path.points, axis=0).T)
    assert gaps.max(initial=0.0) <= 0.5 + 1e-9
    assert path.length == pytest.approx(gaps.sum())
    under = costmap.cost_at(path.points)
    assert ((under < INSCRIBED_INFLATED_OBSTACLE) | (under == NO_INFORMATION)).all()
    assert path.planning_time_s > 0.0


def test_path_never_crosses_a_wall_and_goes_round_through_the_gap():
    data = np.zeros((40, 40), dtype=np.int8)
    data[:, 20] = 100
    data[35:, 20] = 0  # a gap at the top
    grid = OccupancyGrid(GridGeometry(40, 40, 0.1), data)
    costmap = global_costmap(grid, GlobalCostmapConfig(inflation_radius=0.5), 0.1)
    path = plan_path(costmap, Pose2D(0.5, 0.5, 0.0), Pose2D(3.5, 0.5, 0.0), GlobalPlannerConfig())
    costs = costmap.cost_at(path.points)
    assert (costs < INSCRIBED_INFLATED_OBSTACLE).all()
    assert path.points[:, 1].max() > 3.5  # through the gap
    assert path.length > 6.0


def test_traversal_costs_are_navfns():
    costs = np.array([[0, 1, 100, 252, 253, 254, 255]], dtype=np.uint8)
    cells = traversal_costs(costs, GlobalPlannerConfig())
    assert cells.tolist() == [[50.0, 50.0, 130.0, 251.0, math.inf, math.inf, 253.0]]
    strict = traversal_costs(costs, GlobalPlannerConfig(allow_unknown=False))
    assert math.isinf(strict[0, 6])


def plain(width=20, height=10, resolution=0.1) -> Costmap:
    return Costmap(GridGeometry(width, height, resolution), np.zeros((height, width), dtype=np.uint8))


@pytest.mark.parametrize(
    ("start", "goal", "code"),
    [
        ((-0.5, 0.5), (1.0, 0.5), PlanningErrorCode.START_OFF_MAP),
        ((0.5, 0.5), (1.0, 1.5), PlanningErrorCode.GOAL_OFF_MAP),
        ((0.05, 0.05), (1.0, 0.5), PlanningErrorCode.START_IN_OBSTACLE),
        ((0.5, 0.5), (1.95, 0.95), PlanningErrorCode.GOAL_IN_OBSTACLE),
        ((0.5, 0.5), (1.55, 0.15), PlanningErrorCode.GOAL_IN_OBSTACLE),
    ],
)
def test_error_codes(start, goal, code):
    costmap = plain()
    costmap.costs[0, 0] = LETHAL_OBSTACLE
    costmap.costs[9, 19] = LETHAL_OBSTACLE
    costmap.costs[1, 15] = INSCRIBED_INFLATED_OBSTACLE
    with pytest.raises(PlanningError) as caught:
        plan_path(costmap, Pose2D(*start, 0.0), Pose2D(*goal, 0.0), GlobalPlannerConfig())
    assert caught.value.code == code
    assert caught.value.message and "\n" not in caught.value.message


def test_a_walled_off_goal_is_no_path_and_a_tolerance_ends_nearby():
    costmap = plain()
    costmap.costs[:, 10] = LETHAL_OBSTACLE
    with pytest.raises(PlanningError) as caught:
        plan_path(costmap, Pose2D(0.5, 0.5, 0.0), Pose2D(1.5, 0.5, 0.0), GlobalPlannerConfig())
    assert caught.value.code == PlanningErrorCode.NO_PATH
    # A goal on the wall itself, with a tolerance: the path ends at the nearest reachable cell.
    path = plan_path(
        costmap, Pose2D(0.5, 0.5, 0.0), Pose2D(1.05, 0.55, 0.0), GlobalPlannerConfig(default_tolerance=0.3)
    )
    assert path.points[-1].tolist() == pytest.approx([0.95, 0.55])


def test_start_in_the_inscribed_band_may_leave_it_and_start_equals_goal():
    costmap = plain()
    costmap.costs[5, 5] = INSCRIBED_INFLATED_OBSTACLE
    path = plan_path(costmap, Pose2D(0.55, 0.55, 0.0), Pose2D(1.55, 0.55, 0.0), GlobalPlannerConfig())
    assert path.points[0].tolist() == pytest.approx([0.55, 0.55])
    same = plan_path(costmap, Pose2D(1.52, 0.52, 0.0), Pose2D(1.54, 0.56, 0.0), GlobalPlannerConfig())
    assert same.cost == 0.0 and len(same.points) == 2


def test_coarse_maps_still_give_points_at_most_half_a_metre_apart():
    costmap = plain(width=10, height=10, resolution=1.0)
    path = plan_path(costmap, Pose2D(0.5, 0.5, 0.0), Pose2D(9.5, 6.5, 0.0), GlobalPlannerConfig(smoothing_cells=1))
    assert np.hypot(*np.diff(path.points, axis=0).T).max() <= 0.5 + 1e-9
    assert path.cost == pytest.approx(6 * 50 * math.sqrt(2) + 3 * 50)


def test_a_changed_costmap_is_planned_on_afresh_not_from_the_kept_graph():
    costmap = plain(width=30, height=20)
    start, goal = Pose2D(0.5, 1.0, 0.0), Pose2D(2.5, 1.0, 0.0)
    first = plan_path(costmap, start, goal, GlobalPlannerConfig())
    again = plan_path(costmap, start, goal, GlobalPlannerConfig())
    np.testing.assert_array_equal(first.points, again.points)
    assert first.cost == pytest.approx(20 * 50)
    blocked = Costmap(costmap.geometry, costmap.costs.copy())
    blocked.costs[:15, 15] = LETHAL_OBSTACLE  # a wall across the straight line, open at the top
    detour = plan_path(blocked, start, goal, GlobalPlannerConfig())
    assert detour.cost > first.cost and detour.points[:, 1].max() > 1.5
    assert not (blocked.cost_at(detour.points) == LETHAL_OBSTACLE).any()
    # A cheaper traversal model is a different graph too.
    cheap = plan_path(costmap, start, goal, GlobalPlannerConfig(neutral_cost=10.0))
    assert cheap.cost == pytest.approx(20 * 10)


def test_no_path_says_how_far_the_start_reaches():
    from autotrans.config import GlobalPlannerConfig
    from autotrans.skills.navigation.global_planner import PlanningError, PlanningErrorCode, plan_path
    from autotrans.skills.navigation.grid import LETHAL_OBSTACLE, Costmap, GridGeometry

    costs = np.zeros((40, 40), dtype=np.uint8)
    costs[10:21, 10] = costs[10:21, 20] = costs[10, 10:21] = costs[20, 10:21] = LETHAL_OBSTACLE  # a closed ring
    costmap = Costmap(GridGeometry(40, 40, 0.1, Pose2D(0.0, 0.0, 0.0)), costs)
    with pytest.raises(PlanningError) as enclosed:
        plan_path(costmap, Pose2D(1.55, 1.55, 0.0), Pose2D(3.5, 3.5, 0.0), GlobalPlannerConfig())
    assert enclosed.value.code == PlanningErrorCode.NO_PATH
    assert enclosed.value.reach == pytest.approx(0.4 * math.sqrt(2.0), abs=1e-9)  # the ring's inner corners
    assert "within 0.6 m" in enclosed.value.message
    with pytest.raises(PlanningError) as cut_off:  # the goal inside, the start outside: the start reaches far
        plan_path(costmap, Pose2D(3.5, 3.5, 0.0), Pose2D(1.55, 1.55, 0.0), GlobalPlannerConfig())
    assert cut_off.value.reach is not None and cut_off.value.reach > 3.0
