"""Mapping a simulated world: drive the robot along the world's exploration route and build its map.

``build_map(MapBuildSpec(...))`` opens the world (the street, the pile, the bin and the robot at
the world's start, no tree), drives the robot along the route, hands every odometry reading and,
whenever the mapper asks for one, a lidar scan to
:class:`~autotrans.skills.navigation.mapping.OccupancyMapper`, and returns the map with what the
drive cost and how far the odometry drifted.

The driver steers on the simulator's true pose, a stand-in for a tele-operator who steers by eye;
the map itself is built only from odometry and lidar. The map frame is the world frame, anchored
at the start pose the world file names (the one place a surveyor marks by hand).

:func:`map_quality` compares a map with the world's true occupancy.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace

import numpy as np
from scipy.ndimage import distance_transform_edt, maximum_filter

from autotrans.config import Config
from autotrans.errors import InputError
from autotrans.interfaces import LaserScan, Pose2D, wrap_angle
from autotrans.interrupts import INTERRUPTS
from autotrans.sim.worlds import WorldSpec, load_world
from autotrans.skills.navigation.grid import FREE, OCCUPIED, UNKNOWN, OccupancyGrid
from autotrans.skills.navigation.mapping import OccupancyMapper

Route = tuple[tuple[float, float], ...]

#: The pile a session must hold while the world is surveyed: the steel tools, because light garbage rolls
#: and blows across the streets over a long drive and ends under the robot; tools stay put, below the lidar.
SURVEY_OBJECTS = "tools"


@dataclass(frozen=True)
class MapBuildSpec:
    """What to map.

    Attributes:
        world: a world name (``assets/worlds``) or a world file.
        seed: fixes the odometry's errors, the sensor noise and the scene.
        config: the configuration (sections ``mapping`` and ``map_survey``).
        route: waypoints (x, y) to drive through after the start; the world's ``route`` when None.
        objects: the object set piled at the pick point while the world is surveyed.
    """

    world: str = "dock"
    seed: int = 0
    config: Config = field(default_factory=Config)
    route: Route | None = None
    objects: str = SURVEY_OBJECTS


@dataclass(frozen=True)
class Drift:
    """How far a pose estimate ended from the truth."""

    position: float
    heading: float

    def __str__(self) -> str:
        return f"{self.position:.3f} m, {math.degrees(self.heading):.2f} deg"


@dataclass(frozen=True)
class MapBuildResult:
    """A built map and what building it took.

    Attributes:
        grid: the map (world frame).
        world: the world mapped.
        route: the waypoints driven, the start first.
        completed: whether the robot reached the route's end within ``map_survey.survey_time_limit``.
        distance: metres driven (true).
        sim_time: simulated seconds of the drive.
        wall_time: wall-clock seconds of the whole build, world included.
        mapping_time: wall-clock seconds the mapper took.
        updates: scans that went into the map.
        matches_accepted: scan matches that corrected the odometry.
        matches_tried: scan matches tried.
        odometry_drift: where the odometry alone ended, against the truth.
        matched_drift: where the scan-matched estimate ended, against the truth.
        collisions: how often the base had to stop against something.
        readings: every (odometry pose, scan) the mapper used, in order.
        true_poses: the true base pose at each reading.
    """

    grid: OccupancyGrid
    world: WorldSpec
    route: Route
    completed: bool
    distance: float
    sim_time: float
    wall_time: float
    mapping_time: float
    updates: int
    matches_accepted: int
    matches_tried: int
    odometry_drift: Drift
    matched_drift: Drift
    collisions: int
    readings: tuple[tuple[Pose2D, LaserScan], ...]
    true_poses: tuple[Pose2D, ...]


def _drift(estimate: Pose2D, truth: Pose2D) -> Drift:
    return Drift(estimate.distance_to(truth), abs(wrap_angle(estimate.yaw - truth.yaw)))


def check_route(world: WorldSpec, route: Route, clearance: float) -> None:
    """Refuse a route the robot cannot drive: a leg that passes closer than ``clearance`` to an obstacle.

    Raises:
        InputError: naming the leg and the place, or the world without a route.
    """
    if not route:
        raise InputError(
            f"{world.source or world.name}: the world has no exploration route; add 'route': [[x, y], ...] "
            "(waypoints through free space from the start) to its file"
        )
    points = [world.start[:2], *route]
    for index, (a, b) in enumerate(zip(points, points[1:], strict=False)):
        length = math.hypot(b[0] - a[0], b[1] - a[1])
        fractions = np.linspace(0.0, 1.0, max(int(math.ceil(length / (clearance / 4.0))), 1) + 1)
        xs, ys = a[0] + fractions * (b[0] - a[0]), a[1] + fractions * (b[1] - a[1])
        close = np.nonzero(world.clearance(xs, ys) < clearance)[0]
        if len(close):
            x, y = xs[close[0]], ys[close[0]]
            raise InputError(
                f"{world.source or world.name}: route[{index}] passes ({x:.2f}, {y:.2f}), closer than the robot's "
                f"half width {clearance:.2f} m to an obstacle; move the waypoint or add one around it"
            )


def build_map(spec: MapBuildSpec) -> MapBuildResult:
    """Drive the route, record odometry and lidar, and build the map.

    Raises:
        InputError: for an unknown world, a world without a route, or a route the robot does not fit along.
    """
    from autotrans.sim.session import open_session

    started = time.perf_counter()
    config = spec.config
    survey = config.map_survey
    world = load_world(spec.world)
    route = spec.route if spec.route is not None else world.route
    check_route(world, route, config.robot.base_size[1] / 2.0)
    lidar = config.robot.lidar_position
    mapper = OccupancyMapper(config.mapping, Pose2D(lidar[0], lidar[1], 0.0), Pose2D(*world.start))
    readings: list[tuple[Pose2D, LaserScan]] = []
    true_poses: list[Pose2D] = []

    with open_session(config, spec.seed, spec.world, spec.objects) as session:
        INTERRUPTS.check()  # native code may have swallowed a Ctrl-C while the world was built
        session.remove_bin()  # the trials place the bin where they drop; the map must not hold it
        robot, sim = session.robot, session.world
        if robot.lidar is None:
            raise RuntimeError("the simulated robot has no lidar attached")
        period = sim.substeps * sim.dt
        start_time = sim.clock.now()
        speed = min(survey.survey_speed, config.base.max_linear)
        waypoint = 0
        distance = 0.0
        last = robot.base_pose()
        stopping = 0
        # Once the last waypoint is reached the robot brakes: four time constants of the caster lag leave
        # under 2 % of its speed, and then the drive ends.
        still_periods = int(math.ceil(config.base.caster_lag * 4.0 / period)) + 1
        periods_per_second = max(int(round(1.0 / period)), 1)
        periods = 0

        def record() -> None:
            odom = robot.odometry.pose()
            if mapper.needs_update(odom):
                assert robot.lidar is not None
                scan = robot.lidar.scan()
                mapper.add(odom, scan)
                readings.append((odom, scan))
                true_poses.append(robot.base_pose())

        record()
        while sim.clock.now() - start_time < survey.survey_time_limit and stopping < still_periods:
            pose = robot.base_pose()
            while waypoint < len(route) and math.dist(route[waypoint], (pose.x, pose.y)) < (
                survey.survey_waypoint_tolerance
            ):
                waypoint += 1
            if waypoint >= len(route):
                robot.base.command_velocity(0.0, 0.0)
                stopping += 1
            else:
                target = route[waypoint]
                error = wrap_angle(math.atan2(target[1] - pose.y, target[0] - pose.x) - pose.yaw)
                turn = float(
                    np.clip(survey.survey_heading_gain * error, -config.base.max_angular, config.base.max_angular)
                )
                forward = 0.0 if abs(error) > survey.survey_turn_in_place else speed * math.cos(error)
                robot.base.command_velocity(forward, turn)
            sim.step()
            now = robot.base_pose()
            distance += now.distance_to(last)
            last = now
            record()
            periods += 1
            if periods % periods_per_second == 0:  # once a simulated second: a Ctrl-C native code swallowed
                INTERRUPTS.check()
        # The last pose counts whether or not the robot moved enough for the mapper to use its scan.
        final_odom = robot.odometry.pose()
        truth = robot.base_pose()
        result = MapBuildResult(
            grid=mapper.occupancy_grid(),
            world=world,
            route=((world.start[0], world.start[1]), *route),
            completed=waypoint >= len(route),
            distance=distance,
            sim_time=sim.clock.now() - start_time,
            wall_time=0.0,
            mapping_time=mapper.wall_time,
            updates=mapper.updates,
            matches_accepted=sum(match.accepted for match in mapper.matches),
            matches_tried=len(mapper.matches),
            odometry_drift=_drift(mapper.odometry_pose_for(final_odom), truth),
            matched_drift=_drift(mapper.pose_for(final_odom), truth),
            collisions=robot.collision_count,
            readings=tuple(readings),
            true_poses=tuple(true_poses),
        )
    return replace(result, wall_time=time.perf_counter() - started)


@dataclass(frozen=True)
class MapQuality:
    """How a map compares with the world's true occupancy (cells of the map's size).

    Attributes:
        obstacle_not_free: of the world's obstacle cells, the fraction the map holds occupied or unknown.
        wall_mapped: of the faces of obstacles the lidar can see (taller than its mount) near the route,
            where the map has seen anything within one cell, the fraction with an occupied cell within one cell.
        free_marked_occupied: of the free cells near the route (two cells or more from any obstacle), the
            fraction the map marks occupied.
        street_free: of the free cells close to the route (the streets driven), the fraction mapped free.
        wall_cells: how many wall-face cells were judged.
        free_cells: how many free cells were judged.
    """

    obstacle_not_free: float
    wall_mapped: float
    free_marked_occupied: float
    street_free: float
    wall_cells: int
    free_cells: int

    def summary(self) -> str:
        """One line for people."""
        return (
            f"obstacle cells not free {self.obstacle_not_free:.1%}; wall faces mapped within one cell "
            f"{self.wall_mapped:.1%} of {self.wall_cells}; free cells marked occupied {self.free_marked_occupied:.2%} "
            f"of {self.free_cells}; streets free {self.street_free:.1%}"
        )


def map_quality(
    grid: OccupancyGrid, world: WorldSpec, route: Route, config: Config, lidar_height: float | None = None
) -> MapQuality:
    """Compare ``grid`` with ``world``'s true occupancy near ``route`` (the start first).

    Args:
        grid: the map, in the world frame.
        world: the world it maps.
        route: the driven waypoints, the start first.
        config: ``map_survey`` sets how far from the route cells are judged.
        lidar_height: obstacles lower than this are invisible to the lidar; ``robot.lidar_position``'s z when None.
    """
    survey = config.map_survey
    delta = grid.geometry.resolution
    height = config.robot.lidar_position[2] if lidar_height is None else lidar_height
    occupied, (x0, y0) = world.occupancy(delta)
    rows, cols = occupied.shape
    centres_x = x0 + (np.arange(cols) + 0.5) * delta
    centres_y = y0 + (np.arange(rows) + 0.5) * delta
    gx, gy = np.meshgrid(centres_x, centres_y)
    tall = np.zeros(occupied.shape, dtype=bool)
    for box in world.obstacles:
        if box.size[2] > height:
            tall |= box.distance(gx, gy) <= 0.0
    # The map's value at every world cell (unknown off the map).
    map_rows, map_cols = grid.geometry.world_to_cell(np.column_stack([gx.ravel(), gy.ravel()]))
    inside = grid.geometry.contains(map_rows, map_cols)
    values = np.full(gx.size, UNKNOWN, dtype=np.int8)
    values[inside] = grid.data[map_rows[inside], map_cols[inside]]
    mapped = values.reshape(occupied.shape)
    # Distance of every cell to the route's legs.
    on_route = np.zeros(occupied.shape, dtype=bool)
    for a, b in zip(route, route[1:], strict=False):
        count = max(int(math.ceil(math.dist(a, b) / (delta / 2.0))), 1) + 1
        xs, ys = np.linspace(a[0], b[0], count), np.linspace(a[1], b[1], count)
        r = np.clip(np.floor((ys - y0) / delta).astype(int), 0, rows - 1)
        c = np.clip(np.floor((xs - x0) / delta).astype(int), 0, cols - 1)
        on_route[r, c] = True
    to_route = distance_transform_edt(~on_route) * delta
    to_obstacle = distance_transform_edt(~occupied) * delta
    near = to_route <= survey.quality_sight_range

    face = tall & (maximum_filter((~occupied).astype(np.uint8), size=3) > 0)
    seen_nearby = maximum_filter((mapped != UNKNOWN).astype(np.uint8), size=3) > 0
    occupied_nearby = maximum_filter((mapped == OCCUPIED).astype(np.uint8), size=3) > 0
    judged_faces = face & near & seen_nearby
    free = ~occupied & (to_obstacle >= 2.0 * delta) & near
    street = ~occupied & (to_obstacle >= 2.0 * delta) & (to_route <= survey.quality_street_width)

    def fraction(part: np.ndarray, whole: np.ndarray) -> float:
        count = int(whole.sum())
        return float((part & whole).sum()) / count if count else float("nan")

    return MapQuality(
        obstacle_not_free=fraction(mapped != FREE, occupied),
        wall_mapped=fraction(occupied_nearby, judged_faces),
        free_marked_occupied=fraction(mapped == OCCUPIED, free),
        street_free=fraction(mapped == FREE, street),
        wall_cells=int(judged_faces.sum()),
        free_cells=int(free.sum()),
    )
