"""Shortest paths on an 8-connected grid of cell costs: A* toward one goal, or Dijkstra over every cell.

Written here, compiled with numba: scipy's compiled Dijkstra (``scipy.sparse.csgraph``) has no target and
no heuristic, so it settles every cell of the map (150-450 ms on a million cells on 2 cores) and needs a
sparse graph of the grid built first (about 1 s and 80 MB); no maintained Python library searches a grid
of navfn costs toward a goal. A* with a consistent heuristic returns Dijkstra's optimum (the same cost;
among equally cheap paths possibly another one), settling only the cells whose cost-to-come plus
heuristic is below the goal's cost.

The cost model is the global planner's: a step between neighbours costs its length in cells times the
mean of the two cells' costs; an infinite cell is impassable. The heuristic is the octile distance (the
shortest 8-connected length) times the cheapest finite cell cost, a lower bound of every step's cost per
cell of length, hence admissible and consistent.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

_SQRT2 = math.sqrt(2.0)


@dataclass(frozen=True)
class SearchResult:
    """The cost-to-come and the predecessor of every cell the search settled.

    Attributes:
        cost_to_come: (H*W,) the cheapest cost from the start; ``inf`` where the search did not settle the
            cell (unreachable, or not needed to reach the goal).
        predecessor: (H*W,) the previous cell on that cheapest path; -1 for the start and unsettled cells.
        settled: how many cells the search settled (its work).
    """

    cost_to_come: np.ndarray
    predecessor: np.ndarray
    settled: int

    def path_to(self, cell: int) -> np.ndarray:
        """The flat cell indices from the start to ``cell`` (which must be settled)."""
        cells = [cell]
        while self.predecessor[cells[-1]] >= 0:
            cells.append(int(self.predecessor[cells[-1]]))
        return np.array(cells[::-1], dtype=np.int64)


def shortest_paths(cell_cost: np.ndarray, start: tuple[int, int], goal: tuple[int, int] | None) -> SearchResult:
    """Search the grid from ``start``: A* until ``goal`` is settled, or Dijkstra over every cell when None.

    Args:
        cell_cost: (H, W) per-cell costs, positive; ``inf`` for impassable cells. The start cell must be finite.
        start: the start cell (row, col).
        goal: the goal cell (row, col), or None to settle every reachable cell.

    Returns:
        The settled cells' costs and predecessors. When the goal is unreachable, A* has settled every
        reachable cell, as Dijkstra would.
    """
    height, width = cell_cost.shape
    # A border of impassable cells: every neighbour of a grid cell is then a fixed index offset away,
    # with no bounds check in the search's inner loop.
    padded = np.pad(np.asarray(cell_cost, dtype=np.float64), 1, constant_values=np.inf)
    # The heuristic's scale: the cheapest cell cost bounds every step's cost per unit of length (the
    # minimum is finite: the start cell is).
    scale = float(padded.min()) if goal is not None else 0.0
    padded_width = width + 2
    goal_index = -1 if goal is None else (goal[0] + 1) * padded_width + goal[1] + 1
    start_index = (start[0] + 1) * padded_width + start[1] + 1
    cost, previous, settled = _search(padded, start_index, goal_index, scale)
    # Back from the padded grid to the caller's.
    inner = cost.reshape(height + 2, padded_width)[1:-1, 1:-1].ravel()
    before = previous.reshape(height + 2, padded_width)[1:-1, 1:-1].ravel().astype(np.int64)
    known = before >= 0
    rows, cols = np.divmod(before[known], padded_width)
    before[known] = (rows - 1) * width + cols - 1
    return SearchResult(inner, before, int(settled))


@numba.njit(cache=True, nogil=True, inline="always")
def _before(key_a: float, tie_a: float, key_b: float, tie_b: float) -> bool:
    return key_a < key_b or (key_a == key_b and tie_a < tie_b)


@numba.njit(cache=True, nogil=True)
def _sift_up(heap: np.ndarray, keys: np.ndarray, ties: np.ndarray, place: np.ndarray, at: int) -> None:
    # The keys live in the heap's own order (not indexed by cell), so sifting reads neighbouring memory.
    node, key, tie = heap[at], keys[at], ties[at]
    while at > 0:
        parent = (at - 1) // 2
        if not _before(key, tie, keys[parent], ties[parent]):
            break
        heap[at], keys[at], ties[at] = heap[parent], keys[parent], ties[parent]
        place[heap[at]] = at
        at = parent
    heap[at], keys[at], ties[at] = node, key, tie
    place[node] = at


@numba.njit(cache=True, nogil=True)
def _pop(heap: np.ndarray, keys: np.ndarray, ties: np.ndarray, place: np.ndarray, size: int) -> int:
    top = heap[0]
    place[top] = -2  # settled
    size -= 1
    if size == 0:
        return top
    node, key, tie = heap[size], keys[size], ties[size]
    at = 0
    while True:
        child = 2 * at + 1
        if child >= size:
            break
        right = child + 1
        if right < size and _before(keys[right], ties[right], keys[child], ties[child]):
            child = right
        if not _before(keys[child], ties[child], key, tie):
            break
        heap[at], keys[at], ties[at] = heap[child], keys[child], ties[child]
        place[heap[at]] = at
        at = child
    heap[at], keys[at], ties[at] = node, key, tie
    place[node] = at
    return top


@numba.njit(cache=True, nogil=True)
def _search(costs: np.ndarray, start: int, goal: int, scale: float) -> tuple[np.ndarray, np.ndarray, int]:
    # ``costs`` has an impassable border, so the 8 neighbours of a settled cell are always inside.
    width = costs.shape[1]
    count = costs.size
    flat = costs.ravel()
    cost_to_come = np.full(count, np.inf)
    predecessor = np.full(count, -1, dtype=np.int32)
    place = np.full(count, -1, dtype=np.int32)  # index in the heap; -1 never seen, -2 settled
    heap = np.empty(count, dtype=np.int32)
    keys = np.empty(count)  # per heap slot: cost-to-come + heuristic
    ties = np.empty(count)  # per heap slot: the heuristic; among equal keys the cell nearer the goal first
    goal_row, goal_col = (goal // width, goal % width) if goal >= 0 else (0, 0)
    d_rows = np.array([-1, -1, -1, 0, 0, 1, 1, 1])
    d_cols = np.array([-1, 0, 1, -1, 1, -1, 0, 1])
    offsets = d_rows * width + d_cols
    lengths = np.array([_SQRT2, 1.0, _SQRT2, 1.0, 1.0, _SQRT2, 1.0, _SQRT2])
    cost_to_come[start] = 0.0
    keys[0] = 0.0
    ties[0] = 0.0
    heap[0] = start
    place[start] = 0
    size = 1
    settled = 0
    while size > 0:
        node = _pop(heap, keys, ties, place, size)
        size -= 1
        settled += 1
        if node == goal:
            break
        row, col = node // width, node % width
        here = flat[node]
        base = cost_to_come[node]
        for k in range(8):
            neighbour = node + offsets[k]
            there = flat[neighbour]
            if place[neighbour] == -2 or not there < np.inf:
                continue
            candidate = base + lengths[k] * 0.5 * (here + there)
            if candidate < cost_to_come[neighbour]:
                cost_to_come[neighbour] = candidate
                predecessor[neighbour] = node
                heuristic = 0.0
                if scale > 0.0:
                    dr, dc = abs(row + d_rows[k] - goal_row), abs(col + d_cols[k] - goal_col)
                    heuristic = scale * (max(dr, dc) - min(dr, dc) + _SQRT2 * min(dr, dc))
                at = place[neighbour]
                if at == -1:
                    at = size
                    heap[at] = neighbour
                    size += 1
                keys[at] = candidate + heuristic
                ties[at] = heuristic
                _sift_up(heap, keys, ties, place, at)
    # Cells still in the heap have a cost-to-come that is not yet the cheapest: report only settled cells.
    for index in range(count):
        if place[index] != -2:
            cost_to_come[index] = np.inf
            predecessor[index] = -1
    return cost_to_come, predecessor, settled
