"""Planar grids in the world: the geometry of a map's cells, and occupancy grids as ROS keeps them.

Every navigation skill works on these: the map (``nav_msgs/OccupancyGrid``), the global and local
costmaps, the likelihood field of the localiser. A grid's data is indexed ``[row, col]``: ``row``
counts cells along the grid's y axis and ``col`` along its x axis, from the corner at ``origin``
(ROS stores the same cells row-major, ``data[row * width + col]``). The origin is the pose of
cell (0, 0)'s outer corner in the world frame, with the yaw map_server allows.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from autotrans.interfaces import Pose2D

#: ROS occupancy values: -1 unknown, 0 free ... 100 occupied.
UNKNOWN = -1
FREE = 0
OCCUPIED = 100


@dataclass(frozen=True)
class GridGeometry:
    """Where a grid's cells lie in the world.

    Attributes:
        width: cells along the grid's x axis (columns).
        height: cells along the grid's y axis (rows).
        resolution: the side of one square cell, in metres.
        origin: the world pose of the outer corner of cell (0, 0); the grid's x axis points along its yaw.
    """

    width: int
    height: int
    resolution: float
    origin: Pose2D = Pose2D(0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        if self.width < 1 or self.height < 1:
            raise ValueError(f"a grid needs at least one cell, not {self.width} x {self.height}")
        if not (math.isfinite(self.resolution) and self.resolution > 0.0):
            raise ValueError(f"grid resolution must be a positive number of metres, not {self.resolution}")

    @property
    def shape(self) -> tuple[int, int]:
        """(rows, columns), the shape of the grid's data."""
        return (self.height, self.width)

    def world_to_grid(self, xy: np.ndarray) -> np.ndarray:
        """(N, 2) world points to (N, 2) continuous grid coordinates (x, y) in metres from the origin corner."""
        points = np.asarray(xy, dtype=float).reshape(-1, 2)
        c, s = math.cos(self.origin.yaw), math.sin(self.origin.yaw)
        dx, dy = points[:, 0] - self.origin.x, points[:, 1] - self.origin.y
        return np.column_stack([c * dx + s * dy, -s * dx + c * dy])

    def world_to_cell(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The (rows, cols) of the cells holding the world points; may lie outside the grid (see :meth:`contains`)."""
        local = self.world_to_grid(xy)
        cols = np.floor(local[:, 0] / self.resolution).astype(np.int64)
        rows = np.floor(local[:, 1] / self.resolution).astype(np.int64)
        return rows, cols

    def cell_to_world(self, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
        """(N, 2) world positions of the centres of the given cells."""
        gx = (np.asarray(cols, dtype=float).reshape(-1) + 0.5) * self.resolution
        gy = (np.asarray(rows, dtype=float).reshape(-1) + 0.5) * self.resolution
        c, s = math.cos(self.origin.yaw), math.sin(self.origin.yaw)
        return np.column_stack([self.origin.x + c * gx - s * gy, self.origin.y + s * gx + c * gy])

    def contains(self, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
        """Whether each (row, col) is a cell of the grid."""
        rows, cols = np.asarray(rows), np.asarray(cols)
        return np.asarray((rows >= 0) & (rows < self.height) & (cols >= 0) & (cols < self.width))

    def contains_point(self, x: float, y: float) -> bool:
        """Whether the world point (x, y) lies on the grid."""
        rows, cols = self.world_to_cell(np.array([[x, y]]))
        return bool(self.contains(rows, cols)[0])


@dataclass(frozen=True)
class OccupancyGrid:
    """A map as ``nav_msgs/OccupancyGrid``: per cell -1 (unknown) or an occupancy from 0 (free) to 100.

    Attributes:
        geometry: where the cells lie.
        data: (height, width) int8 values, indexed ``[row, col]``.
    """

    geometry: GridGeometry
    data: np.ndarray

    def __post_init__(self) -> None:
        data = np.asarray(self.data)
        if data.shape != self.geometry.shape:
            raise ValueError(f"grid data has shape {data.shape}, but the geometry says {self.geometry.shape}")
        data = data.astype(np.int8, copy=False)
        if ((data < UNKNOWN) | (data > OCCUPIED)).any():
            raise ValueError("occupancy values must be -1 (unknown) or 0..100")
        object.__setattr__(self, "data", data)

    def occupied(self, threshold: int = 65) -> np.ndarray:
        """(height, width) bool: cells at or above ``threshold`` occupancy (map_server's 0.65 by default)."""
        return np.asarray(self.data >= threshold)

    def unknown(self) -> np.ndarray:
        """(height, width) bool: cells of unknown occupancy."""
        return np.asarray(self.data == UNKNOWN)


#: costmap_2d's cost values (cost_values.h): free space, the inscribed band, an obstacle, no information.
FREE_SPACE = 0
INSCRIBED_INFLATED_OBSTACLE = 253
LETHAL_OBSTACLE = 254
NO_INFORMATION = 255


@dataclass(frozen=True)
class Costmap:
    """A costmap as costmap_2d keeps one: per cell a cost from 0 (free) to 254 (lethal), 255 unknown.

    Attributes:
        geometry: where the cells lie.
        costs: (height, width) uint8 costs, indexed ``[row, col]``.
    """

    geometry: GridGeometry
    costs: np.ndarray

    def __post_init__(self) -> None:
        costs = np.asarray(self.costs)
        if costs.shape != self.geometry.shape:
            raise ValueError(f"costs have shape {costs.shape}, but the geometry says {self.geometry.shape}")
        object.__setattr__(self, "costs", costs.astype(np.uint8, copy=False))

    def cost_at(self, xy: np.ndarray) -> np.ndarray:
        """The cost under each (N, 2) world point; NO_INFORMATION off the grid."""
        rows, cols = self.geometry.world_to_cell(xy)
        inside = self.geometry.contains(rows, cols)
        out = np.full(len(rows), NO_INFORMATION, dtype=np.uint8)
        out[inside] = self.costs[rows[inside], cols[inside]]
        return out


def inside_convex(points: np.ndarray, polygon: np.ndarray) -> np.ndarray:
    """(N,) whether each point (N, 2) lies inside or on a convex polygon (K, 2) of either orientation."""
    points = np.asarray(points, dtype=float).reshape(-1, 2)
    starts = np.asarray(polygon, dtype=float).reshape(-1, 2)
    ends = np.roll(starts, -1, axis=0)
    cross = (ends[:, 0] - starts[:, 0])[None, :] * (points[:, 1:2] - starts[None, :, 1]) - (ends[:, 1] - starts[:, 1])[
        None, :
    ] * (points[:, 0:1] - starts[None, :, 0])
    area = float(np.sum(starts[:, 0] * ends[:, 1] - ends[:, 0] * starts[:, 1]))
    return np.asarray((cross * math.copysign(1.0, area) >= 0.0).all(axis=1))
