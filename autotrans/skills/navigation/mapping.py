"""Building an occupancy-grid map from odometry and lidar scans: a stand-in for GMapping.

GMapping (Grisetti, Stachniss, Burgard, T-RO 2007) is a Rao-Blackwellised particle filter: each
of its 30 particles carries a trajectory and a map, its proposal is a scan match of the new scan
against the particle's own map, and resampling keeps the particles whose maps explain the scans.
This module keeps what makes GMapping's maps good on a drive without loops, and drops the rest:

- kept: the update rule (a scan is used only after the robot drove ``linear_update`` or turned
  ``angular_update``, GMapping's 1 m / 0.5 rad); the scan matcher that corrects each odometry step
  against the map built so far (a likelihood field of the occupied cells, searched exhaustively over
  a small pose window around the odometry prediction, then refined by halving the steps as
  GMapping's hill climber does); 0.05 m cells (GMapping's delta); -1 for cells no beam reached; the
  ``maxUrange`` cut (beams mark and clear only up to ``usable_range``).
- dropped: the particles, so there is one trajectory and one map; a wrong match is not undone by
  resampling, and loop closure does not happen. A weak match (few of the scan's points near mapped
  obstacles, ``min_match_score``) keeps the odometry instead.
- changed: cells hold log-odds of occupancy with OctoMap's inverse sensor model (hit 0.7, miss 0.4,
  clamped to [0.12, 0.97]) instead of GMapping's hit/visit counts; each cell is updated at most once
  per scan.

No maintained Python package does this (nav_anchors.md, section 5.2), so it is written here, on
numpy and scipy's Euclidean distance transform. The map frame is the frame of ``initial_pose``:
give the robot's pose in the world at the first reading and the map lines up with the world.
"""

from __future__ import annotations

import math
import time
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
from scipy.ndimage import distance_transform_edt

from autotrans.config import MappingConfig
from autotrans.interfaces import LaserScan, Pose2D, wrap_angle
from autotrans.skills.navigation.grid import FREE, OCCUPIED, UNKNOWN, GridGeometry, OccupancyGrid


def _logit(p: float) -> float:
    return math.log(p / (1.0 - p))


@dataclass(frozen=True)
class ScanMatch:
    """The outcome of matching one scan against the map.

    Attributes:
        pose: the corrected base pose (map frame); the prediction when the match was not accepted.
        predicted: the odometry's prediction the search started from.
        score: mean likelihood of the scan's points at ``pose`` (0..1).
        accepted: whether the match replaced the prediction.
    """

    pose: Pose2D
    predicted: Pose2D
    score: float
    accepted: bool


class OccupancyMapper:
    """A log-odds occupancy grid built from (odometry pose, scan) pairs, with scan matching.

    Feed it every odometry reading with :meth:`needs_update` and give it a scan (:meth:`add`) when
    that says so; read the map with :meth:`occupancy_grid` and the corrected pose with :meth:`pose_for`.

    Args:
        config: the mapping section.
        lidar_in_base: the lidar's mount pose in the base frame (planar part).
        initial_pose: the robot's pose in the map frame at the first odometry reading; the origin when None.
    """

    def __init__(self, config: MappingConfig, lidar_in_base: Pose2D, initial_pose: Pose2D | None = None):
        if not config.miss_probability < 0.5 < config.hit_probability:
            raise ValueError("mapping: miss_probability must be below 0.5 and hit_probability above it")
        if not config.clamp_low < config.clamp_high:
            raise ValueError("mapping: clamp_low must be below clamp_high")
        self.config = config
        self.lidar_in_base = lidar_in_base
        initial_pose = initial_pose if initial_pose is not None else Pose2D(0.0, 0.0, 0.0)
        self.initial_pose = initial_pose
        self._hit = _logit(config.hit_probability)
        self._miss = _logit(config.miss_probability) if config.miss_probability > 0 else _logit(config.clamp_low)
        self._low = _logit(max(config.clamp_low, 1e-6))
        self._high = _logit(min(config.clamp_high, 1.0 - 1e-6))
        self._occupied = _logit(config.occupied_probability) if config.occupied_probability < 1 else self._high
        delta = config.delta
        reach = config.usable_range + lidar_in_base.distance_to(Pose2D(0.0, 0.0)) + config.map_margin
        # Cell (0, 0) of the arrays has its corner at a multiple of delta, so maps of one world share cells.
        self._x0 = math.floor((initial_pose.x - reach) / delta) * delta
        self._y0 = math.floor((initial_pose.y - reach) / delta) * delta
        side = int(math.ceil(2.0 * reach / delta)) + 2
        self._log_odds = np.zeros((side, side), dtype=np.float32)
        self._seen = np.zeros((side, side), dtype=bool)
        self._map_from_odom: Pose2D | None = None
        self._last_odom: Pose2D | None = None
        self._first_odom: Pose2D | None = None
        self.updates = 0
        """How many scans went into the map."""
        self.matches: list[ScanMatch] = []
        """Every match tried, in order."""
        self.trajectory: list[Pose2D] = []
        """The corrected base pose (map frame) at every update."""
        self.wall_time = 0.0
        """Wall-clock seconds spent in :meth:`add`."""

    # ------------------------------------------------------------------ poses

    def pose_for(self, odom_pose: Pose2D) -> Pose2D:
        """The corrected map-frame pose of an odometry reading (the last correction carried forward)."""
        if self._map_from_odom is None:
            return self.initial_pose
        return self._map_from_odom.compose(odom_pose)

    def odometry_pose_for(self, odom_pose: Pose2D) -> Pose2D:
        """Where the odometry alone puts the robot in the map frame (no scan matching)."""
        if self._first_odom is None:
            return self.initial_pose
        return self.initial_pose.compose(self._first_odom.inverse().compose(odom_pose))

    def needs_update(self, odom_pose: Pose2D) -> bool:
        """Whether the robot moved far enough since the last scan used for the next one to be used."""
        if self._last_odom is None:
            return True
        step = self._last_odom.inverse().compose(odom_pose)
        return math.hypot(step.x, step.y) >= self.config.linear_update or abs(step.yaw) >= self.config.angular_update

    # ------------------------------------------------------------------ updating

    def add(self, odom_pose: Pose2D, scan: LaserScan) -> bool:
        """Use a scan taken at an odometry reading, if the robot moved enough since the last one.

        Returns:
            True when the scan went into the map.
        """
        if not self.needs_update(odom_pose):
            return False
        started = time.perf_counter()
        if self._map_from_odom is None or self._last_odom is None:
            self._first_odom = odom_pose
            pose = self.initial_pose
        else:
            predicted = self._map_from_odom.compose(odom_pose)
            pose = predicted
            if self.config.scan_matching and self.updates > 0:
                match = self._match(predicted, scan)
                self.matches.append(match)
                pose = match.pose
        self._map_from_odom = pose.compose(odom_pose.inverse())
        self._last_odom = odom_pose
        self._insert(pose, scan)
        self.trajectory.append(pose)
        self.updates += 1
        self.wall_time += time.perf_counter() - started
        return True

    def build(self, readings: Iterable[tuple[Pose2D, LaserScan]]) -> OccupancyGrid:
        """Add every (odometry pose, scan) pair in order and return the map."""
        for odom_pose, scan in readings:
            self.add(odom_pose, scan)
        return self.occupancy_grid()

    def _beams(self, scan: LaserScan) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Per usable beam: its angle in the lidar frame, its length for clearing, and whether it ends on a hit."""
        ranges = np.asarray(scan.ranges, dtype=float)
        angles = scan.angles
        usable = self.config.usable_range
        returned = np.isfinite(ranges) & (ranges >= scan.range_min) & (ranges <= scan.range_max)
        hit = returned & (ranges <= usable)
        keep = returned | (self.config.clear_no_return & ~np.isnan(ranges))
        lengths = np.where(hit, ranges, usable)
        return angles[keep], lengths[keep], hit[keep]

    def _grow(self, points: np.ndarray) -> None:
        """Enlarge the arrays so every (N, 2) point lies on them."""
        delta = self.config.delta
        rows, cols = self._log_odds.shape
        low = np.floor((points.min(axis=0) - [self._x0, self._y0]) / delta).astype(int)
        high = np.floor((points.max(axis=0) - [self._x0, self._y0]) / delta).astype(int)
        pad = int(math.ceil(self.config.usable_range / delta))  # grow by a whole scan's reach at once
        left = pad if low[0] < 0 else 0
        bottom = pad if low[1] < 0 else 0
        right = pad if high[0] >= cols else 0
        top = pad if high[1] >= rows else 0
        left, bottom = max(left, -low[0]), max(bottom, -low[1])
        right, top = max(right, high[0] - cols + 1), max(top, high[1] - rows + 1)
        if left or right or bottom or top:
            widths = ((bottom, top), (left, right))
            self._log_odds = np.pad(self._log_odds, widths)
            self._seen = np.pad(self._seen, widths)
            self._x0 -= left * delta
            self._y0 -= bottom * delta

    def _insert(self, pose: Pose2D, scan: LaserScan) -> None:
        """Clear the cells each beam passed through, then mark the cells its return landed in."""
        angles, lengths, hit = self._beams(scan)
        if len(angles) == 0:
            return
        lidar = pose.compose(self.lidar_in_base)
        directions = np.column_stack([np.cos(lidar.yaw + angles), np.sin(lidar.yaw + angles)])
        origin = np.array([lidar.x, lidar.y])
        ends = origin + directions * lengths[:, None]
        self._grow(np.vstack([ends, origin[None, :]]))
        delta = self.config.delta
        step = delta / 2.0  # two samples per cell: every cell a ray crosses is visited
        samples = np.arange(0.0, float(lengths.max()), step)
        inside = samples[None, :] < lengths[:, None] - step
        beam, sample = np.nonzero(inside)
        along = origin + directions[beam] * samples[sample, None]
        width = self._log_odds.shape[1]
        free = self._flat(along, width)
        occupied = np.unique(self._flat(ends[hit], width))
        free = np.setdiff1d(np.unique(free), occupied, assume_unique=True)
        flat_odds = self._log_odds.reshape(-1)
        flat_seen = self._seen.reshape(-1)
        flat_odds[free] = np.maximum(flat_odds[free] + self._miss, self._low)
        flat_odds[occupied] = np.minimum(flat_odds[occupied] + self._hit, self._high)
        flat_seen[free] = True
        flat_seen[occupied] = True

    def _flat(self, points: np.ndarray, width: int) -> np.ndarray:
        delta = self.config.delta
        cols = np.floor((points[:, 0] - self._x0) / delta).astype(np.int64)
        rows = np.floor((points[:, 1] - self._y0) / delta).astype(np.int64)
        return rows * width + cols

    # ------------------------------------------------------------------ scan matching

    def _match(self, predicted: Pose2D, scan: LaserScan) -> ScanMatch:
        """Search a pose window around ``predicted`` for the pose whose scan best fits the map so far."""
        cfg = self.config
        angles, lengths, hit = self._beams(scan)
        angles, lengths = angles[hit][:: cfg.match_beam_step], lengths[hit][:: cfg.match_beam_step]
        if len(angles) == 0:
            return ScanMatch(predicted, predicted, 0.0, False)
        # The scan's points in the base frame.
        mount = self.lidar_in_base
        local = np.column_stack([np.cos(mount.yaw + angles), np.sin(mount.yaw + angles)]) * lengths[:, None]
        points = local + [mount.x, mount.y]
        field, corner = self._likelihood_field(predicted, points)
        if field is None:
            return ScanMatch(predicted, predicted, 0.0, False)

        def scores(
            dx: np.ndarray, dy: np.ndarray, dyaw: np.ndarray, interpolate: bool
        ) -> tuple[np.ndarray, np.ndarray]:
            """Mean likelihood and prior-weighted score of every offset combination (dyaw, dx, dy), flattened."""
            yaws = predicted.yaw + dyaw
            c, s = np.cos(yaws), np.sin(yaws)
            # (A, N) rotated points, then shifted by every (dx, dy): (A, X, Y, N).
            rx = c[:, None] * points[None, :, 0] - s[:, None] * points[None, :, 1] + predicted.x
            ry = s[:, None] * points[None, :, 0] + c[:, None] * points[None, :, 1] + predicted.y
            px, py = np.broadcast_arrays(
                rx[:, None, None, :] + dx[None, :, None, None], ry[:, None, None, :] + dy[None, None, :, None]
            )
            gx, gy = (px - corner[0]) / cfg.delta - 0.5, (py - corner[1]) / cfg.delta - 0.5
            mean = _sample(field, gx, gy, interpolate).mean(axis=-1)
            prior = np.exp(
                -0.5 * (dyaw[:, None, None] / cfg.match_prior_angular) ** 2
                - 0.5 * (dx[None, :, None] ** 2 + dy[None, None, :] ** 2) / cfg.match_prior_linear**2
            )
            return mean.reshape(-1), (mean * prior).reshape(-1)

        def axis(half: float, step: float) -> np.ndarray:
            count = int(math.floor(half / step + 1e-9))
            return step * np.arange(-count, count + 1)

        dxs = axis(cfg.match_window_linear, cfg.match_step_linear)
        dyaws = axis(cfg.match_window_angular, cfg.match_step_angular)
        mean, weighted = scores(dxs, dxs, dyaws, interpolate=False)
        best = int(np.argmax(weighted))
        ia, ix, iy = np.unravel_index(best, (len(dyaws), len(dxs), len(dxs)))
        offset = np.array([dxs[ix], dxs[iy], dyaws[ia]])
        best_mean, best_weighted = float(mean[best]), float(weighted[best])
        step_linear, step_angular = cfg.match_step_linear, cfg.match_step_angular
        for _ in range(cfg.match_iterations):
            step_linear, step_angular = step_linear / 2.0, step_angular / 2.0
            around = np.array([-1.0, 0.0, 1.0])
            mean, weighted = scores(
                offset[0] + step_linear * around,
                offset[1] + step_linear * around,
                offset[2] + step_angular * around,
                interpolate=True,
            )
            best = int(np.argmax(weighted))
            if weighted[best] > best_weighted:
                ia, ix, iy = np.unravel_index(best, (3, 3, 3))
                offset = offset + [step_linear * around[ix], step_linear * around[iy], step_angular * around[ia]]
                best_mean, best_weighted = float(mean[best]), float(weighted[best])
        pose = Pose2D(
            float(predicted.x + offset[0]), float(predicted.y + offset[1]), wrap_angle(float(predicted.yaw + offset[2]))
        )
        accepted = best_mean >= cfg.min_match_score
        return ScanMatch(pose if accepted else predicted, predicted, best_mean, accepted)

    def _likelihood_field(self, predicted: Pose2D, points: np.ndarray) -> tuple[np.ndarray | None, tuple[float, float]]:
        """exp(-d^2 / 2 sigma^2) of the distance d to the nearest occupied cell, over the window the search reaches."""
        cfg = self.config
        c, s = math.cos(predicted.yaw), math.sin(predicted.yaw)
        world = points @ np.array([[c, s], [-s, c]]) + [predicted.x, predicted.y]
        reach = float(np.max(np.hypot(points[:, 0], points[:, 1])))
        margin = (
            cfg.match_window_linear + reach * math.sin(min(cfg.match_window_angular, math.pi / 2)) + 4 * cfg.match_sigma
        )
        rows, cols = self._log_odds.shape
        c0 = max(int(math.floor((world[:, 0].min() - margin - self._x0) / cfg.delta)), 0)
        c1 = min(int(math.ceil((world[:, 0].max() + margin - self._x0) / cfg.delta)) + 1, cols)
        r0 = max(int(math.floor((world[:, 1].min() - margin - self._y0) / cfg.delta)), 0)
        r1 = min(int(math.ceil((world[:, 1].max() + margin - self._y0) / cfg.delta)) + 1, rows)
        corner = (self._x0 + c0 * cfg.delta, self._y0 + r0 * cfg.delta)
        if c1 <= c0 or r1 <= r0:
            return None, corner
        occupied = self._log_odds[r0:r1, c0:c1] > self._occupied
        if not occupied.any():
            return None, corner
        distance = distance_transform_edt(~occupied) * cfg.delta
        # A border of zeros, so that points off the window read as far from every obstacle.
        return np.pad(np.exp(-0.5 * (distance / cfg.match_sigma) ** 2).astype(np.float32), 1), corner

    # ------------------------------------------------------------------ output

    def occupancy_grid(self) -> OccupancyGrid:
        """The map: 100 occupied, 0 free, -1 unknown (never seen, or no verdict), cropped to the seen cells."""
        cfg = self.config
        if not self._seen.any():
            raise ValueError("no scan went into the map yet")
        seen_rows = np.nonzero(self._seen.any(axis=1))[0]
        seen_cols = np.nonzero(self._seen.any(axis=0))[0]
        border = int(math.ceil(cfg.map_margin / cfg.delta))
        r0, r1 = seen_rows[0] - border, seen_rows[-1] + border + 1
        c0, c1 = seen_cols[0] - border, seen_cols[-1] + border + 1
        odds = np.zeros((r1 - r0, c1 - c0), dtype=np.float32)
        seen = np.zeros(odds.shape, dtype=bool)
        rows, cols = self._log_odds.shape
        sr0, sr1, sc0, sc1 = max(r0, 0), min(r1, rows), max(c0, 0), min(c1, cols)
        odds[sr0 - r0 : sr1 - r0, sc0 - c0 : sc1 - c0] = self._log_odds[sr0:sr1, sc0:sc1]
        seen[sr0 - r0 : sr1 - r0, sc0 - c0 : sc1 - c0] = self._seen[sr0:sr1, sc0:sc1]
        data = np.full(odds.shape, UNKNOWN, dtype=np.int8)
        free_below = _logit(cfg.free_probability) if cfg.free_probability > 0 else -np.inf
        data[seen & (odds < free_below)] = FREE
        data[seen & (odds > self._occupied)] = OCCUPIED
        origin = Pose2D(round(float(self._x0 + c0 * cfg.delta), 9), round(float(self._y0 + r0 * cfg.delta), 9), 0.0)
        height, width = odds.shape
        return OccupancyGrid(GridGeometry(int(width), int(height), cfg.delta, origin), data)


def _sample(field: np.ndarray, gx: np.ndarray, gy: np.ndarray, interpolate: bool) -> np.ndarray:
    """``field`` at continuous cell-centre coordinates (x along columns, y along rows); 0 off the field.

    ``field`` carries a border of zeros one cell wide (see :meth:`OccupancyMapper._likelihood_field`), so
    clipping an index onto the border reads 0. Without ``interpolate`` the nearest cell's value is read.
    """
    rows, cols = field.shape
    if not interpolate:
        x = np.clip(np.rint(gx).astype(np.intp) + 1, 0, cols - 1)
        y = np.clip(np.rint(gy).astype(np.intp) + 1, 0, rows - 1)
        return np.asarray(field[y, x])
    fx0, fy0 = np.floor(gx), np.floor(gy)
    fx, fy = gx - fx0, gy - fy0
    x0 = np.clip(fx0.astype(np.intp) + 1, 0, cols - 2)
    y0 = np.clip(fy0.astype(np.intp) + 1, 0, rows - 2)
    top = field[y0, x0] * (1 - fx) + field[y0, x0 + 1] * fx
    bottom = field[y0 + 1, x0] * (1 - fx) + field[y0 + 1, x0 + 1] * fx
    return np.asarray(top * (1 - fy) + bottom * fy)
