"""The navigation stack on the robot: localisation, costmaps, planners and move_base, stepped once per control period.

:class:`NavigationStack` plays the part of the ROS nodes the paper ran (amcl, move_base with its
costmaps, pointcloud_to_laserscan): the trial calls :meth:`NavigationStack.update` once per control
period with the simulated time, and the stack reads the robot's devices through
:mod:`autotrans.interfaces` only (odometry, lidar, the fixed depth cameras; never the simulator's
ground truth) and commands the base.

Each update:

1. Odometry and a lidar scan (every 1 / ``navigation.lidar_scan_rate_hz`` s) go to the localiser,
   which updates itself when the robot has moved enough (amcl's update_min_d / update_min_a).
   After an update the map -> odom correction is taken anew, so the pose estimate between updates
   is that correction composed with the current odometry, as amcl's map -> odom transform gives it
   in ROS.
2. While a goal or a readjust is active: the fixed cameras' clouds become planar scans
   (pointcloud_to_laserscan) every 1 / ``navigation.camera_scan_rate_hz`` s, and the local
   costmap takes the latest lidar and camera observations every 1 / ``navigation.local_costmap_rate_hz``
   s (each source's latest observation, as costmap_2d's observation buffers with persistence 0).
   A lidar beam clears from the sensor to its hit; a beam with no return clears to the range limit
   only with ``navigation.clear_along_no_return`` (costmap_2d's inf_is_valid); camera beams with no
   return never clear (a camera bin is empty also where the camera does not look). The lidar and the
   cameras mark and clear separate obstacle layers (``low_obstacles.camera_obstacle_layer``), so the
   lidar's plane, which passes over what lies lower, does not erase what only the cameras saw.
3. move_base (:class:`~autotrans.skills.navigation.executive.MoveBase`) or the base readjuster gives
   the velocity, which goes to the base; a finished goal leaves the base stopped.

The parts are handed in through small Protocols (:class:`Localiser`, :class:`LocalCostmapLike`,
:class:`Readjuster`), so the stack is tested with fakes; ``autotrans.skills.navigation.assembly``
builds it from the real parts.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from autotrans.config import Config
from autotrans.interfaces import LaserScan, PointCloud, Pose2D, Robot
from autotrans.skills.navigation.executive import (
    ClearableCostmap,
    MoveBase,
    NavigationError,
    NavigationStatus,
    PlanReason,
)
from autotrans.skills.navigation.grid import LETHAL_OBSTACLE, Costmap

#: The local costmap's obstacle layers: the lidar's plane, and the fixed cameras' height band below it.
LIDAR_LAYER = "lidar"
CAMERA_LAYER = "cameras"

# --------------------------------------------------------------------------------------------------
# The parts, as the stack sees them
# --------------------------------------------------------------------------------------------------


class Localiser(Protocol):
    """The particle filter (amcl): map-frame pose from odometry and laser scans."""

    def initialise(self, pose: Pose2D, covariance: np.ndarray) -> None:
        """Start from ``pose`` with a (3, 3) covariance over x, y, yaw."""
        ...

    def update(self, odom_pose: Pose2D, scan: LaserScan, lidar_in_base: Pose2D) -> bool:
        """Take odometry and a scan; True when the filter updated (it moved enough)."""
        ...

    def estimate(self) -> tuple[Pose2D, np.ndarray]:
        """The pose estimate (map frame) and its (3, 3) covariance."""
        ...


class LocalCostmapLike(ClearableCostmap, Protocol):
    """The local costmap: a rolling window around the robot fed with observations."""

    def update(self, robot_pose: Pose2D, observations: Sequence[Any]) -> None:
        """Move the window to ``robot_pose`` and clear, then mark, the observations."""
        ...


class ObservationFactory(Protocol):
    """Makes one local-costmap observation: the sensor's origin, the hits to mark, the ray ends to clear to."""

    def __call__(self, origin: tuple[float, float], points: np.ndarray, clear_to: np.ndarray, layer: str) -> Any:
        """The observation (world frame) for the obstacle layer ``layer``."""
        ...


class ReadjusterCommand(Protocol):
    """One period of a readjust: the velocity, and once it has ended, why (``outcome``, an enum member)."""

    @property
    def linear(self) -> float:
        """Forward speed (m/s)."""
        ...

    @property
    def angular(self) -> float:
        """Turn rate (rad/s)."""
        ...

    @property
    def finished(self) -> bool:
        """Whether the readjust has ended."""
        ...

    @property
    def outcome(self) -> enum.Enum | None:
        """Why it ended (SATISFIED, TIME_LIMIT, DISTANCE_LIMIT, ANGLE_LIMIT), None while it runs."""
        ...


class Readjuster(Protocol):
    """The base readjust (readjust.BaseReadjuster): the paper's rule on the camera scans' means, bounded."""

    def start(self, now: float, odom_pose: Pose2D) -> None:
        """Begin at ``now`` from the odometry pose ``odom_pose``."""
        ...

    def update(self, now: float, mu_left: float, mu_right: float, odom_pose: Pose2D) -> ReadjusterCommand:
        """The command for the latest mean distances (m) of the left and right camera scans."""
        ...


@dataclass
class NavigationParts:
    """Everything the stack composes, built by ``assembly.build_navigation_stack`` (or by a test).

    Attributes:
        localiser: the particle filter on the prior map.
        local_costmap: the rolling local costmap (move_base reads and clears it too).
        move_base: the executive, with the global planner and the local planner inside.
        cloud_to_scan: a base-frame cloud to a base-frame planar scan (pointcloud_to_laserscan).
        mean_distance: a scan's mean distance from a point of its frame (the camera that saw it), inf when it
            has no return (the readjust rule's mu).
        make_readjuster: a fresh readjuster for a target ("objects" or "bin"), started by the stack.
        make_observation: builds the local costmap's observations.
        expect_target: tells the global planner what the next goal faces ("objects", "bin" or None: nothing
            known), so that the approach is chosen as if the cameras already saw it; None: not supported.
    """

    localiser: Localiser
    local_costmap: LocalCostmapLike
    move_base: MoveBase
    cloud_to_scan: Callable[[PointCloud], LaserScan]
    mean_distance: Callable[[LaserScan, tuple[float, float]], float]
    make_readjuster: Callable[[str], Readjuster]
    make_observation: ObservationFactory
    expect_target: Callable[[str | None], None] | None = None


#: The readjust's outcome while it runs, and when it was cancelled (the readjuster's own outcomes end it otherwise).
RUNNING = "RUNNING"
CANCELLED = "CANCELLED"


@dataclass(frozen=True)
class ReadjustState:
    """How the readjust stands: RUNNING, CANCELLED or the readjuster's outcome (SATISFIED, TIME_LIMIT, ...).

    Attributes:
        outcome: the outcome's name.
        message: what happened, in words.
        mu_left: the left camera scan's mean distance it last saw (m; inf when it saw nothing).
        mu_right: the same for the right camera.
    """

    outcome: str
    message: str
    mu_left: float = math.inf
    mu_right: float = math.inf

    @property
    def running(self) -> bool:
        """Whether the readjust goes on."""
        return self.outcome == RUNNING


# --------------------------------------------------------------------------------------------------
# Helpers
# --------------------------------------------------------------------------------------------------


def initial_covariance(sigma_xy: float, sigma_yaw: float) -> np.ndarray:
    """The (3, 3) diagonal covariance of an initial pose (amcl's initial_cov_xx, _yy, _aa)."""
    return np.diag([sigma_xy**2, sigma_xy**2, sigma_yaw**2])


def scan_points(scan: LaserScan, sensor: Pose2D, clear_no_return: bool) -> tuple[np.ndarray, np.ndarray]:
    """A scan's hits and clearing ray ends in the world, given the sensor's world pose.

    Returns:
        ``(hits, clear_to)``: (N, 2) world points of the beams with a return inside the scan's range
        band, and the (M, 2) ends to clear to: the hits, plus the beams with no return at the range
        limit when ``clear_no_return``.
    """
    ranges = np.asarray(scan.ranges, dtype=float)
    angles = scan.angles
    hit = np.isfinite(ranges) & (ranges >= scan.range_min) & (ranges <= scan.range_max)
    reach = np.where(hit, ranges, scan.range_max)
    keep_clear = hit.copy()
    if clear_no_return and math.isfinite(scan.range_max):
        keep_clear |= np.isposinf(ranges) | (np.isfinite(ranges) & (ranges > scan.range_max))
    c, s = math.cos(sensor.yaw), math.sin(sensor.yaw)
    local_x, local_y = reach * np.cos(angles), reach * np.sin(angles)
    world = np.column_stack([sensor.x + c * local_x - s * local_y, sensor.y + s * local_x + c * local_y])
    return world[hit], world[keep_clear]


class ObstacleOverlay:
    """The global costmap with the obstacles seen now added: what the global planner plans on.

    move_base's global costmap has an obstacle layer too, so a path is planned around an obstacle the
    prior map lacks. Added to the static map's obstacles: the local costmap's LETHAL cells and the hits of
    its last observations out to ``obstacle_range`` from their sensor (the lidar sees far beyond the local
    window), each unless it lies within ``static_tolerance`` of a static obstacle (then it is that wall,
    seen with a small pose error). The whole is inflated anew with the global costmap's inflation; the
    result keeps the static map's unknown cells (combined by maximum, as costmap_2d's layers).

    Args:
        static: the global costmap of the prior map.
        reinflate: the global costmap's inflation of a (rows, cols) lethal mask, e.g. ``costmap.inflate``
            with the global radii.
        obstacle_range: how far from their sensor the observations' hits count (m); 0: none of them.
        static_tolerance: how near a static obstacle a hit is taken for it (m); at least one cell.
    """

    def __init__(
        self,
        static: Costmap,
        reinflate: Callable[[np.ndarray], np.ndarray],
        obstacle_range: float = 0.0,
        static_tolerance: float = 0.0,
    ) -> None:
        self.static = static
        self.reinflate = reinflate
        self.obstacle_range = obstacle_range
        from scipy import (
            ndimage,
        )  # here, not at the top: the tree registry imports this module, and `list` must stay light

        self.static_lethal = np.asarray(static.costs == LETHAL_OBSTACLE)
        resolution = static.geometry.resolution
        distance = ndimage.distance_transform_edt(~self.static_lethal) * resolution  # centre to centre (m)
        # At least the diagonal neighbours: the local window's copy of a wall may fall a cell off the global grid's.
        self._near_static = np.asarray(distance <= max(static_tolerance, math.sqrt(2.0) * resolution) + 1e-9)

    def costmap(self, local: Costmap, observations: Sequence[Any] = ()) -> Costmap:
        """The planning costmap with the obstacles of ``local`` and of ``observations``.

        Args:
            local: the local costmap.
            observations: sensor observations, each with ``origin`` (x, y) and ``points`` (N, 2) world hits.

        Returns:
            The static costmap when nothing new is seen, else the static map's obstacles and the new ones,
            inflated.
        """
        rows, cols = np.nonzero(local.costs == LETHAL_OBSTACLE)
        points = [local.geometry.cell_to_world(rows, cols)]
        if self.obstacle_range > 0.0:
            for observation in observations:
                hits = np.asarray(observation.points, dtype=float).reshape(-1, 2)
                near = np.hypot(*(hits - np.asarray(observation.origin, dtype=float)).T) < self.obstacle_range
                points.append(hits[near])
        world = np.concatenate(points)
        if len(world) == 0:
            return self.static
        grid_rows, grid_cols = self.static.geometry.world_to_cell(world)
        inside = self.static.geometry.contains(grid_rows, grid_cols)
        grid_rows, grid_cols = grid_rows[inside], grid_cols[inside]
        new = ~self._near_static[grid_rows, grid_cols]
        if not new.any():
            return self.static
        lethal = self.static_lethal.copy()
        lethal[grid_rows[new], grid_cols[new]] = True
        costs = np.maximum(self.static.costs, np.asarray(self.reinflate(lethal), dtype=np.uint8))
        return Costmap(self.static.geometry, costs)


# --------------------------------------------------------------------------------------------------
# The stack
# --------------------------------------------------------------------------------------------------


class NavigationStack:
    """Localisation, local costmap, move_base and the base readjust on one robot (see the module docstring).

    Args:
        robot: the robot's devices.
        parts: the navigation parts.
        config: the run's configuration (``navigation``, ``robot.lidar_position``).
    """

    def __init__(self, robot: Robot, parts: NavigationParts, config: Config) -> None:
        self.robot = robot
        self.parts = parts
        self.config = config.navigation
        lidar = config.robot.lidar_position
        self.lidar_in_base = Pose2D(lidar[0], lidar[1], 0.0)
        missing = [name for name in self.config.camera_scan_sources if name not in robot.cameras]
        if missing:
            raise ValueError(
                f"navigation.camera_scan_sources names {', '.join(missing)}, which the robot lacks "
                f"(it has {', '.join(sorted(robot.cameras))})"
            )
        self._map_from_odom = Pose2D(0.0, 0.0, 0.0)
        self._localised = False
        self._next_lidar = 0.0
        self._scan: LaserScan | None = None
        self._next_costmap = 0.0
        self._next_cameras = 0.0
        self._fresh_cameras = False
        self._lidar_observation: Any = None
        # Each camera's last scan (base frame) and where the camera stands in that frame.
        self._camera_scans: dict[str, tuple[LaserScan, tuple[float, float]]] = {}
        self._camera_observations: dict[str, Any] = {}
        # The cameras see below the lidar's plane: their own obstacle layer, unless configured to share the lidar's.
        self._camera_layer = CAMERA_LAYER if config.low_obstacles.camera_obstacle_layer else LIDAR_LAYER
        self._readjuster: Readjuster | None = None
        self._readjust_target = ""
        self._readjust = ReadjustState(CANCELLED, "no readjust yet")
        self._readjust_command = (0.0, 0.0)

    @property
    def move_base(self) -> MoveBase:
        """The executive."""
        return self.parts.move_base

    @property
    def last_scan(self) -> LaserScan | None:
        """The lidar scan the stack read last (localisation and the local costmap use it); None before the first."""
        return self._scan

    # -- localisation ------------------------------------------------------------------------------

    def initialise(self, pose: Pose2D, covariance: np.ndarray | None = None) -> None:
        """Start localisation at ``pose`` (map frame); the covariance defaults to ``navigation.initial_sigma_*``."""
        if covariance is None:
            covariance = initial_covariance(self.config.initial_sigma_xy, self.config.initial_sigma_yaw)
        self.parts.localiser.initialise(pose, covariance)
        self._map_from_odom = pose.compose(self.robot.odometry.pose().inverse())
        self._localised = True

    def pose(self) -> Pose2D:
        """The robot's pose estimate (map frame): the localiser's correction composed with the odometry."""
        return self._map_from_odom.compose(self.robot.odometry.pose())

    def covariance(self) -> np.ndarray:
        """The localiser's (3, 3) covariance of its last estimate."""
        return self.parts.localiser.estimate()[1]

    # -- goals -------------------------------------------------------------------------------------

    def start(self, goal: Pose2D, target: str | None = None) -> None:
        """Drive to ``goal`` (map frame), replacing any goal or readjust in progress.

        Args:
            goal: where to go.
            target: what the goal faces, ``facing_distance`` ahead ("objects" at a pick point, "bin" at a drop
                point); None: nothing known.
        """
        if self.parts.expect_target is not None:
            self.parts.expect_target(target)
        self._stop_readjust()
        now = self.robot.clock.now()
        self.move_base.start(goal, now, self.pose())
        self._observe_now(now)

    def status(self) -> NavigationStatus:
        """The goal's status."""
        return self.move_base.status

    def cancel(self) -> None:
        """Give up the goal in progress and stop the base."""
        if self.move_base.status == NavigationStatus.ACTIVE:
            self.move_base.cancel()
            self.robot.base.command_velocity(0.0, 0.0)

    def plans(self) -> int:
        """How many plans the current goal has needed."""
        return len(self.move_base.plans)

    def plan_reasons(self) -> tuple[PlanReason, ...]:
        """Why each plan of the current goal was made."""
        return self.move_base.plan_reasons

    def error(self) -> tuple[NavigationError, str]:
        """Why the goal was aborted (NONE when it was not) and the executive's last message."""
        return self.move_base.error, self.move_base.message

    # -- base readjust -----------------------------------------------------------------------------

    def start_readjust(self, target: str) -> None:
        """Readjust the base toward the ``target`` ("objects" or "bin") seen by the fixed cameras."""
        self.cancel()
        now = self.robot.clock.now()
        self._readjuster = self.parts.make_readjuster(target)
        self._readjuster.start(now, self.robot.odometry.pose())
        self._readjust_target = target
        self._readjust = ReadjustState(RUNNING, f"readjusting toward the {target}")
        self._readjust_command = (0.0, 0.0)
        self._observe_now(now)

    def readjust_state(self) -> ReadjustState:
        """How the readjust stands."""
        return self._readjust

    def cancel_readjust(self) -> None:
        """Stop a readjust in progress and the base."""
        if self._readjuster is not None:
            self._stop_readjust()
            self.robot.base.command_velocity(0.0, 0.0)

    def _stop_readjust(self) -> None:
        if self._readjuster is not None:
            self._readjuster = None
            self._readjust = ReadjustState(CANCELLED, "cancelled")

    # -- the control period ------------------------------------------------------------------------

    def _observe_now(self, now: float) -> None:
        self._next_cameras = now
        self._next_costmap = now

    def update(self, now: float) -> None:
        """One control period: localise, observe, and command the base (see the module docstring)."""
        odom = self.robot.odometry.pose()
        velocity = self.robot.odometry.velocity()
        if now >= self._next_lidar - 1e-9:
            self._scan = self.robot.lidar.scan()
            self._next_lidar = now + 1.0 / self.config.lidar_scan_rate_hz
            if self._localised and self.parts.localiser.update(odom, self._scan, self.lidar_in_base):
                estimate, _ = self.parts.localiser.estimate()
                self._map_from_odom = estimate.compose(odom.inverse())
        pose = self._map_from_odom.compose(odom)
        navigating = self.move_base.status == NavigationStatus.ACTIVE
        if not (navigating or self._readjuster is not None):
            return
        if now >= self._next_cameras - 1e-9:
            self._observe_cameras(pose)
            self._next_cameras = now + 1.0 / self.config.camera_scan_rate_hz
        if now >= self._next_costmap - 1e-9 and self._scan is not None:
            sensor = pose.compose(self.lidar_in_base)
            hits, clear_to = scan_points(self._scan, sensor, self.config.clear_along_no_return)
            self._lidar_observation = self.parts.make_observation(
                origin=(sensor.x, sensor.y), points=hits, clear_to=clear_to, layer=LIDAR_LAYER
            )
            observations = [self._lidar_observation, *self._camera_observations.values()]
            self.parts.local_costmap.update(pose, observations)
            self._next_costmap = now + 1.0 / self.config.local_costmap_rate_hz
        if self._readjuster is not None:
            self._step_readjust(now, odom)
        else:
            command = self.move_base.step(now, pose, velocity)
            self.robot.base.command_velocity(command.linear, command.angular)

    def _observe_cameras(self, pose: Pose2D) -> None:
        for name in self.config.camera_scan_sources:
            cloud = self.robot.cameras[name].capture(frame="base")
            scan = self.parts.cloud_to_scan(cloud)
            viewpoint = cloud.viewpoints[0] if len(cloud.viewpoints) else np.zeros(3)
            self._camera_scans[name] = (scan, (float(viewpoint[0]), float(viewpoint[1])))
            origin = pose.compose(Pose2D(float(viewpoint[0]), float(viewpoint[1]), 0.0))
            hits, _ = scan_points(scan, pose, clear_no_return=False)
            self._camera_observations[name] = self.parts.make_observation(
                origin=(origin.x, origin.y), points=hits, clear_to=hits, layer=self._camera_layer
            )
        self._fresh_cameras = True

    def camera_distances(self) -> tuple[float, float]:
        """The mean distances (m) of the first two camera scans, each from its camera; inf unseen.

        These are the readjust rule's mu_l and mu_r.
        """
        names = self.config.camera_scan_sources
        values = [
            self.parts.mean_distance(*self._camera_scans[name]) if name in self._camera_scans else math.inf
            for name in names[:2]
        ]
        while len(values) < 2:
            values.append(math.inf)
        return values[0], values[1]

    def _step_readjust(self, now: float, odom: Pose2D) -> None:
        assert self._readjuster is not None
        if self._fresh_cameras:
            # The rule decides on observations: a new pair of scans, a new decision; the command holds between.
            self._fresh_cameras = False
            mu_left, mu_right = self.camera_distances()
            command = self._readjuster.update(now, mu_left, mu_right, odom)
            seen = f"mu_l {mu_left:.2f} m, mu_r {mu_right:.2f} m"
            if command.finished:
                outcome = command.outcome.name if command.outcome is not None else "SATISFIED"
                self._readjust = ReadjustState(
                    outcome, f"{outcome.lower().replace('_', ' ')} ({seen})", mu_left, mu_right
                )
                self._readjuster = None
                self._readjust_command = (0.0, 0.0)
            else:
                self._readjust = ReadjustState(
                    RUNNING, f"readjusting toward the {self._readjust_target} ({seen})", mu_left, mu_right
                )
                self._readjust_command = (command.linear, command.angular)
        self.robot.base.command_velocity(*self._readjust_command)
