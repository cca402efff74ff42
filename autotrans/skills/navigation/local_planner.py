"""Trajectory rollout, the local planner of ROS base_local_planner (TrajectoryPlannerROS), in numpy.

Each control period the planner samples velocity pairs (v, w) that the base can reach within ``sim_time``
from its current velocity (the acceleration limits over ``sim_time``: base_local_planner's Trajectory
Rollout, its ``dwa: false``, rather than the Dynamic Window's one control period, which at 40 Hz leaves a
window of +-0.08 rad/s and let the robot circle, unable to stop a turn in one sample), simulates each one
for ``sim_time`` seconds as reached from the current velocity at the acceleration limits,
drops the ones whose footprint touches a cell costing ``lethal_cost_threshold`` or more (lethal or
unknown by default, as Nav2 DWB's ObstacleFootprintCritic; or off the costmap), scores the rest and
returns the cheapest:

    cost = pdist_scale * path_distance + gdist_scale * goal_distance + occdist_scale * occupancy

with ``path_distance`` the distance in cells from the trajectory's end cell to the nearest cell of the
global path inside the local window (what a Euclidean distance transform from the path's cells holds,
looked up with a k-d tree at the end cells only; base_local_planner propagates a 4-connected
breadth-first search around obstacles instead), ``goal_distance`` the distance in cells from the end to the
local goal (where the path leaves the local window, or its end) along 4-connected steps around the
blocked cells, as base_local_planner's MapGrid propagates it (a straight-line distance would pull the
robot into an obstacle the path bends around; unknown cells are crossed, as the lidar has not seen
behind obstacles; an end cell the local goal cannot be reached from is invalid, and a local goal walled in
an obstacle the plan runs through falls back to the straight-line distance), and ``occupancy`` the highest cost
under the footprint along the trajectory. Heading scoring is off, as in the paper. End points on
cells that base_local_planner's grid cannot reach (inscribed, lethal or unknown) are invalid.

As base_local_planner does: forward speeds from ``min_vel_x``, the speed capped at
``distance to goal / sim_time``; in-place rotations of at least ``min_in_place_vel_theta`` (only when
standing still is reachable), chosen only when at least as good as the best forward trajectory;
oscillation flags that forbid turning in place back the way the robot just turned, cleared after
``oscillation_reset_dist`` of travel; when nothing is valid, backing up at ``escape_vel`` (forward
motion forbidden until it has backed ``escape_reset_dist`` or turned ``escape_reset_theta``); inside
``xy_goal_tolerance`` it brakes and turns in place to the goal heading (latched if configured).

Differences from ROS, on purpose:

- The footprint polygon is checked over its whole area, not its outline: it is covered by circles
  (one inscribed circle plus one per ``footprint_cover_spacing`` square of the polygon), and each
  circle is tested against a Euclidean distance transform of the blocked cells (computed over the
  robot's neighbourhood only, which decides as the whole window would), one lookup per circle and
  pose. The test is conservative (it may refuse a pose that clears an obstacle by a few centimetres,
  never accepts one that touches it): a cell counts as under the footprint when its centre is within
  the circle, allowing half a cell's diagonal for where the pose lies in its cell.
- No valid trajectory: back up at ``escape_vel`` (escape mode), a valid command as in base_local_planner,
  whose createTrajectories returns the back-up trajectory with a cost of 1 when the others hit the
  footprint (so move_base keeps controlling instead of replanning). Unlike ROS, which backs up even
  into an obstacle, the back-up must be clear; when it is not, that is the controller failure
  (``valid=False``) on which move_base replans.
- A path with other points than the last call's is a new plan: it clears the oscillation, escape and
  latch state (ROS's setPlan clears the latch only).
- With ``slow_final_approach``, within ``min_vel_x * sim_time`` of the goal the slowest forward sample is the
  distance to the goal over ``sim_time`` (ROS keeps ``min_vel_x``): every ROS trajectory there runs past
  the goal, and with heading scoring off one that ends a cell past it scores worse than turning in place,
  so the robot turned in place 0.13 m short of a pick goal until the oscillation timeout (s8 bags-002).
- Each step of a trajectory moves along its midpoint heading (exact for the step's arc chord direction).
- Of trajectories of equal cost the gentlest turn wins (ROS keeps the first sampled, the hardest right turn).

Written for autotrans from base_local_planner's documented semantics; no maintained Python library
implements it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy import ndimage
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra
from scipy.spatial import cKDTree

from autotrans.config import BaseConfig, LocalPlannerConfig
from autotrans.interfaces import Pose2D, wrap_angle
from autotrans.skills.navigation.grid import INSCRIBED_INFLATED_OBSTACLE, NO_INFORMATION, Costmap, GridGeometry

#: Speeds (m/s) and turn rates (rad/s) below this count as standing still.
_STANDING_STILL = 1e-9


@dataclass(frozen=True)
class VelocityCommand:
    """The planner's answer for one control period.

    Attributes:
        linear: forward speed (m/s).
        angular: turn rate (rad/s), positive counter-clockwise.
        valid: False when the controller failed (no valid trajectory): move_base's cue to replan.
        reason: what the planner did, in a few words.
    """

    linear: float
    angular: float
    valid: bool
    reason: str


@dataclass(frozen=True)
class FootprintCover:
    """Circles that together cover a convex footprint polygon (robot frame).

    Attributes:
        centres: (C, 2) circle centres in the robot frame; the first is the robot's origin.
        radii: (C,) circle radii (m); the first is the polygon's inscribed radius about the origin.
        circumscribed_radius: the farthest polygon point from the origin (m).
    """

    centres: np.ndarray
    radii: np.ndarray
    circumscribed_radius: float

    @property
    def reach(self) -> float:
        """The farthest any circle reaches from the origin (m); at least the circumscribed radius."""
        return float((np.hypot(self.centres[:, 0], self.centres[:, 1]) + self.radii).max())


def _convex_check(polygon: np.ndarray) -> np.ndarray:
    """The polygon counter-clockwise, after checking it is a convex polygon around the origin."""
    if polygon.ndim != 2 or polygon.shape[1] != 2 or len(polygon) < 3 or not np.isfinite(polygon).all():
        raise ValueError(f"a footprint is a (K >= 3, 2) polygon, not an array of shape {polygon.shape}")
    edges = np.roll(polygon, -1, axis=0) - polygon
    area2 = float(np.sum(polygon[:, 0] * np.roll(polygon[:, 1], -1) - np.roll(polygon[:, 0], -1) * polygon[:, 1]))
    if area2 < 0.0:
        polygon, edges = polygon[::-1].copy(), None
        edges = np.roll(polygon, -1, axis=0) - polygon
    turns = edges[:, 0] * np.roll(edges[:, 1], -1) - edges[:, 1] * np.roll(edges[:, 0], -1)
    if area2 == 0.0 or (turns < -1e-12).any():
        raise ValueError("the footprint must be a convex polygon")
    # The robot's origin must lie inside, as costmap_2d's inscribed radius assumes.
    normals = np.column_stack([edges[:, 1], -edges[:, 0]])
    if (np.einsum("ij,ij->i", normals, -polygon) > 0.0).any():
        raise ValueError("the footprint polygon must contain the robot's origin")
    return polygon


def _separated(a: np.ndarray, b: np.ndarray) -> bool:
    """Whether two convex polygons are apart (separating axis test on both polygons' edge normals)."""
    for poly in (a, b):
        edges = np.roll(poly, -1, axis=0) - poly
        for nx, ny in np.column_stack([-edges[:, 1], edges[:, 0]]):
            pa, pb = a @ (nx, ny), b @ (nx, ny)
            if pa.max() < pb.min() or pb.max() < pa.min():
                return True
    return False


def footprint_cover(polygon: np.ndarray, spacing: float) -> FootprintCover:
    """Cover a convex footprint polygon with circles: the inscribed one and one per square it touches.

    Args:
        polygon: (K, 2) footprint corners in the robot frame, around the origin.
        spacing: side of the squares (m) the polygon's bounding box is cut into.

    Raises:
        ValueError: the polygon is not convex, or does not contain the origin.
    """
    poly = _convex_check(np.asarray(polygon, dtype=float))
    edges = np.roll(poly, -1, axis=0) - poly
    # Distance from the origin to each edge's line: the smallest is costmap_2d's inscribed radius.
    inscribed = float(np.min(np.abs(edges[:, 0] * poly[:, 1] - edges[:, 1] * poly[:, 0]) / np.hypot(*edges.T)))
    circumscribed = float(np.hypot(poly[:, 0], poly[:, 1]).max())
    low, high = poly.min(axis=0), poly.max(axis=0)
    counts = np.maximum(np.ceil((high - low) / spacing).astype(int), 1)
    side = (high - low) / counts
    radius = float(np.hypot(*side)) / 2.0
    centres, radii = [np.zeros(2)], [inscribed]
    for i in range(counts[0]):
        for j in range(counts[1]):
            corner = low + side * (i, j)
            square = np.array([corner, corner + (side[0], 0.0), corner + side, corner + (0.0, side[1])])
            centre = corner + side / 2.0
            if float(np.hypot(*centre)) + radius <= inscribed or _separated(square, poly):
                continue  # inside the inscribed circle already, or outside the polygon
            centres.append(centre)
            radii.append(radius)
    return FootprintCover(np.array(centres), np.array(radii), circumscribed)


@dataclass
class _Clearance:
    """Distances (m) from cell centres to the nearest blocked cell centre, over a crop of the padded grid."""

    row0: int  # the crop's first row and column in the padded grid (the costmap plus a blocked border)
    col0: int
    values: np.ndarray  # (rows, cols) of the crop
    ringed: np.ndarray = field(init=False)  # the crop in a ring of zeros: lookups off the crop read 0
    ringed_flat: np.ndarray = field(init=False)

    def __post_init__(self) -> None:
        self.ringed = np.pad(self.values, 1, constant_values=0.0)
        self.ringed_flat = self.ringed.ravel()

    def covers(self, rows: tuple[int, int], cols: tuple[int, int]) -> bool:
        """Whether the crop holds the padded-grid rows [rows[0], rows[1]) and cols [cols[0], cols[1])."""
        height, width = self.values.shape
        return (
            self.row0 <= rows[0]
            and rows[1] <= self.row0 + height
            and self.col0 <= cols[0]
            and cols[1] <= self.col0 + width
        )


@dataclass
class _CostmapView:
    """What the planner derives from one costmap, kept while the costmap stays the same."""

    costmap: Costmap
    blocked: np.ndarray  # (H, W) bool: cost >= threshold
    padded: np.ndarray  # (H + 2, W + 2) bool: blocked, with a blocked border (off the costmap is unknown)
    graded: bool  # whether any cell costs between free and the threshold (occupancy then varies)
    clearance: _Clearance | None = None  # computed around the robot on demand
    goal_fields: dict[tuple[int, int], np.ndarray] = field(default_factory=dict)  # by local goal cell


@dataclass
class _PathView:
    """The global path seen from one local window."""

    cells: cKDTree  # (row, col) of the path's cells in the window
    local_goal: np.ndarray  # (2,) world point
    goal_cell: tuple[int, int]  # its (row, col)


@dataclass(frozen=True)
class _Samples:
    """Sampled velocities and their simulated poses."""

    linear: np.ndarray  # (S,)
    angular: np.ndarray  # (S,)
    in_place: np.ndarray  # (S,) bool
    x: np.ndarray  # (S, T) poses after each step
    y: np.ndarray
    yaw: np.ndarray


def _window(current: float, accel: float, period: float, low: float, high: float) -> tuple[float, float]:
    """The part of [low, high] reachable from ``current`` within one period; else the reachable value nearest it."""
    reach_low, reach_high = current - accel * period, current + accel * period
    lo, hi = max(low, reach_low), min(high, reach_high)
    if lo <= hi:
        return lo, hi
    nearest = reach_high if reach_high < low else reach_low
    return nearest, nearest


def _densify(points: np.ndarray, step: float) -> np.ndarray:
    """The polyline with points inserted so that consecutive points are at most ``step`` apart."""
    if len(points) < 2:
        return points
    seg = np.diff(points, axis=0)
    pieces = np.maximum(np.ceil(np.hypot(seg[:, 0], seg[:, 1]) / step).astype(int), 1)
    starts = np.repeat(points[:-1], pieces, axis=0)
    fractions = np.concatenate([np.arange(n) / n for n in pieces])
    return np.vstack([starts + np.repeat(seg, pieces, axis=0) * fractions[:, None], points[-1:]])


class TrajectoryRollout:
    """base_local_planner's trajectory rollout for a differential-drive base.

    Args:
        config: the planner's parameters.
        footprint: (K, 2) convex footprint polygon in the robot frame.
        control_period: seconds between calls of :meth:`compute_velocity` (1 / 40 s in the paper).
        base: the base's limits; the acceleration limits bound the sampled velocities and the speed
            limits cap navigation's. Defaults to the default base.
        slow_final_approach: near the goal, sample forward speeds below ``min_vel_x`` down to the distance
            to the goal over ``sim_time`` (ours, see the module docstring); False: ROS's floor at ``min_vel_x``.
    """

    def __init__(
        self,
        config: LocalPlannerConfig,
        footprint: np.ndarray,
        control_period: float,
        base: BaseConfig | None = None,
        slow_final_approach: bool = False,
        keep_start_clearance: bool = False,
    ) -> None:
        if not (math.isfinite(control_period) and control_period > 0.0):
            raise ValueError(f"control_period must be a positive number of seconds, not {control_period}")
        base = base if base is not None else BaseConfig()
        self._config = config
        self._slow_final_approach = slow_final_approach
        self._keep_start_clearance = keep_start_clearance
        self._period = control_period
        self._linear_acceleration = base.linear_acceleration
        self._angular_acceleration = base.angular_acceleration
        self._max_linear = min(config.max_vel_x, base.max_linear)
        self._max_angular = min(config.max_vel_theta, base.max_angular)
        self._cover = footprint_cover(footprint, config.footprint_cover_spacing)
        self._circle_reach = np.hypot(self._cover.centres[:, 0], self._cover.centres[:, 1]) + self._cover.radii
        # Each circle centre's distance to the polygon's outline (a convex polygon: the nearest edge line).
        corners = _convex_check(np.asarray(footprint, dtype=float))
        edges = np.roll(corners, -1, axis=0) - corners
        normals = np.column_stack([edges[:, 1], -edges[:, 0]]) / np.hypot(edges[:, 0], edges[:, 1])[:, None]
        offsets = self._cover.centres[:, None, :] - corners[None, :, :]
        self._outline_distance = np.abs(np.einsum("cke,ke->ck", offsets, normals)).min(axis=1)
        self._costmap_view: _CostmapView | None = None
        self._path_key: tuple[GridGeometry, bytes] | None = None
        self._path_view: _PathView | None = None
        self._plan: np.ndarray | None = None
        self.reset()

    @property
    def cover(self) -> FootprintCover:
        """The circles the footprint check uses."""
        return self._cover

    def reset(self) -> None:
        """Forget oscillation, escape and goal-latch state (a new goal or plan)."""
        self._rotating_left = self._rotating_right = False
        self._stuck_left = self._stuck_right = False
        self._oscillation_origin: tuple[float, float] | None = None
        self._escaping = False
        self._escape_origin = Pose2D(0.0, 0.0, 0.0)
        self._latched = False
        self._rotating_to_goal = False
        self._reached_goal = False

    # ---------------------------------------------------------------------------------------- goal

    def goal_reached(self, pose: Pose2D, velocity: tuple[float, float], goal: Pose2D) -> bool:
        """The heading reached in the goal branch (at once), or inside both goal tolerances and stopped.

        As TrajectoryPlannerROS's isGoalReached, which returns the flag its goal branch sets when the heading
        is reached inside the position tolerance, or anywhere once the tolerance latched.
        """
        if self._reached_goal:
            return True
        inside_xy = pose.distance_to(goal) <= self._config.xy_goal_tolerance
        inside_yaw = abs(wrap_angle(goal.yaw - pose.yaw)) <= self._config.yaw_goal_tolerance
        return inside_xy and inside_yaw and self._stopped(velocity)

    def _stopped(self, velocity: tuple[float, float]) -> bool:
        return abs(velocity[0]) <= self._config.trans_stopped_vel and abs(velocity[1]) <= self._config.rot_stopped_vel

    # ------------------------------------------------------------------------------------- control

    def compute_velocity(
        self,
        pose: Pose2D,
        velocity: tuple[float, float],
        path: np.ndarray,
        costmap: Costmap,
        goal_yaw: float | None = None,
    ) -> VelocityCommand:
        """The command for this control period.

        Args:
            pose: the robot's pose in the costmap's (world) frame.
            velocity: its current (forward speed, turn rate).
            path: (N, 2) global path in the world frame, start first, goal last. A path with other
                points than the last call's counts as a new plan (oscillation and escape state reset).
            costmap: the local costmap.
            goal_yaw: heading to reach at the goal; defaults to the path's last direction.

        Raises:
            ValueError: the path is empty or not (N, 2) finite points.
        """
        plan = np.asarray(path, dtype=float)
        if plan.ndim != 2 or plan.shape[1] != 2 or len(plan) == 0 or not np.isfinite(plan).all():
            raise ValueError(f"a path is (N >= 1, 2) finite world points, not an array of shape {plan.shape}")
        if self._plan is None or not np.array_equal(plan, self._plan):
            self.reset()
            self._plan = plan.copy()
        self._update_flags(pose)
        goal = Pose2D(float(plan[-1, 0]), float(plan[-1, 1]), self._goal_yaw(plan, pose, goal_yaw))
        view = self._view(costmap)
        if self._latched or pose.distance_to(goal) <= self._config.xy_goal_tolerance:
            if self._config.latch_xy_goal_tolerance:
                self._latched = True
            return self._at_goal(pose, velocity, goal, view)
        self._rotating_to_goal = False

        path_view = self._path(plan, pose, costmap.geometry, view)
        if path_view is None:
            return VelocityCommand(0.0, 0.0, False, "the plan does not cross the local costmap")
        samples = self._sample(pose, velocity, pose.distance_to(goal))
        cost = self._score(samples, view, path_view, pose)
        if np.isfinite(cost).any():
            return self._choose(pose, samples, cost)
        return self._escape(pose, view)

    def _goal_yaw(self, plan: np.ndarray, pose: Pose2D, goal_yaw: float | None) -> float:
        if goal_yaw is not None:
            return float(goal_yaw)
        for i in range(len(plan) - 1, 0, -1):
            d = plan[i] - plan[i - 1]
            if np.hypot(*d) > 0.0:
                return float(math.atan2(d[1], d[0]))
        return pose.yaw

    def _update_flags(self, pose: Pose2D) -> None:
        """Clear the oscillation flags and the escape once the robot has moved far enough from where they began."""
        origin = self._oscillation_origin
        if origin is not None and math.hypot(pose.x - origin[0], pose.y - origin[1]) >= (
            self._config.oscillation_reset_dist
        ):
            self._rotating_left = self._rotating_right = self._stuck_left = self._stuck_right = False
            self._oscillation_origin = None
        if self._escaping and (
            pose.distance_to(self._escape_origin) >= self._config.escape_reset_dist
            or abs(wrap_angle(pose.yaw - self._escape_origin.yaw)) >= self._config.escape_reset_theta
        ):
            self._escaping = False

    # --------------------------------------------------------------------------------- the costmap

    def _view(self, costmap: Costmap) -> _CostmapView:
        cached = self._costmap_view
        # Compared by content, against a copy: a costmap layer may update its array in place.
        if (
            cached is not None
            and cached.costmap.geometry == costmap.geometry
            and np.array_equal(cached.costmap.costs, costmap.costs)
        ):
            return cached
        costmap = Costmap(costmap.geometry, costmap.costs.copy())
        threshold = self._config.lethal_cost_threshold
        blocked = costmap.costs >= threshold
        padded = np.pad(blocked, 1, constant_values=True)
        graded = bool(((costmap.costs > 0) & ~blocked).any())
        self._costmap_view = _CostmapView(costmap, blocked, padded, graded)
        return self._costmap_view

    def _clearance(self, view: _CostmapView, gx: np.ndarray, gy: np.ndarray) -> _Clearance:
        """The clearance over the query points' neighbourhood (grid-frame metres), from the cache when it covers it.

        ``gx``, ``gy`` are the poses. Every lookup lies within the cover's reach of a pose and compares with a
        distance of at most that reach plus three slacks, so blocked cells farther than the reach plus four
        slacks (and a cell for rounding) from every pose cannot change a decision: a crop that far around
        the poses decides as the whole window would. A crop is computed with room for the robot to move
        on by one trajectory's length (``max_vel_x * sim_time``) before the next one is needed.
        """
        resolution = view.costmap.geometry.resolution
        reach = self._cover.reach + resolution * (4.0 * math.sqrt(0.5) + 1.0)
        height, width = view.padded.shape

        def span(low: float, high: float, margin: float, size: int) -> tuple[int, int]:
            first = math.floor((low - margin) / resolution) + 1  # +1: the padded grid's border
            last = math.floor((high + margin) / resolution) + 2
            return max(first, 0), min(max(last, 1), size)

        rows = span(float(gy.min()), float(gy.max()), reach, height)
        cols = span(float(gx.min()), float(gx.max()), reach, width)
        cached = view.clearance
        if cached is not None and cached.covers(rows, cols):
            return cached
        room = reach + self._max_linear * self._config.sim_time
        rows = span(float(gy.min()), float(gy.max()), room, height)
        cols = span(float(gx.min()), float(gx.max()), room, width)
        crop = view.padded[rows[0] : rows[1], cols[0] : cols[1]]
        if crop.size == 0 or not crop.any():
            values = np.full(crop.shape, np.inf)  # nothing blocked near: everything is clear
        else:
            values = np.asarray(ndimage.distance_transform_edt(~crop, sampling=resolution), dtype=float)
        view.clearance = _Clearance(rows[0], cols[0], values)
        return view.clearance

    def _path(self, plan: np.ndarray, pose: Pose2D, geometry: GridGeometry, view: _CostmapView) -> _PathView | None:
        """Path distance field and local goal, from the plan pruned behind the robot (ROS's prunePlan)."""
        near = np.hypot(plan[:, 0] - pose.x, plan[:, 1] - pose.y) < self._config.prune_distance
        pruned = plan[int(np.argmax(near)) :] if near.any() else plan
        key = (geometry, pruned.tobytes())
        if key == self._path_key and self._path_view is not None:
            return self._path_view
        dense = _densify(pruned, geometry.resolution / 2.0)
        rows, cols = geometry.world_to_cell(dense)
        inside = geometry.contains(rows, cols)
        if not inside.any():
            return None
        # The local goal: the last point of the path's first stretch inside the window (ROS's setLocalGoal).
        first = int(np.argmax(inside))
        leaves = np.flatnonzero(~inside[first:])
        last = first + (int(leaves[0]) - 1 if len(leaves) else len(inside) - first - 1)
        # base_local_planner propagates distances from these cells over the window; only the trajectories'
        # end cells are read, so the nearest path cell is looked up there (the values an EDT would hold).
        cells = np.unique(np.column_stack([rows[inside], cols[inside]]), axis=0)
        self._path_key = key
        self._path_view = _PathView(cKDTree(cells), dense[last].copy(), (int(rows[last]), int(cols[last])))
        return self._path_view

    # ----------------------------------------------------------------------------------- sampling

    def _sample(self, pose: Pose2D, velocity: tuple[float, float], goal_distance: float) -> _Samples:
        cfg = self._config
        v, w = velocity
        horizon = cfg.sim_time  # Trajectory Rollout: the window is what the base reaches within sim_time
        linear: list[float] = []
        angular: list[float] = []
        in_place: list[bool] = []
        if not self._escaping:
            # base_local_planner caps the speed so that a trajectory does not run past the goal.
            cap = min(self._max_linear, goal_distance / cfg.sim_time)
            slowest = min(cfg.min_vel_x, cap) if self._slow_final_approach else cfg.min_vel_x
            top = max(cap, slowest)
            v_lo, v_hi = _window(v, self._linear_acceleration, horizon, slowest, top)
            w_lo, w_hi = _window(w, self._angular_acceleration, horizon, -self._max_angular, self._max_angular)
            turns = np.linspace(w_lo, w_hi, cfg.vtheta_samples)
            if w_lo <= 0.0 <= w_hi:
                turns = np.concatenate([[0.0], turns])  # straight ahead first, as base_local_planner samples
            # Gentler turns first: the cheapest trajectory is the first of equal cost (costs in whole cells tie
            # often), and a tie must not go to the hardest turn the window allows.
            turns = turns[np.argsort(np.abs(turns), kind="stable")]
            for speed in np.unique(np.linspace(v_lo, v_hi, cfg.vx_samples)):
                linear.extend([speed] * len(turns))
                angular.extend(turns)
                in_place.extend([False] * len(turns))
        if abs(v) <= self._linear_acceleration * horizon:  # the base can stop within the horizon: turn in place
            candidates: list[float] = []
            for low, high in (
                (cfg.min_in_place_vel_theta, self._max_angular),
                (-self._max_angular, -cfg.min_in_place_vel_theta),
            ):
                lo, hi = _window(w, self._angular_acceleration, horizon, low, high)
                candidates.extend(np.linspace(lo, hi, max(cfg.vtheta_samples // 2, 1)))
            # The oscillation flags forbid turning in place back the way the robot turned before.
            rates = [
                float(r)
                for r in sorted(np.unique(candidates), key=abs)
                if r != 0.0 and not (r > 0.0 and self._stuck_left) and not (r < 0.0 and self._stuck_right)
            ]
            linear.extend([0.0] * len(rates))
            angular.extend(rates)
            in_place.extend([True] * len(rates))
        # Standing still is no trajectory (base_local_planner never samples it): it would always be valid.
        speed, rate, turning = np.array(linear), np.array(angular), np.array(in_place, dtype=bool)
        keep = ~((np.abs(speed) < _STANDING_STILL) & (np.abs(rate) < _STANDING_STILL))
        return self._simulate(pose, speed[keep], rate[keep], turning[keep], velocity)

    def _simulate(
        self,
        pose: Pose2D,
        linear: np.ndarray,
        angular: np.ndarray,
        in_place: np.ndarray,
        velocity: tuple[float, float] | None = None,
    ) -> _Samples:
        """Poses along each sampled velocity, reached from ``velocity`` at the acceleration limits.

        As base_local_planner's generateTrajectory: each step the speed and turn rate move toward the
        sample by at most the acceleration limit times the step, then the pose moves on (here by the
        midpoint heading of the step). One step per sim_granularity metres or angular granularity radians
        of the sample. Without ``velocity`` the sample holds from the start (constant-velocity arcs).
        """
        cfg = self._config
        if len(linear) == 0:
            empty = np.zeros((0, 1))
            return _Samples(linear, angular, in_place, empty, empty, empty)
        reach = max(float(np.abs(linear).max()) * cfg.sim_time / cfg.sim_granularity, 1.0)
        turn = float(np.abs(angular).max()) * cfg.sim_time / cfg.angular_sim_granularity
        steps = int(math.ceil(max(reach, turn)))
        dt = cfg.sim_time / steps
        t = dt * np.arange(1, steps + 1)
        if velocity is None:
            speeds = np.repeat(linear[:, None], steps, axis=1)
            rates = np.repeat(angular[:, None], steps, axis=1)
        else:
            v0, w0 = velocity
            speeds = v0 + np.clip(linear[:, None] - v0, -self._linear_acceleration * t, self._linear_acceleration * t)
            rates = w0 + np.clip(angular[:, None] - w0, -self._angular_acceleration * t, self._angular_acceleration * t)
        turned = np.cumsum(rates * dt, axis=1)
        yaw = pose.yaw + turned
        middle = yaw - 0.5 * rates * dt
        x = pose.x + np.cumsum(speeds * np.cos(middle) * dt, axis=1)
        y = pose.y + np.cumsum(speeds * np.sin(middle) * dt, axis=1)
        return _Samples(linear, angular, in_place, x, y, yaw)

    # ------------------------------------------------------------------------------------ scoring

    def collides(self, x: np.ndarray, y: np.ndarray, yaw: np.ndarray, costmap: Costmap) -> np.ndarray:
        """Whether the footprint at each pose may touch a blocked cell (conservatively); same shape as ``x``."""
        return self._collisions(np.asarray(x, float), np.asarray(y, float), np.asarray(yaw, float), self._view(costmap))

    @staticmethod
    def _clearance_at(gx: np.ndarray, gy: np.ndarray, clearance: _Clearance, resolution: float) -> np.ndarray:
        """Clearance of the cells holding grid-frame points (metres from the origin corner); 0 off the crop."""
        height, width = clearance.ringed.shape
        # Index in the ringed crop: +1 for the padded grid's border, +1 for the ring. Truncation is the floor
        # for every index >= 0; anything farther off lands on the ring (clearance 0) after clipping.
        rows = np.clip((gy * (1.0 / resolution) + (2 - clearance.row0)).astype(np.int64), 0, height - 1)
        cols = np.clip((gx * (1.0 / resolution) + (2 - clearance.col0)).astype(np.int64), 0, width - 1)
        return np.asarray(clearance.ringed_flat[rows * width + cols])

    def _collisions(
        self, x: np.ndarray, y: np.ndarray, yaw: np.ndarray, view: _CostmapView, start: Pose2D | None = None
    ) -> np.ndarray:
        """Whether the footprint at each pose may touch a blocked cell; ``start``: the robot's own pose.

        With ``keep_start_clearance`` and ``start``, a circle that touches at ``start`` while its nearest blocked
        cell lies outside the footprint's outline (within half a cell's diagonal) touches at another pose only
        when it is nearer to a blocked cell there than at ``start``.
        """
        shape = x.shape
        hit = np.zeros(x.size, dtype=bool)
        if x.size == 0:
            return hit.reshape(shape)
        origin = view.costmap.geometry.origin
        resolution = view.costmap.geometry.resolution
        c0, s0 = math.cos(origin.yaw), math.sin(origin.yaw)
        dx, dy = x.reshape(-1) - origin.x, y.reshape(-1) - origin.y
        gx, gy = c0 * dx + s0 * dy, -s0 * dx + c0 * dy  # the poses in the grid's frame
        gyaw = yaw.reshape(-1) - origin.yaw
        start_grid = None
        if start is not None and self._keep_start_clearance:
            sdx, sdy = start.x - origin.x, start.y - origin.y
            start_grid = (c0 * sdx + s0 * sdy, -s0 * sdx + c0 * sdy, start.yaw - origin.yaw)
            clearance = self._clearance(view, np.append(gx, start_grid[0]), np.append(gy, start_grid[1]))
        else:
            clearance = self._clearance(view, gx, gy)
        # A pose's cell centre lies up to half a cell's diagonal from the pose.
        slack = resolution * math.sqrt(0.5)
        kept = None  # per circle: the clearance at the start it must keep (inf: the normal test)
        if start_grid is not None:
            sgx, sgy, syaw = start_grid
            sc, ss = math.cos(syaw), math.sin(syaw)
            ox, oy = self._cover.centres[:, 0], self._cover.centres[:, 1]
            at_start = self._clearance_at(sgx + sc * ox - ss * oy, sgy + ss * ox + sc * oy, clearance, resolution)
            radii = self._cover.radii
            # Touching at the start, with the nearest blocked cell not inside the outline (footprint clearing
            # frees the cells under it): that clearance is kept; an obstacle under the footprint refuses as before.
            outside = at_start > self._outline_distance - slack
            kept = np.where((at_start <= radii + slack) & outside, at_start, np.inf)
        centre = self._clearance_at(gx, gy, clearance, resolution)
        near = np.flatnonzero(centre <= self._cover.circumscribed_radius + slack)  # farther poses are clear
        if len(near):
            # A circle can only touch a blocked cell within its offset plus radius of the pose (plus three
            # slacks for the cells of pose, circle and obstacle): only those (pose, circle) pairs are looked up.
            reach = self._circle_reach + 3 * slack
            pose_index, circle = np.nonzero(reach[None, :] >= centre[near][:, None])
            pose_index = near[pose_index]
            c, s = np.cos(gyaw[pose_index]), np.sin(gyaw[pose_index])
            ox, oy = self._cover.centres[circle, 0], self._cover.centres[circle, 1]
            d = self._clearance_at(
                gx[pose_index] + c * ox - s * oy, gy[pose_index] + s * ox + c * oy, clearance, resolution
            )
            touching = d <= self._cover.radii[circle] + slack
            if kept is not None:
                touching &= ~(np.isfinite(kept[circle]) & (d >= kept[circle]))
            hit[pose_index[touching]] = True
        return hit.reshape(shape)

    def _occupancy(self, samples: _Samples, view: _CostmapView) -> np.ndarray:
        """Highest cost under the footprint's circle centres along each trajectory (0 with no graded costs).

        Read at poses about one cover spacing apart (and the last): closer poses put the same circles on the
        same cells, and looking up every pose's circles cost more than the rest of a cycle together.
        """
        if not view.graded or samples.x.size == 0:
            return np.zeros(len(samples.linear))
        steps = samples.x.shape[1]
        stride = max(1, round(self._config.footprint_cover_spacing / self._config.sim_granularity))
        poses = np.unique(np.append(np.arange(stride - 1, steps, stride), steps - 1))
        x, y, yaw = samples.x[:, poses], samples.y[:, poses], samples.yaw[:, poses]
        c, s = np.cos(yaw)[..., None], np.sin(yaw)[..., None]
        ox, oy = self._cover.centres[:, 0], self._cover.centres[:, 1]
        wx = x[..., None] + c * ox - s * oy
        wy = y[..., None] + s * ox + c * oy
        costs = view.costmap.cost_at(np.column_stack([wx.reshape(-1), wy.reshape(-1)])).reshape(wx.shape)
        return costs.reshape(len(samples.linear), -1).max(axis=1).astype(float)

    def _score(
        self, samples: _Samples, view: _CostmapView, path_view: _PathView, start: Pose2D | None = None
    ) -> np.ndarray:
        """Each trajectory's cost; inf for invalid ones; ``start``: the robot's pose (see :meth:`_collisions`)."""
        if len(samples.linear) == 0:
            return np.zeros(0)
        cfg = self._config
        geometry = view.costmap.geometry
        invalid = self._collisions(samples.x, samples.y, samples.yaw, view, start).any(axis=1)
        end = np.column_stack([samples.x[:, -1], samples.y[:, -1]])
        rows, cols = geometry.world_to_cell(end)
        inside = geometry.contains(rows, cols)
        invalid |= ~inside
        r, c = np.where(inside, rows, 0), np.where(inside, cols, 0)
        invalid |= view.blocked[r, c]  # unreachable in base_local_planner's map grid
        path_distance, _ = path_view.cells.query(np.column_stack([r, c]))
        goal_field = self._goal_field(view, path_view.goal_cell)
        goal_distance = goal_field[r, c]
        invalid |= ~np.isfinite(goal_distance)
        cost = (
            cfg.pdist_scale * path_distance
            + cfg.gdist_scale * np.where(np.isfinite(goal_distance), goal_distance, 0.0)
            + cfg.occdist_scale * self._occupancy(samples, view)
        )
        return np.where(invalid, np.inf, cost)

    @staticmethod
    def _goal_field(view: _CostmapView, goal_cell: tuple[int, int]) -> np.ndarray:
        """4-connected steps (cells) from every cell to ``goal_cell`` around the obstacles; inf where it cannot reach.

        Obstacles are the lethal and inscribed cells (base_local_planner's MapGrid); unknown cells are crossed.
        """
        cached = view.goal_fields.get(goal_cell)
        if cached is not None:
            return cached
        costs = view.costmap.costs
        height, width = costs.shape
        free = (costs < INSCRIBED_INFLATED_OBSTACLE) | (costs == NO_INFORMATION)
        free[goal_cell] = True  # the distances start at the local goal even when it lies on an obstacle
        index = np.arange(height * width).reshape(height, width)
        pairs = [
            (index[:, :-1][free[:, :-1] & free[:, 1:]], index[:, 1:][free[:, :-1] & free[:, 1:]]),
            (index[:-1, :][free[:-1, :] & free[1:, :]], index[1:, :][free[:-1, :] & free[1:, :]]),
        ]
        tails = np.concatenate([a for a, _ in pairs])
        heads = np.concatenate([b for _, b in pairs])
        graph = csr_matrix((np.ones(len(tails)), (tails, heads)), shape=(height * width, height * width))
        steps = dijkstra(graph, directed=False, indices=int(index[goal_cell]), unweighted=True)
        field = np.asarray(steps, dtype=float).reshape(height, width)
        if np.count_nonzero(np.isfinite(field)) == 1:
            # The local goal lies walled in an obstacle the plan did not know (the path runs through it): the
            # straight-line distance keeps the robot following the plan until move_base sees the path blocked.
            rows, cols = np.indices((height, width))
            field = np.hypot(rows - goal_cell[0], cols - goal_cell[1])
        if len(view.goal_fields) > 8:  # the local goal moves with the window: keep the recent few
            view.goal_fields.clear()
        view.goal_fields[goal_cell] = field
        return field

    def _choose(self, pose: Pose2D, samples: _Samples, cost: np.ndarray) -> VelocityCommand:
        forward = np.where(samples.in_place, np.inf, cost)
        rotate = np.where(samples.in_place, cost, np.inf)
        best_forward, best_rotate = int(np.argmin(forward)), int(np.argmin(rotate))
        # An in-place turn wins only when at least as good as the best forward trajectory (ROS).
        if np.isfinite(rotate[best_rotate]) and rotate[best_rotate] <= forward[best_forward]:
            rate = float(samples.angular[best_rotate])
            self._note_rotation(rate, pose)
            return VelocityCommand(0.0, rate, True, "turning in place")
        return VelocityCommand(
            float(samples.linear[best_forward]), float(samples.angular[best_forward]), True, "following the plan"
        )

    def _note_rotation(self, rate: float, pose: Pose2D) -> None:
        """Oscillation flags: turning in place back the way the robot just turned forbids the first direction."""
        if rate > 0.0:
            if self._rotating_right:
                self._stuck_right = True
            self._rotating_left = True
        else:
            if self._rotating_left:
                self._stuck_left = True
            self._rotating_right = True
        if self._oscillation_origin is None:
            self._oscillation_origin = (pose.x, pose.y)

    def _escape(self, pose: Pose2D, view: _CostmapView) -> VelocityCommand:
        """No valid trajectory: back up at escape_vel if that is clear (valid), else fail (see the module docstring)."""
        back = self._simulate(pose, np.array([self._config.escape_vel]), np.zeros(1), np.zeros(1, dtype=bool))
        if self._config.escape_vel < 0.0 and not self._collisions(back.x, back.y, back.yaw, view, pose).any():
            if not self._escaping:
                self._escaping = True
                self._escape_origin = pose
            return VelocityCommand(self._config.escape_vel, 0.0, True, "no valid trajectory: backing up")
        return VelocityCommand(0.0, 0.0, False, "no valid trajectory")

    # ----------------------------------------------------------------------------------- the goal

    def _at_goal(
        self, pose: Pose2D, velocity: tuple[float, float], goal: Pose2D, view: _CostmapView
    ) -> VelocityCommand:
        """Inside the position tolerance: brake, then turn in place to the goal heading (TrajectoryPlannerROS)."""
        cfg = self._config
        v, w = velocity
        error = wrap_angle(goal.yaw - pose.yaw)
        if abs(error) <= cfg.yaw_goal_tolerance:
            # As ROS: a zero command, and the latch and the turn end with the goal (reached_goal_).
            self._rotating_to_goal = self._latched = False
            self._reached_goal = True
            return VelocityCommand(0.0, 0.0, True, "at the goal")
        if not (self._rotating_to_goal or self._stopped(velocity)):
            linear = math.copysign(max(0.0, abs(v) - self._linear_acceleration * self._period), v)
            angular = math.copysign(max(0.0, abs(w) - self._angular_acceleration * self._period), w)
            braking = self._simulate(pose, np.array([linear]), np.array([angular]), np.zeros(1, dtype=bool))
            if self._collisions(braking.x, braking.y, braking.yaw, view, pose).any():
                return VelocityCommand(0.0, 0.0, False, "cannot brake at the goal without touching an obstacle")
            return VelocityCommand(linear, angular, True, "braking at the goal")
        # ROS's rotateToGoal: the heading error as a rate, within [min_in_place_vel_theta, max_vel_theta],
        # within one period's acceleration, and no faster than lets the base stop at the goal heading.
        rate = min(max(abs(error), cfg.min_in_place_vel_theta), self._max_angular)
        step = self._angular_acceleration * self._period
        rate = float(np.clip(math.copysign(rate, error), w - step, w + step))
        rate = math.copysign(min(abs(rate), math.sqrt(2.0 * self._angular_acceleration * abs(error))), rate)
        # Checked over the turn still to go (ROS checks one sim_time of the turn).
        steps = max(int(math.ceil(abs(error) / cfg.angular_sim_granularity)), 1)
        yaws = pose.yaw + error * np.arange(1, steps + 1) / steps
        if self._collisions(np.full(steps, pose.x), np.full(steps, pose.y), yaws, view, pose).any():
            return VelocityCommand(0.0, 0.0, False, "cannot turn to the goal heading")
        self._rotating_to_goal = True
        return VelocityCommand(0.0, rate, True, "turning to the goal heading")
