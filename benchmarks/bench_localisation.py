"""Localisation: the particle filter's update time, and its error against ground truth while driving in the dock world.

Two parts:
- update time: one filter update (motion model, likelihood field on the 30 of 381 beams, resampling every
  second update, the cluster estimate) with the particle count held at 500 and at 2000, on the dock map
  and a 381-beam scan the simulated LMS511 took there. Target on 2 cores: <= 5 ms at 500 particles.
- error while driving: the simulated robot drives a loop through the dock world's streets and yard at
  0.5 m/s (a simple follower on its true pose steers it), with the default (realistic) disturbance profile:
  drifting odometry, the lidar's bias and noise. The filter, started at the true start pose with amcl's
  default initial covariance, gets odometry and every lidar scan (10 Hz); at every scan the map pose it
  gives (its map -> odom transform applied to the odometry) is compared with the true pose. Targets:
  median position error <= 0.10 m and median heading error <= 3 degrees.

The map: assets/maps/dock.yaml when it exists; otherwise the dock world's obstacles are rasterised at
0.05 m as a map built from this lidar would hold them: only those that reach the lidar's height (kerbs
lower than the scan plane are left out), their outlines occupied and their insides unknown.

Run: python benchmarks/bench_localisation.py [--seeds 0 1 2] [--repeats 200]   (--seeds with no seed: time only)
Prints a table and writes benchmarks/results/bench_localisation.json.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import statistics
import time
from pathlib import Path

import numpy as np
import report  # benchmarks/report.py, beside this script
from scipy import ndimage

from autotrans.config import Config
from autotrans.interfaces import LaserScan, Pose2D, wrap_angle
from autotrans.sim.session import open_session
from autotrans.sim.worlds import WorldSpec, load_world
from autotrans.skills.navigation.amcl import ParticleFilter
from autotrans.skills.navigation.grid import FREE, OCCUPIED, UNKNOWN, GridGeometry, OccupancyGrid
from autotrans.skills.navigation.map_io import load_map

MAP_FILE = Path(__file__).resolve().parent.parent / "assets" / "maps" / "dock.yaml"
RESOLUTION = 0.05
# A loop through the main street, past the yard and back (x east, y north, m), clear of every obstacle.
ROUTE = [(18.0, 8.0), (27.0, 12.0), (30.0, 15.5), (38.0, 12.0), (47.0, 8.5), (40.0, 6.0), (25.0, 6.5), (10.0, 7.0)]
SPEED = 0.5  # the paper's drive speed (m/s)
SCAN_PERIODS = 4  # one scan every 4 control periods: 10 Hz at 40 Hz
TARGET_UPDATE_MS = 5.0
TARGET_POSITION_M = 0.10
TARGET_HEADING_DEG = 3.0


def dock_map(spec: WorldSpec, lidar_height: float) -> tuple[OccupancyGrid, str]:
    """The map the filter localises on, and where it came from."""
    if MAP_FILE.exists():
        return load_map(MAP_FILE), str(MAP_FILE)
    x0, y0, x1, y1 = spec.bounds
    geometry = GridGeometry(
        int(math.ceil((x1 - x0) / RESOLUTION)), int(math.ceil((y1 - y0) / RESOLUTION)), RESOLUTION, Pose2D(x0, y0)
    )
    centres = geometry.cell_to_world(*np.indices(geometry.shape).reshape(2, -1))
    occupied = np.zeros(len(centres), dtype=bool)
    for box in spec.obstacles:
        if box.size[2] >= lidar_height:
            occupied |= box.distance(centres[:, 0], centres[:, 1]) <= 0.0
    occupied = occupied.reshape(geometry.shape)
    # A lidar maps surfaces, not solids: only the obstacles' outlines are occupied, their insides unknown
    # (with solid insides, beams of a wrong pose that end inside a building would count as hits).
    outline = occupied & ~ndimage.binary_erosion(occupied, border_value=1)
    data = np.where(outline, OCCUPIED, np.where(occupied, UNKNOWN, FREE)).astype(np.int8)
    return OccupancyGrid(geometry, data), (
        "rasterised from the dock world's obstacles at least as tall as the lidar: outlines occupied, insides unknown"
    )


def steer(pose: Pose2D, target: tuple[float, float], config: Config) -> tuple[float, float]:
    """A follower on the true pose: turn toward the target, slow down while the heading is far off."""
    error = wrap_angle(math.atan2(target[1] - pose.y, target[0] - pose.x) - pose.yaw)
    angular = max(-config.base.max_angular, min(config.base.max_angular, 1.5 * error))
    linear = SPEED * max(0.0, math.cos(error)) ** 4
    return linear, angular


def bench_update(grid: OccupancyGrid, scan: LaserScan, lidar: Pose2D, count: int, repeats: int) -> dict[str, float]:
    """Wall time of ParticleFilter.update with the particle count held at ``count``."""
    config = dataclasses.replace(Config().amcl, min_particles=count, max_particles=count)
    pf = ParticleFilter(grid, config, np.random.default_rng(0))
    start = Pose2D(6.0, 8.0, 0.0)
    pf.initialise(start, np.diag([0.25, 0.25, (math.pi / 12) ** 2]))
    samples = []
    for i in range(repeats):
        # Each odometry pose is past update_min_d from the last, so every call is a full update.
        odom = Pose2D(0.25 * (i + 1), 0.0, 0.0)
        begin = time.perf_counter()
        updated = pf.update(odom, scan, lidar)
        samples.append(time.perf_counter() - begin)
        assert updated and pf.particle_count == count
    ms = np.array(samples) * 1000.0
    return {"particles": count, "median_ms": float(np.median(ms)), "p95_ms": float(np.percentile(ms, 95))}


def bench_drive(config: Config, seed: int, grid: OccupancyGrid) -> tuple[list[float], list[float], dict[str, float]]:
    """Drive the route with the filter running: position (m) and heading (deg) errors at every scan, and a summary."""
    lidar = Pose2D(config.robot.lidar_position[0], config.robot.lidar_position[1], 0.0)
    with open_session(config, seed, world="dock", object_set="tools") as session:
        robot, world = session.robot, session.world
        assert robot.lidar is not None
        pf = ParticleFilter(grid, config.amcl, np.random.default_rng(seed))
        pf.initialise(robot.base_pose(), np.diag([0.25, 0.25, (math.pi / 12) ** 2]))
        position, heading, update_ms, counts = [], [], [], []
        travelled, last = 0.0, robot.base_pose()
        target, period = 0, 0
        while target < len(ROUTE):
            truth = robot.base_pose()
            if truth.distance_to(Pose2D(*ROUTE[target])) < 0.5:
                target += 1
                continue
            robot.base.command_velocity(*steer(truth, ROUTE[target], config))
            world.step()
            period += 1
            if period % SCAN_PERIODS:
                continue
            truth = robot.base_pose()
            travelled += truth.distance_to(last)
            last = truth
            odom = robot.odometry.pose()
            scan = robot.lidar.scan()
            begin = time.perf_counter()
            if pf.update(odom, scan, lidar):
                update_ms.append((time.perf_counter() - begin) * 1000.0)
                counts.append(pf.particle_count)
            estimate = pf.map_pose(odom)
            assert estimate is not None
            position.append(estimate.distance_to(truth))
            heading.append(math.degrees(abs(wrap_angle(estimate.yaw - truth.yaw))))
        odom_error = robot.odometry.pose()  # odometry's own error at the end, for comparison
        start = session.scene.start
        odom_in_map = start.compose(odom_error)
        return (
            position,
            heading,
            {
                "seed": seed,
                "simulated_s": period / config.engine.tick_rate_hz,
                "travelled_m": travelled,
                "scans": len(position),
                "filter_updates": len(update_ms),
                "position_median_m": statistics.median(position),
                "position_p95_m": float(np.percentile(position, 95)),
                "position_max_m": max(position),
                "heading_median_deg": statistics.median(heading),
                "heading_p95_deg": float(np.percentile(heading, 95)),
                "heading_max_deg": max(heading),
                "odometry_only_final_error_m": odom_in_map.distance_to(robot.base_pose()),
                "update_median_ms": statistics.median(update_ms),
                "update_p95_ms": float(np.percentile(update_ms, 95)),
                "particles_median": statistics.median(counts),
                "particles_max": max(counts),
            },
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--seeds",
        type=int,
        nargs="*",
        default=[0, 1, 2],
        help="world seeds (noise, odometry errors; also the filter's)",
    )
    parser.add_argument("--repeats", type=int, default=200, help="updates timed per particle count")
    args = parser.parse_args()
    config = Config()
    spec = load_world("dock")
    grid, source = dock_map(spec, config.robot.lidar_position[2])
    lidar = Pose2D(config.robot.lidar_position[0], config.robot.lidar_position[1], 0.0)
    with open_session(config, 0, world="dock", object_set="tools") as session:
        assert session.robot.lidar is not None
        scan = session.robot.lidar.scan()
    print(f"map: {source} ({grid.geometry.width} x {grid.geometry.height} cells at {grid.geometry.resolution} m)")
    print(f"scan: {len(scan.ranges)} beams, {int(np.isfinite(scan.ranges).sum())} with a return")

    timings = [bench_update(grid, scan, lidar, count, args.repeats) for count in (500, 2000)]
    print(f"\n{'particles':>10} {'median ms':>10} {'p95 ms':>8}   (target <= {TARGET_UPDATE_MS} ms at 500)")
    for row in timings:
        print(f"{row['particles']:>10} {row['median_ms']:>10.2f} {row['p95_ms']:>8.2f}")
    data: dict[str, object] = {
        "map": source,
        "beams": len(scan.ranges),
        "laser_max_beams": config.amcl.laser_max_beams,
        "update": timings,
        "update_target_ms_at_500": TARGET_UPDATE_MS,
    }
    if args.seeds:
        rows, all_position, all_heading = [], [], []
        for seed in args.seeds:
            position, heading, row = bench_drive(config, seed, grid)
            rows.append(row)
            all_position += position
            all_heading += heading
        pooled = {
            "position_median_m": statistics.median(all_position),
            "position_p95_m": float(np.percentile(all_position, 95)),
            "heading_median_deg": statistics.median(all_heading),
            "heading_p95_deg": float(np.percentile(all_heading, 95)),
        }
        data["drive"] = rows
        data["drive_pooled"] = pooled
        data["drive_targets"] = {"position_median_m": TARGET_POSITION_M, "heading_median_deg": TARGET_HEADING_DEG}
        first = rows[0]
        scan_period = SCAN_PERIODS / config.engine.tick_rate_hz
        print(
            f"\ndriving the dock loop, profile {config.disturbances.profile}: {first['travelled_m']:.1f} m in "
            f"{first['simulated_s']:.0f} s simulated per seed, a scan every {scan_period:g} s"
        )
        print(
            f"{'seed':>6} {'pos med':>8} {'pos p95':>8} {'pos max':>8} {'yaw med':>8} {'yaw p95':>8} {'yaw max':>8} "
            f"{'odom end':>9} {'upd ms':>7} {'particles':>10}"
        )
        for row in rows:
            print(
                f"{row['seed']:>6} {row['position_median_m']:>7.3f}m {row['position_p95_m']:>7.3f}m "
                f"{row['position_max_m']:>7.3f}m {row['heading_median_deg']:>6.2f}dg {row['heading_p95_deg']:>6.2f}dg "
                f"{row['heading_max_deg']:>6.2f}dg {row['odometry_only_final_error_m']:>8.2f}m "
                f"{row['update_median_ms']:>7.2f} {row['particles_median']:>5.0f}/{row['particles_max']:<4.0f}"
            )
        print(
            f"{'all':>6} {pooled['position_median_m']:>7.3f}m {pooled['position_p95_m']:>7.3f}m {'':>8} "
            f"{pooled['heading_median_deg']:>6.2f}dg {pooled['heading_p95_deg']:>6.2f}dg"
        )
        print(
            f"targets: median position <= {TARGET_POSITION_M} m, median heading <= {TARGET_HEADING_DEG} deg; "
            "odom end: odometry's own error at the end of the loop; particles: median/max"
        )
    report.write("bench_localisation", data)


if __name__ == "__main__":
    main()
