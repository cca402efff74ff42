from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from autotrans.config import CloudToScanConfig, Config
from autotrans.interfaces import PointCloud
from autotrans.skills.perception.cloud_to_scan import cloud_to_scan
from autotrans.skills.perception.synthetic import Box, Cylinder, camera_rays, render


def bin_of(angle: float, config: CloudToScanConfig) -> int:
    return int((angle - config.bin_angle_min) / config.bin_angle_increment)


def polar(r: float, angle_deg: float, z: float) -> list[float]:
    a = math.radians(angle_deg)
    return [r * math.cos(a), r * math.sin(a), z]


def test_each_bin_keeps_its_nearest_point_and_empty_bins_are_inf():
    config = Config().cloud_to_scan
    cloud = PointCloud(
        np.array([polar(2.0, 10.2, 0.3), polar(1.5, 10.7, 0.2), polar(3.0, -45.5, 0.5), polar(1.0, 170.3, 0.1)]),
        stamp=4.5,
    )
    scan = cloud_to_scan(cloud, config)
    assert len(scan.ranges) == 360 and scan.frame == "base" and scan.stamp == 4.5
    assert scan.angle_min == config.bin_angle_min and scan.angle_increment == config.bin_angle_increment
    assert scan.ranges[bin_of(math.radians(10.5), config)] == pytest.approx(1.5)
    assert scan.ranges[bin_of(math.radians(-45.5), config)] == pytest.approx(3.0)
    assert scan.ranges[bin_of(math.radians(170.3), config)] == pytest.approx(1.0)
    seen = np.isfinite(scan.ranges)
    assert seen.sum() == 3 and np.isposinf(scan.ranges[~seen]).all()
    # Each seen bin [angle, angle + increment) holds the bearing of the point it kept.
    for bearing in (10.7, -45.5, 170.3):
        angle = scan.angles[bin_of(math.radians(bearing), config)]
        assert angle <= math.radians(bearing) < angle + scan.angle_increment


def test_the_height_band_drops_floor_and_overhead_points():
    config = Config().cloud_to_scan
    low, high = config.band_min_height, config.band_max_height
    cloud = PointCloud(
        np.array(
            [
                polar(1.0, 0.0, low - 0.001),  # floor noise
                polar(1.2, 20.0, low),  # the band's edges are kept
                polar(1.4, 40.0, high),
                polar(1.6, 60.0, high + 0.001),  # overhead
                polar(0.9, 80.0, -0.2),  # below the floor
            ]
        )
    )
    scan = cloud_to_scan(cloud, config)
    finite = {int(i): float(scan.ranges[i]) for i in np.flatnonzero(np.isfinite(scan.ranges))}
    assert finite == {bin_of(math.radians(20.0), config): pytest.approx(1.2), bin_of(math.radians(40.0), config): 1.4}


def test_the_range_band_and_nan_points():
    config = dataclasses.replace(Config().cloud_to_scan, band_min_range=0.5, band_max_range=3.0)
    cloud = PointCloud(
        np.array(
            [
                polar(0.49, 0.0, 0.3),
                polar(0.5, 30.0, 0.3),
                polar(2.999, 60.0, 0.3),
                polar(3.01, 90.0, 0.3),
                [np.nan, 1.0, 0.3],
                [1.0, 1.0, np.nan],
            ]
        )
    )
    scan = cloud_to_scan(cloud, config)
    assert np.flatnonzero(np.isfinite(scan.ranges)).tolist() == [
        bin_of(math.radians(30.0), config),
        bin_of(math.radians(60.0), config),
    ]
    assert scan.range_min == 0.5 and scan.range_max == 3.0


def test_without_use_inf_empty_bins_lie_beyond_range_max():
    config = dataclasses.replace(Config().cloud_to_scan, use_inf=False, band_max_range=4.0, inf_epsilon=1.0)
    scan = cloud_to_scan(PointCloud(np.array([polar(2.0, 0.5, 0.3)])), config)
    assert scan.ranges[bin_of(math.radians(0.5), config)] == pytest.approx(2.0)
    assert np.count_nonzero(scan.ranges == 5.0) == len(scan.ranges) - 1


def test_bins_cover_the_configured_angles_only():
    config = dataclasses.replace(Config().cloud_to_scan, bin_angle_min=-0.5, bin_angle_max=0.5, bin_angle_increment=0.1)
    cloud = PointCloud(np.array([polar(1.0, math.degrees(a), 0.3) for a in (-0.6, -0.45, 0.0, 0.5, 0.7)]))
    scan = cloud_to_scan(cloud, config)
    assert len(scan.ranges) == 10
    # -0.45 rad in bin 0, 0 in bin 5, the edge 0.5 in the last bin; -0.6 and 0.7 are outside.
    assert np.flatnonzero(np.isfinite(scan.ranges)).tolist() == [0, 5, 9]
    with pytest.raises(ValueError, match="bin_angle_max"):
        cloud_to_scan(cloud, dataclasses.replace(config, bin_angle_max=-0.5))


def _floor_height_sigma(config: Config) -> float:
    """Largest 1-sigma height error of a floor point seen by the left fixed camera, realistic depth noise."""
    camera, robot = config.camera, config.robot
    eye, target = np.array(robot.left_camera_position), np.array(robot.camera_target)
    focal = 0.5 * camera.height / math.tan(math.radians(camera.vfov_deg) / 2)
    hfov = math.degrees(2 * math.atan(0.5 * camera.width / focal))
    modelled_focal = focal * camera.modelled_width / camera.width
    rays = camera_rays(eye, target, camera.width, camera.height, hfov)
    forward = (target - eye) / np.linalg.norm(target - eye)
    down = rays[:, 2] < 0
    depth = (-eye[2] / rays[down, 2]) * (rays[down] @ forward)
    keep = depth <= camera.max_range
    k = config.disturbances.realistic.depth_noise_k
    depth_sigma = k * depth[keep] ** 2 * camera.subpixel / (modelled_focal * camera.baseline)
    return float((depth_sigma * -rays[down][keep, 2] / (rays[down][keep] @ forward)).max())


def test_the_height_band_starts_well_above_the_floor_noise_and_below_a_can():
    config = Config()
    sigma = _floor_height_sigma(config)
    assert 0.002 < sigma < 0.01
    assert 6 * sigma < config.cloud_to_scan.band_min_height < 0.10


def test_a_short_can_shows_up_and_the_noisy_floor_does_not():
    config = Config()
    camera = config.robot.left_camera_position
    target = config.robot.camera_target
    sigma = _floor_height_sigma(config)
    can = Cylinder((1.4, -0.2), 0.033, 0.10)
    box = Box((1.0, 0.25, 0.0), (1.2, 0.45, 0.4))  # taller than the band's start, nearer on the left
    rng = np.random.default_rng(0)
    # Range noise as large as the worst floor height error, on every point.
    floor_only = render(camera, target, [], 320, 180, fov_deg=65.8, noise=sigma, rng=rng)
    assert len(floor_only) > 10_000
    assert np.isinf(cloud_to_scan(floor_only, config.cloud_to_scan).ranges).all()
    scene = render(camera, target, [can, box], 320, 180, fov_deg=65.8, noise=sigma, rng=rng)
    scan = cloud_to_scan(scene, config.cloud_to_scan)
    seen = np.flatnonzero(np.isfinite(scan.ranges))
    bearings = scan.angles[seen]
    can_bearing = math.atan2(-0.2, 1.4)
    near_can = np.abs(bearings + scan.angle_increment / 2 - can_bearing) < math.radians(2)
    assert near_can.any()
    # The can's nearest face is its radius closer than its centre.
    assert scan.ranges[seen][near_can].min() == pytest.approx(math.hypot(1.4, -0.2) - 0.033, abs=0.02)
    # The box's footprint spans bearings atan2(0.25, 1.2) to atan2(0.45, 1.0); a bin covers [angle, angle + increment).
    width = scan.angle_increment
    on_box = (bearings + width > math.atan2(0.25, 1.2)) & (bearings < math.atan2(0.45, 1.0))
    assert on_box.any() and (scan.ranges[seen][on_box] < math.hypot(1.2, 0.45) + 0.01).all()
    assert (near_can | on_box).all()  # nothing else: no floor
