"""Costmaps as ROS costmap_2d builds them: a static layer, an obstacle layer, an inflation layer.

Written here (no maintained Python library does costmap_2d's layers) after costmap_2d's sources:

- **Cost values** are costmap_2d's (``grid.py``): 0 free, 253 inscribed, 254 lethal, 255 unknown.
- **Inflation** (``inflation_layer.h``, ``computeCost``): with ``d`` the Euclidean distance from a cell
  to the nearest lethal cell, the cost is 254 at ``d = 0``, 253 for ``d <= inscribed_radius``, and
  ``int(252 * exp(-k * (d - inscribed_radius)))`` out to the inflation radius (rounded up to whole
  cells, as costmap_2d's ``cellDistance``); nothing beyond. Layers combine by maximum, except that a
  NO_INFORMATION cell takes an inflated cost only when it is 253 or more (``inflate_unknown`` false).
  costmap_2d grows the distances outward from the obstacles cell by cell; here one exact Euclidean
  distance transform (``scipy.ndimage.distance_transform_edt``) gives them at once.
- **Static layer** (the global costmap): map cells at or above ``lethal_threshold`` are lethal, other
  known cells free (``trinary_costmap``), unknown cells NO_INFORMATION with ``track_unknown`` or free
  without it.
- **Obstacle layer** (the local costmap): per observation, first clear every cell on the Bresenham
  line from the sensor to each ray end (shortened to ``raytrace_range``, clipped to the window; the
  end cell included), then mark each hit nearer than ``obstacle_range``, so a hit stays lethal although
  its own ray cleared it. Marks persist until a ray clears them or :meth:`LocalCostmap.clear`.
  Given the footprint, the cells under the robot are then cleared (costmap_2d's footprint clearing).
- **One obstacle layer per sensor height** (``Observation.layer``): each layer keeps its own marks and a
  layer's rays clear only its own, as a ROS robot configures a laser obstacle layer beside a depth-camera
  (voxel) layer; the master window is lethal where any layer is. The lidar's plane (0.40 m up) passes over
  a can lying on the floor: in one shared layer its rays erase what only the cameras saw once the cameras
  look elsewhere, and the robot turns a corner into it (the campaign's base wedged at the pile).
- **Rolling window**: the local map is a square window whose corner stays on whole cells of the world
  (costmap_2d's ``updateOrigin``), so marks keep their cells while the window moves with the robot;
  marks that leave the window are forgotten. The static map's lethal cells inside the window are added,
  so known walls are there before the sensors see them.

- **Pass-through zone** (ours, after Nav2's ClearCostmapAroundRobot): :meth:`LocalCostmap.pass_through` forgets
  one layer's marks within a radius of a point and marks none there again until :meth:`LocalCostmap.end_pass_through`;
  the hits reported by :attr:`LocalCostmap.last_observations` leave them out too. A robot enclosed by the
  light objects of a pile, which only the cameras see, so drives out through them.

The local inflation radius of the paper (0.5 m) is below the Warthog's inscribed radius (0.69 m):
every inflated local cell is 253 and there is no decaying band, so the local planner must check the
footprint polygon rather than the centre cell.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from autotrans.config import GlobalCostmapConfig, LocalCostmapConfig
from autotrans.interfaces import Pose2D
from autotrans.skills.navigation.grid import (
    FREE_SPACE,
    INSCRIBED_INFLATED_OBSTACLE,
    LETHAL_OBSTACLE,
    NO_INFORMATION,
    OCCUPIED,
    Costmap,
    GridGeometry,
    OccupancyGrid,
    inside_convex,
)


def footprint_polygon(length: float, width: float) -> np.ndarray:
    """The (4, 2) corners of a rectangular footprint centred on the base frame's origin, counter-clockwise.

    Args:
        length: extent along the base's x axis (m).
        width: extent along the base's y axis (m).
    """
    if not (length > 0.0 and width > 0.0):
        raise ValueError(f"a footprint needs a positive length and width, not {length} x {width}")
    half_l, half_w = length / 2.0, width / 2.0
    return np.array([[half_l, half_w], [-half_l, half_w], [-half_l, -half_w], [half_l, -half_w]])


def inscribed_radius(polygon: np.ndarray) -> float:
    """The distance from the base frame's origin to the footprint's nearest edge (costmap_2d's inscribed radius)."""
    corners = np.asarray(polygon, dtype=float).reshape(-1, 2)
    if len(corners) < 3:
        raise ValueError(f"a footprint polygon needs at least 3 corners, not {len(corners)}")
    starts, ends = corners, np.roll(corners, -1, axis=0)
    edges = ends - starts
    lengths_sq = np.maximum((edges**2).sum(axis=1), 1e-18)
    along = np.clip(-(starts * edges).sum(axis=1) / lengths_sq, 0.0, 1.0)
    nearest = starts + along[:, None] * edges
    return float(np.hypot(nearest[:, 0], nearest[:, 1]).min())


def inflate(
    lethal: np.ndarray,
    geometry: GridGeometry,
    inscribed_radius: float,
    inflation_radius: float,
    cost_scaling_factor: float,
) -> np.ndarray:
    """The inflation layer's costs around the ``lethal`` cells (costmap_2d's ``computeCost``), uint8 ``[row, col]``.

    Args:
        lethal: (height, width) bool, the cells holding an obstacle.
        geometry: the grid's geometry (its resolution turns cells into metres).
        inscribed_radius: within this distance of an obstacle (m), 253.
        inflation_radius: beyond this distance (rounded up to whole cells), 0.
        cost_scaling_factor: the decay rate of the cost between the two radii (1/m).
    """
    lethal = np.asarray(lethal, dtype=bool)
    if lethal.shape != geometry.shape:
        raise ValueError(f"lethal cells have shape {lethal.shape}, but the geometry says {geometry.shape}")
    costs = np.zeros(geometry.shape, dtype=np.uint8)
    if not lethal.any():
        return costs
    resolution = geometry.resolution
    cells = np.asarray(ndimage.distance_transform_edt(~lethal), dtype=float)
    distance = cells * resolution
    reach_cells = max(0.0, math.ceil(inflation_radius / resolution - 1e-9))
    band = (cells <= reach_cells) & (distance > inscribed_radius)
    decay = (INSCRIBED_INFLATED_OBSTACLE - 1) * np.exp(-cost_scaling_factor * (distance[band] - inscribed_radius))
    costs[band] = decay.astype(np.uint8)
    costs[(cells <= reach_cells) & (distance <= inscribed_radius)] = INSCRIBED_INFLATED_OBSTACLE
    costs[lethal] = LETHAL_OBSTACLE
    return costs


def combine_with_inflation(base: np.ndarray, inflation: np.ndarray) -> np.ndarray:
    """Lay the inflation layer on ``base`` as costmap_2d does: maximum, but unknown cells yield only to >= 253."""
    unknown = base == NO_INFORMATION
    combined = np.maximum(base, inflation)
    combined[unknown] = np.where(inflation[unknown] >= INSCRIBED_INFLATED_OBSTACLE, inflation[unknown], NO_INFORMATION)
    return combined.astype(np.uint8)


def global_costmap(grid: OccupancyGrid, config: GlobalCostmapConfig, inscribed_radius: float) -> Costmap:
    """The global costmap of a map: its static layer inflated by ``config.inflation_radius``.

    Args:
        grid: the map.
        config: the static and inflation layers' parameters.
        inscribed_radius: the footprint's inscribed radius (m), see :func:`inscribed_radius`.
    """
    lethal = grid.data >= config.lethal_threshold
    static = np.full(grid.geometry.shape, FREE_SPACE, dtype=np.uint8)
    if config.track_unknown:
        static[grid.unknown()] = NO_INFORMATION
    static[lethal] = LETHAL_OBSTACLE
    inflation = inflate(lethal, grid.geometry, inscribed_radius, config.inflation_radius, config.cost_scaling_factor)
    return Costmap(grid.geometry, combine_with_inflation(static, inflation))


@dataclass(frozen=True)
class Observation:
    """What one sensor saw, in the world frame: where it stood, what it hit, where its rays ended.

    Attributes:
        origin: (x, y) of the sensor.
        points: (N, 2) hits, marked as obstacles (those nearer than obstacle_range).
        clear_to: (M, 2) ray ends; the cells from the origin to each (within raytrace_range) are cleared.
            A source that clears along its hits (costmap_2d's ``clearing: true``) lists them here too;
            "no return" beams belong here only when they should clear (costmap_2d's ``inf_is_valid``).
        layer: the obstacle layer it marks and clears (see the module docstring); one per sensor height.
    """

    origin: tuple[float, float]
    points: np.ndarray
    clear_to: np.ndarray
    layer: str = "obstacles"

    def __post_init__(self) -> None:
        object.__setattr__(self, "points", np.asarray(self.points, dtype=float).reshape(-1, 2))
        object.__setattr__(self, "clear_to", np.asarray(self.clear_to, dtype=float).reshape(-1, 2))
        object.__setattr__(self, "origin", (float(self.origin[0]), float(self.origin[1])))


def bresenham_cells(start: np.ndarray, ends: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The cells of the lines from one cell to many, both ends included, as flat (cols, rows) arrays.

    Each line steps one cell along its major axis at a time and takes the minor coordinate nearest the
    exact line (Bresenham's choice, computed in integers for all lines at once).

    Args:
        start: (col, row) of the first cell of every line.
        ends: (M, 2) integer (col, row) of the last cells.
    """
    ends = np.asarray(ends, dtype=np.int64).reshape(-1, 2)
    x0, y0 = int(start[0]), int(start[1])
    dx, dy = ends[:, 0] - x0, ends[:, 1] - y0
    steps = np.maximum(np.abs(dx), np.abs(dy))
    counts = steps + 1
    ray = np.repeat(np.arange(len(ends)), counts)
    first = np.cumsum(counts) - counts
    t = np.arange(counts.sum()) - np.repeat(first, counts)
    n = np.maximum(steps[ray], 1)

    def along(delta: np.ndarray) -> np.ndarray:
        # round(t * delta / n) with halves away from zero, in integers.
        magnitude = (2 * t * np.abs(delta[ray]) + n) // (2 * n)
        return np.sign(delta[ray]) * magnitude

    return x0 + along(dx), y0 + along(dy)


class LocalCostmap:
    """The local costmap: a rolling window centred on the robot with an obstacle layer, static walls and inflation.

    The window is axis-aligned in the world frame and its corner lies on whole cells; until the first
    :meth:`update` it is centred on the world's origin.

    Args:
        config: window size and resolution, ranges, inflation.
        inscribed_radius: the footprint's inscribed radius (m).
        static_map: optional map whose lethal cells (at or above ``static_lethal_threshold``) are laid into
            the window, so known walls show before they are seen.
        static_lethal_threshold: map occupancy counted as lethal (ROS static layer's lethal_cost_threshold).
        footprint: optional (K, 2) convex footprint polygon in the base frame; the marks under it are
            cleared after each update (costmap_2d's footprint_clearing_enabled).
    """

    def __init__(
        self,
        config: LocalCostmapConfig,
        inscribed_radius: float,
        static_map: OccupancyGrid | None = None,
        static_lethal_threshold: int = OCCUPIED,
        footprint: np.ndarray | None = None,
    ) -> None:
        self._config = config
        self._inscribed_radius = inscribed_radius
        self._static_map = static_map
        self._static_lethal = None if static_map is None else static_map.data >= static_lethal_threshold
        self._resolution = config.window_resolution
        self._cells = max(1, round(config.window_size / self._resolution))
        self._layers: dict[str, np.ndarray] = {}  # each obstacle layer's marks
        self._corner = self._corner_for(Pose2D(0.0, 0.0, 0.0))  # (col, row) of the window's corner in world cells
        self._footprint = None if footprint is None else np.asarray(footprint, dtype=float).reshape(-1, 2)
        self._costmap: Costmap | None = None
        self._observations: tuple[Observation, ...] = ()
        self._pass_zone: tuple[str, float, float, float] | None = None  # (layer, x, y, radius)

    @property
    def geometry(self) -> GridGeometry:
        """Where the window lies now."""
        origin = Pose2D(self._corner[0] * self._resolution, self._corner[1] * self._resolution, 0.0)
        return GridGeometry(self._cells, self._cells, self._resolution, origin)

    def _corner_for(self, pose: Pose2D) -> tuple[int, int]:
        half = self._cells * self._resolution / 2.0
        return (math.floor((pose.x - half) / self._resolution), math.floor((pose.y - half) / self._resolution))

    def _move_to(self, pose: Pose2D) -> None:
        corner = self._corner_for(pose)
        shift_col, shift_row = corner[0] - self._corner[0], corner[1] - self._corner[1]
        if shift_col == 0 and shift_row == 0:
            return
        n = self._cells
        # A cell keeps its world position: new index = old index - shift.
        old_rows = slice(max(0, shift_row), min(n, n + shift_row))
        new_rows = slice(max(0, -shift_row), min(n, n - shift_row))
        old_cols = slice(max(0, shift_col), min(n, n + shift_col))
        new_cols = slice(max(0, -shift_col), min(n, n - shift_col))
        for name, marked in self._layers.items():
            moved = np.zeros_like(marked)
            if old_rows.start < old_rows.stop and old_cols.start < old_cols.stop:
                moved[new_rows, new_cols] = marked[old_rows, old_cols]
            self._layers[name] = moved
        self._corner = corner

    def _clip_rays(self, origin: np.ndarray, ends: np.ndarray) -> np.ndarray:
        """Ray ends shortened to raytrace_range and to the window (costmap_2d's raytraceFreespace)."""
        delta = ends - origin
        length = np.hypot(delta[:, 0], delta[:, 1])
        scale = np.minimum(1.0, self._config.raytrace_range / np.maximum(length, 1e-12))
        geometry = self.geometry
        low = np.array([geometry.origin.x, geometry.origin.y])
        high = low + self._cells * self._resolution - 1e-6 * self._resolution
        for axis in (0, 1):
            d = delta[:, axis]
            with np.errstate(divide="ignore", invalid="ignore"):
                to_high = np.where(d > 0, (high[axis] - origin[axis]) / d, np.inf)
                to_low = np.where(d < 0, (low[axis] - origin[axis]) / d, np.inf)
            scale = np.minimum(scale, np.minimum(to_high, to_low))
        return np.asarray(origin + np.maximum(scale, 0.0)[:, None] * delta)

    def pass_through(self, layer: str, x: float, y: float, radius: float) -> None:
        """Forget the marks of ``layer`` within ``radius`` of (x, y) and mark none there until :meth:`end_pass_through`.

        Args:
            layer: the obstacle layer (e.g. the cameras').
            x: the zone's centre, world frame (m).
            y: the zone's centre, world frame (m).
            radius: the zone's radius (m).
        """
        if not (math.isfinite(radius) and radius >= 0.0):
            raise ValueError(f"a pass-through zone needs a finite radius >= 0, not {radius}")
        self._pass_zone = (layer, float(x), float(y), float(radius))
        if layer in self._layers:
            rows, cols = np.indices((self._cells, self._cells))
            centres = self.geometry.cell_to_world(rows.ravel(), cols.ravel())
            inside = np.hypot(centres[:, 0] - x, centres[:, 1] - y) <= radius
            self._layers[layer][inside.reshape(self._cells, self._cells)] = False
        self._observations = tuple(self._outside_zone(observation) for observation in self._observations)
        self._costmap = None

    def end_pass_through(self) -> None:
        """Mark every layer everywhere again (the zone's forgotten marks come back only when seen again)."""
        self._pass_zone = None

    @property
    def pass_zone(self) -> tuple[str, float, float, float] | None:
        """The pass-through zone (layer, x, y, radius), or None."""
        return self._pass_zone

    def _outside_zone(self, observation: Observation) -> Observation:
        """``observation`` without the hits inside the pass-through zone (the same object when it has none there)."""
        zone = self._pass_zone
        if zone is None or observation.layer != zone[0] or len(observation.points) == 0:
            return observation
        points = observation.points
        outside = np.hypot(points[:, 0] - zone[1], points[:, 1] - zone[2]) > zone[3]
        if outside.all():
            return observation
        return Observation(observation.origin, points[outside], observation.clear_to, observation.layer)

    def update(self, robot_pose: Pose2D, observations: Sequence[Observation]) -> None:
        """Move the window to the robot, clear along every observation's rays, then mark every hit."""
        observations = tuple(self._outside_zone(observation) for observation in observations)
        self._observations = observations
        self._move_to(robot_pose)
        geometry = self.geometry
        for observation in observations:
            origin = np.array(observation.origin)
            if len(observation.clear_to) == 0 or not geometry.contains_point(*observation.origin):
                continue  # costmap_2d skips a sensor outside the map
            ends = self._clip_rays(origin, observation.clear_to)
            start_rows, start_cols = geometry.world_to_cell(origin[None, :])
            end_rows, end_cols = geometry.world_to_cell(ends)
            cols, rows = bresenham_cells(
                np.array([start_cols[0], start_rows[0]]), np.column_stack([end_cols, end_rows])
            )
            inside = geometry.contains(rows, cols)
            self._layer(observation.layer)[rows[inside], cols[inside]] = False
        for observation in observations:
            points = observation.points
            if len(points) == 0:
                continue
            near = np.hypot(*(points - np.array(observation.origin)).T) < self._config.obstacle_range
            rows, cols = geometry.world_to_cell(points[near])
            inside = geometry.contains(rows, cols)
            self._layer(observation.layer)[rows[inside], cols[inside]] = True
        if self._footprint is not None:
            under = self._under_footprint(robot_pose, self._footprint)
            for marked in self._layers.values():
                marked[under] = False
        self._costmap = None

    def _layer(self, name: str) -> np.ndarray:
        """The marks of the obstacle layer ``name``, made empty the first time it is named."""
        if name not in self._layers:
            self._layers[name] = np.zeros((self._cells, self._cells), dtype=bool)
        return self._layers[name]

    def _marked(self) -> np.ndarray:
        """The cells some obstacle layer marks."""
        marked = np.zeros((self._cells, self._cells), dtype=bool)
        for layer in self._layers.values():
            marked |= layer
        return marked

    def _under_footprint(self, pose: Pose2D, footprint: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(rows, cols) of the window cells whose centres lie inside the footprint at ``pose``."""
        reach = float(np.hypot(footprint[:, 0], footprint[:, 1]).max())
        geometry = self.geometry
        low_rows, low_cols = geometry.world_to_cell(np.array([[pose.x - reach, pose.y - reach]]))
        high_rows, high_cols = geometry.world_to_cell(np.array([[pose.x + reach, pose.y + reach]]))
        rows, cols = np.mgrid[
            max(0, low_rows[0]) : min(self._cells, high_rows[0] + 1),
            max(0, low_cols[0]) : min(self._cells, high_cols[0] + 1),
        ]
        rows, cols = rows.ravel(), cols.ravel()
        centres = geometry.cell_to_world(rows, cols)
        c, s = math.cos(pose.yaw), math.sin(pose.yaw)
        dx, dy = centres[:, 0] - pose.x, centres[:, 1] - pose.y
        local = np.column_stack([c * dx + s * dy, -s * dx + c * dy])
        inside = inside_convex(local, footprint)
        return rows[inside], cols[inside]

    def clear(self, keep: tuple[float, float, float] | None = None) -> None:
        """Forget the obstacle layer's marks (move_base's clear-costmap recovery); static walls stay.

        Args:
            keep: (x, y, width): marks inside the square this wide centred on (x, y) stay, as
                ClearCostmapRecovery keeps a square of reset_distance around the robot; None forgets all.
        """
        if keep is None:
            self._layers.clear()
        else:
            x, y, width = keep
            rows, cols = np.indices((self._cells, self._cells))
            centres = self.geometry.cell_to_world(rows.ravel(), cols.ravel())
            outside = (np.abs(centres[:, 0] - x) > width / 2.0) | (np.abs(centres[:, 1] - y) > width / 2.0)
            for marked in self._layers.values():
                marked[outside.reshape(marked.shape)] = False
        self._costmap = None

    def _static_in_window(self, geometry: GridGeometry) -> np.ndarray:
        if self._static_map is None or self._static_lethal is None:
            return np.zeros(geometry.shape, dtype=bool)
        rows, cols = np.indices(geometry.shape)
        centres = geometry.cell_to_world(rows.ravel(), cols.ravel())
        map_rows, map_cols = self._static_map.geometry.world_to_cell(centres)
        inside = self._static_map.geometry.contains(map_rows, map_cols)
        lethal = np.zeros(rows.size, dtype=bool)
        lethal[inside] = self._static_lethal[map_rows[inside], map_cols[inside]]
        return lethal.reshape(geometry.shape)

    @property
    def last_observations(self) -> tuple[Observation, ...]:
        """The observations of the last update (hits beyond the window included), less the pass-through zone's."""
        return self._observations

    def costmap(self) -> Costmap:
        """The window as a costmap: static walls and marks lethal, inflated by the local inflation radius."""
        if self._costmap is None:
            geometry = self.geometry
            lethal = self._marked() | self._static_in_window(geometry)
            inflation = inflate(
                lethal,
                geometry,
                self._inscribed_radius,
                self._config.window_inflation_radius,
                self._config.window_cost_scaling_factor,
            )
            self._costmap = Costmap(geometry, inflation)
        return self._costmap
