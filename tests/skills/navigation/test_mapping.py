"""The occupancy mapper on synthetic scans: a known room, odometry with injected drift, scan matching."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from autotrans.config import MappingConfig
from autotrans.interfaces import LaserScan, Pose2D
from autotrans.skills.navigation.grid import OCCUPIED, UNKNOWN
from autotrans.skills.navigation.map_io import load_map, save_map
from autotrans.skills.navigation.mapping import OccupancyMapper

# A 20 x 12 m room (its walls are the rectangle's edges) with three boxes in it.
ROOM = (-10.0, -6.0, 10.0, 6.0)
BOXES = [(-4.0, -1.0, -2.0, 1.0), (3.0, -4.0, 4.0, -2.0), (5.0, 2.0, 7.0, 3.0)]
MOUNT = Pose2D(0.8, 0.0, 0.0)
ANGLES = np.radians(np.linspace(-95.0, 95.0, 381))


def _segments() -> np.ndarray:
    out = []
    for x0, y0, x1, y1 in [ROOM, *BOXES]:
        out += [((x0, y0), (x1, y0)), ((x1, y0), (x1, y1)), ((x1, y1), (x0, y1)), ((x0, y1), (x0, y0))]
    return np.array(out, dtype=float)


SEGMENTS = _segments()


def cast(lidar: Pose2D, angles: np.ndarray = ANGLES, range_max: float = 80.0) -> np.ndarray:
    """True ranges from ``lidar`` to the room's walls (inf beyond range_max)."""
    d = np.column_stack([np.cos(lidar.yaw + angles), np.sin(lidar.yaw + angles)])
    a, e = SEGMENTS[:, 0], SEGMENTS[:, 1] - SEGMENTS[:, 0]
    den = d[:, None, 0] * e[None, :, 1] - d[:, None, 1] * e[None, :, 0]
    den = np.where(den == 0.0, np.nan, den)
    w = a[None] - np.array([lidar.x, lidar.y])[None, None]
    t = (w[..., 0] * e[None, :, 1] - w[..., 1] * e[None, :, 0]) / den
    u = (w[..., 0] * d[:, None, 1] - w[..., 1] * d[:, None, 0]) / den
    t = np.where((t > 0) & (u >= 0) & (u <= 1), t, np.inf)
    ranges = t.min(axis=1)
    ranges[ranges > range_max] = np.inf
    return ranges


def scan_at(pose: Pose2D, rng: np.random.Generator) -> LaserScan:
    ranges = cast(pose.compose(MOUNT))
    ranges = ranges + rng.normal(0.0, 0.007, len(ranges))
    return LaserScan(ranges, float(ANGLES[0]), float(ANGLES[1] - ANGLES[0]), 0.05, 80.0, "lidar")


def drive() -> list[Pose2D]:
    """True poses every 0.1 m around the room, counter-clockwise, turning on the spot at the corners."""
    poses = []
    x, y, yaw = -8.0, -4.0, 0.0
    for wx, wy in [(8.0, -4.5), (8.5, 4.5), (-8.0, 4.5), (-8.0, -3.0)]:
        while math.hypot(wx - x, wy - y) > 0.2:
            error = (math.atan2(wy - y, wx - x) - yaw + math.pi) % (2 * math.pi) - math.pi
            if abs(error) > 0.3:
                yaw += math.copysign(0.05, error)
            else:
                yaw += 0.3 * error
                x, y = x + 0.1 * math.cos(yaw), y + 0.1 * math.sin(yaw)
            poses.append(Pose2D(x, y, (yaw + math.pi) % (2 * math.pi) - math.pi))
    return poses


def drifting_odometry(poses: list[Pose2D], rng: np.random.Generator) -> list[Pose2D]:
    """Odometry that over-reads distance by 3 % and turns by 4 %, with heading noise; starts at the origin."""
    odometry = [Pose2D(0.0, 0.0, 0.0)]
    for before, after in zip(poses, poses[1:], strict=False):
        step = before.inverse().compose(after)
        distance = math.hypot(step.x, step.y) * 1.03
        turn = step.yaw * 1.04 + rng.normal(0.0, 0.002)
        last = odometry[-1]
        heading = last.yaw + turn / 2
        odometry.append(
            Pose2D(last.x + distance * math.cos(heading), last.y + distance * math.sin(heading), last.yaw + turn)
        )
    return odometry


def run(config: MappingConfig, seed: int = 0) -> tuple[OccupancyMapper, list[Pose2D], list[Pose2D]]:
    rng = np.random.default_rng(seed)
    poses = drive()
    odometry = drifting_odometry(poses, rng)
    mapper = OccupancyMapper(config, MOUNT, poses[0])
    for pose, odom in zip(poses, odometry, strict=True):
        if mapper.needs_update(odom):
            assert mapper.add(odom, scan_at(pose, rng))
    return mapper, poses, odometry


@pytest.fixture(scope="module")
def both() -> dict[bool, tuple[OccupancyMapper, list[Pose2D], list[Pose2D]]]:
    return {matching: run(MappingConfig(scan_matching=matching)) for matching in (False, True)}


def _wall_distance(points: np.ndarray) -> np.ndarray:
    """Distance from each (N, 2) point to the nearest wall segment."""
    a, b = SEGMENTS[:, 0][None], SEGMENTS[:, 1][None]
    p = points[:, None]
    t = np.clip(((p - a) * (b - a)).sum(-1) / ((b - a) ** 2).sum(-1), 0.0, 1.0)
    return np.min(np.linalg.norm(p - (a + t[..., None] * (b - a)), axis=-1), axis=1)


def test_scan_matching_brings_the_final_pose_error_down(both):
    errors = {}
    for matching, (mapper, poses, odometry) in both.items():
        estimate, truth = mapper.pose_for(odometry[-1]), poses[-1]
        errors[matching] = (estimate.distance_to(truth), abs(math.remainder(estimate.yaw - truth.yaw, 2 * math.pi)))
        assert mapper.odometry_pose_for(odometry[-1]).distance_to(truth) == pytest.approx(
            both[False][0].pose_for(odometry[-1]).distance_to(truth)
        )
    assert errors[False][0] > 1.0 and errors[False][1] > 0.1  # the injected drift is real
    assert errors[True][0] < 0.1 and errors[True][1] < 0.02
    matcher = both[True][0]
    assert matcher.matches and all(match.accepted for match in matcher.matches)


def test_walls_land_within_two_cells_with_matching_and_not_without(both):
    spread, worst = {}, {}
    for matching, (mapper, _, _) in both.items():
        grid = mapper.occupancy_grid()
        rows, cols = np.nonzero(grid.data == OCCUPIED)
        distances = _wall_distance(grid.geometry.cell_to_world(rows, cols)) / grid.geometry.resolution
        spread[matching], worst[matching] = float(np.mean(distances <= 2.0)), float(distances.max())
    assert spread[True] >= 0.95 and worst[True] <= 3.0
    assert spread[False] < 0.8 and worst[False] > 10.0


def test_the_walls_the_robot_saw_are_mapped_within_one_cell(both):
    grid = both[True][0].occupancy_grid()
    # Points along the room's walls and the boxes' faces, every 5 cm.
    samples = np.vstack([np.linspace(a, b, int(np.linalg.norm(b - a) / 0.05) + 1) for a, b in SEGMENTS])
    rows, cols = grid.geometry.world_to_cell(samples)
    occupied = grid.data == OCCUPIED
    padded = np.pad(occupied, 1)
    near = np.zeros(len(rows), dtype=bool)
    for dr in (-1, 0, 1):
        for dc in (-1, 0, 1):
            near |= padded[rows + 1 + dr, cols + 1 + dc]
    assert near.mean() >= 0.9


def test_the_map_has_gmappings_cells_and_unknown_where_no_beam_reached(both):
    grid = both[True][0].occupancy_grid()
    assert grid.geometry.resolution == 0.05
    # The corner of cell (0, 0) is a multiple of the cell size: maps of one world share their cells.
    for value in (grid.geometry.origin.x, grid.geometry.origin.y):
        assert abs(value / 0.05 - round(value / 0.05)) < 1e-6
    # Outside the room no beam ever went, and inside the boxes neither.
    for x, y in [(-10.5, 0.0), (0.0, 6.5), (-3.0, 0.0), (6.0, 2.5)]:
        rows, cols = grid.geometry.world_to_cell(np.array([[x, y]]))
        if grid.geometry.contains(rows, cols)[0]:
            assert grid.data[rows[0], cols[0]] == UNKNOWN, (x, y)
    rows, cols = grid.geometry.world_to_cell(np.array([[0.0, 0.0], [-8.0, -4.0]]))
    assert (grid.data[rows, cols] == 0).all()


def test_scans_are_used_only_after_the_update_distance_or_angle():
    config = MappingConfig(linear_update=1.0, angular_update=0.5, scan_matching=False)
    mapper = OccupancyMapper(config, MOUNT, Pose2D(-8.0, -4.0, 0.0))
    rng = np.random.default_rng(1)
    assert mapper.add(Pose2D(0.0, 0.0, 0.0), scan_at(Pose2D(-8.0, -4.0, 0.0), rng))
    assert not mapper.needs_update(Pose2D(0.9, 0.0, 0.0))
    assert not mapper.add(Pose2D(0.9, 0.0, 0.4), scan_at(Pose2D(-7.1, -4.0, 0.4), rng))
    assert mapper.needs_update(Pose2D(1.0, 0.0, 0.0)) and mapper.needs_update(Pose2D(0.0, 0.0, -0.5))
    assert mapper.add(Pose2D(1.0, 0.0, 0.0), scan_at(Pose2D(-7.0, -4.0, 0.0), rng))
    assert mapper.updates == 2
    # Between updates the last correction is carried forward.
    assert mapper.pose_for(Pose2D(1.5, 0.0, 0.0)).distance_to(Pose2D(-6.5, -4.0)) < 1e-9


def test_beams_without_a_return_clear_only_when_configured():
    empty = LaserScan(np.full(len(ANGLES), np.inf), float(ANGLES[0]), float(ANGLES[1] - ANGLES[0]), 0.05, 80.0)
    hit = scan_at(Pose2D(0.0, 0.0, 0.0), np.random.default_rng(2))
    for clears in (False, True):
        config = MappingConfig(clear_no_return=clears, scan_matching=False, usable_range=5.0)
        mapper = OccupancyMapper(config, MOUNT)
        mapper.add(Pose2D(0.0, 0.0, 0.0), hit)
        mapper.add(Pose2D(0.0, 0.0, math.pi), empty)  # looking back: nothing returns
        grid = mapper.occupancy_grid()
        rows, cols = grid.geometry.world_to_cell(np.array([[-2.0, 0.0]]))
        inside = grid.geometry.contains(rows, cols)[0]
        value = grid.data[rows[0], cols[0]] if inside else UNKNOWN
        assert value == (0 if clears else UNKNOWN)


def test_the_map_grows_with_the_drive_and_round_trips_through_map_files(tmp_path):
    config = MappingConfig(scan_matching=False, usable_range=5.0)
    mapper = OccupancyMapper(config, MOUNT)
    rng = np.random.default_rng(3)
    far = Pose2D(40.0, 0.0, 0.0)  # far beyond the first scan's reach
    mapper.add(Pose2D(0.0, 0.0, 0.0), scan_at(Pose2D(0.0, 0.0, 0.0), rng))
    ranges = np.full(len(ANGLES), 3.025)  # the straight-ahead beam ends mid-cell, at x = 43.825
    mapper.add(far, LaserScan(ranges, float(ANGLES[0]), float(ANGLES[1] - ANGLES[0]), 0.05, 80.0))
    grid = mapper.occupancy_grid()
    assert grid.geometry.contains_point(43.5, 0.0) and grid.geometry.contains_point(0.5, 0.0)
    rows, cols = grid.geometry.world_to_cell(np.array([[43.825, 0.0], [42.0, 0.0]]))
    assert grid.data[rows[0], cols[0]] == OCCUPIED and grid.data[rows[1], cols[1]] == 0
    saved = load_map(save_map(grid, tmp_path / "room.yaml"))
    assert saved.geometry == grid.geometry
    assert np.array_equal(saved.data, grid.data)


def test_a_weak_match_keeps_the_odometry():
    # A scan of nothing but far walls the map does not know: no point lands near a mapped obstacle.
    config = dataclasses.replace(MappingConfig(), min_match_score=0.99)
    mapper = OccupancyMapper(config, MOUNT, Pose2D(-8.0, -4.0, 0.0))
    rng = np.random.default_rng(4)
    mapper.add(Pose2D(0.0, 0.0, 0.0), scan_at(Pose2D(-8.0, -4.0, 0.0), rng))
    mapper.add(Pose2D(1.0, 0.0, 0.0), scan_at(Pose2D(-7.0, -4.0, 0.0), rng))
    assert len(mapper.matches) == 1 and not mapper.matches[0].accepted
    assert mapper.matches[0].pose == mapper.matches[0].predicted
