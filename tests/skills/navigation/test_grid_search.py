"""The grid search: A* gives Dijkstra's optimum, settles less, and its predecessors make that path."""

import math

import numpy as np
import pytest

from autotrans.skills.navigation.grid_search import shortest_paths


def random_costs(rng: np.random.Generator, shape: tuple[int, int], blocked: float) -> np.ndarray:
    costs = rng.integers(50, 254, size=shape).astype(float)
    costs[rng.random(shape) < blocked] = np.inf
    return costs


def step_cost(costs: np.ndarray, a: int, b: int) -> float:
    width = costs.shape[1]
    (ra, ca), (rb, cb) = divmod(a, width), divmod(b, width)
    assert max(abs(ra - rb), abs(ca - cb)) == 1, "a path step is not between neighbours"
    return math.hypot(ra - rb, ca - cb) * 0.5 * (costs[ra, ca] + costs[rb, cb])


@pytest.mark.parametrize("seed", range(6))
def test_astar_reaches_the_goal_at_dijkstras_cost(seed):
    rng = np.random.default_rng(seed)
    costs = random_costs(rng, (40, 55), blocked=0.25)
    costs[0, 0] = costs[39, 54] = 60.0
    every = shortest_paths(costs, (0, 0), None)
    towards = shortest_paths(costs, (0, 0), (39, 54))
    goal = 39 * 55 + 54
    if not np.isfinite(every.cost_to_come[goal]):
        assert not np.isfinite(towards.cost_to_come[goal])
        return
    assert towards.cost_to_come[goal] == pytest.approx(every.cost_to_come[goal], rel=1e-12)
    path = towards.path_to(goal)
    assert path[0] == 0 and path[-1] == goal
    assert np.isfinite(costs.ravel()[path]).all()
    total = sum(step_cost(costs, int(a), int(b)) for a, b in zip(path[:-1], path[1:], strict=True))
    assert total == pytest.approx(towards.cost_to_come[goal], rel=1e-12)


def test_astar_settles_fewer_cells_than_dijkstra_on_an_open_grid():
    costs = np.full((200, 200), 50.0)
    every = shortest_paths(costs, (100, 10), None)
    towards = shortest_paths(costs, (100, 10), (100, 190))
    assert every.settled == costs.size
    assert towards.settled < 0.05 * costs.size
    assert towards.cost_to_come[100 * 200 + 190] == pytest.approx(180 * 50.0)


def test_an_unreachable_goal_settles_every_reachable_cell_at_its_optimum():
    rng = np.random.default_rng(7)
    costs = random_costs(rng, (30, 30), blocked=0.1)
    costs[:, 20] = np.inf  # a wall cuts the goal's side off
    costs[0, 0], costs[29, 29] = 50.0, 50.0
    every = shortest_paths(costs, (0, 0), None)
    towards = shortest_paths(costs, (0, 0), (29, 29))
    assert not np.isfinite(towards.cost_to_come[29 * 30 + 29])
    np.testing.assert_allclose(towards.cost_to_come, every.cost_to_come, rtol=1e-12)
    assert towards.settled == every.settled


def test_unsettled_and_impassable_cells_have_no_cost_and_no_predecessor():
    costs = np.full((50, 50), 50.0)
    costs[10, :] = np.inf
    search = shortest_paths(costs, (0, 0), (5, 5))
    flat = np.isfinite(search.cost_to_come)
    assert flat.sum() == search.settled
    assert (search.predecessor[~flat] == -1).all()
    assert not np.isfinite(search.cost_to_come[10 * 50 : 11 * 50]).any()
