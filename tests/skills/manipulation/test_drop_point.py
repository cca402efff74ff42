"""Drop points: the paper's bin rule on a synthetic cloud with floor, wall and bin; spots over the basket."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from autotrans.config import Config
from autotrans.interfaces import PointCloud
from autotrans.skills.manipulation.drop_point import basket_drop_point, bin_drop_point, scaled_point_count
from autotrans.skills.perception.pointcloud import merge
from autotrans.skills.perception.synthetic import Box, on_shapes, render

CONFIG = Config()
PIXELS = 320 * 180

# An open bin 0.6 x 0.6 x 0.9 m with 2 cm walls, centred 1.35 m ahead; a building's wall 2.2 m ahead.
BIN = [
    Box((1.05, -0.30, 0.0), (1.65, 0.30, 0.02)),
    Box((1.05, -0.30, 0.0), (1.07, 0.30, 0.90)),
    Box((1.63, -0.30, 0.0), (1.65, 0.30, 0.90)),
    Box((1.07, -0.30, 0.0), (1.63, -0.28, 0.90)),
    Box((1.07, 0.28, 0.0), (1.63, 0.30, 0.90)),
]
WALL = [Box((2.2, -3.0, 0.0), (2.4, 3.0, 2.5))]


def fixed_cameras(shapes) -> PointCloud:
    """The two fixed D415s' views (320 x 180, 65 degrees wide) on the area in front of the robot."""
    views = [
        render(position, CONFIG.robot.camera_target, shapes, 320, 180, fov_deg=65.0)
        for position in (CONFIG.robot.left_camera_position, CONFIG.robot.right_camera_position)
    ]
    return merge(views)


def test_the_rule_finds_the_bin_in_a_cloud_with_floor_and_wall():
    cloud = fixed_cameras(BIN + WALL)
    assert on_shapes(cloud.points, WALL, 0.01).sum() > 1000  # the wall is in view, and the floor
    point = bin_drop_point(cloud, CONFIG.drop_point, 0.0, PIXELS)
    assert not point.default and point.frame == "base"
    # Equations 5-7 by hand: the bin's points above floor + 0.05 m, their mean x, mean y, max z + 0.30.
    above = cloud.points[cloud.points[:, 2] > 0.05]
    bin_points = above[on_shapes(above, BIN, 0.01)]
    expected = [bin_points[:, 0].mean(), bin_points[:, 1].mean(), bin_points[:, 2].max() + 0.30]
    np.testing.assert_allclose(point.position, expected, atol=1e-9)
    # Over the bin's opening. The fixed cameras, 0.95 m up looking down at the floor, see the bin's walls
    # up to about 0.72 m only, so the point is 0.30 m over what they see, about 0.12 m over the rim.
    assert abs(point.position[0] - 1.35) < 0.25 and abs(point.position[1]) < 0.25
    assert 0.9 < point.position[2] < 1.2
    assert "biggest cluster" in point.reason


def test_too_small_a_cluster_gives_the_default_pose_flagged():
    small = [Box((1.8, 0.4, 0.0), (1.86, 0.46, 0.12))]  # a can-sized box 1.8 m ahead, not a bin
    point = bin_drop_point(fixed_cameras(small), CONFIG.drop_point, 0.0, PIXELS)
    assert point.default and "no bin seen" in point.reason
    np.testing.assert_allclose(point.position, CONFIG.drop_point.bin_default_position)
    # The floor alone: nothing above the margin.
    floor_only = bin_drop_point(fixed_cameras([]), CONFIG.drop_point, 0.0, PIXELS)
    assert floor_only.default and "no point above the floor" in floor_only.reason
    # A thinned bin cloud (one point in 200) is under the scaled threshold.
    bin_cloud = fixed_cameras(BIN)
    assert not bin_drop_point(bin_cloud, CONFIG.drop_point, 0.0, PIXELS).default
    tiny = PointCloud(bin_cloud.points[::200], "base")
    assert bin_drop_point(tiny, CONFIG.drop_point, 0.0, PIXELS).default


def test_the_threshold_scales_with_the_rendered_pixels():
    assert scaled_point_count(10_000, 1280 * 720) == 10_000
    assert scaled_point_count(10_000, PIXELS) == 625
    assert scaled_point_count(100_000, PIXELS) == 6_250
    assert scaled_point_count(10, 16) == 1


def test_basket_spots_spread_over_the_basket_and_wrap_around():
    config = CONFIG.drop_point
    robot = CONFIG.robot
    spots = [basket_drop_point(i, config, robot) for i in range(7)]
    positions = np.array([s.position for s in spots])
    assert len({tuple(np.round(p, 6)) for p in positions[:6]}) == 6  # six different spots
    np.testing.assert_allclose(positions[6], positions[0])  # then the first again
    length, width, height = robot.basket_size
    assert np.all(np.abs(positions[:, 0] - robot.basket_xy[0]) <= length / 2 - config.basket_margin + 1e-9)
    assert np.all(np.abs(positions[:, 1] - robot.basket_xy[1]) <= width / 2 - config.basket_margin + 1e-9)
    np.testing.assert_allclose(positions[:, 2], robot.base_size[2] + height + config.basket_clearance)
    np.testing.assert_allclose(positions[:6].mean(axis=0)[:2], robot.basket_xy, atol=1e-9)
    one = dataclasses.replace(config, basket_grid=(1, 1))
    np.testing.assert_allclose(basket_drop_point(3, one, robot).position[:2], robot.basket_xy)
    with pytest.raises(ValueError, match="cannot be -1"):
        basket_drop_point(-1, config, robot)


def test_a_bin_whose_top_is_out_of_the_cameras_view_takes_the_default_height():
    cloud = fixed_cameras(BIN + WALL)
    band = CONFIG.drop_placement.bin_top_band
    point = bin_drop_point(cloud, CONFIG.drop_point, 0.0, PIXELS, band)
    # The view ends on the front wall at about 0.72 m: the rule's max z + 0.30 would be 0.12 m over the rim.
    assert point.position[2] == pytest.approx(CONFIG.drop_point.bin_default_position[2])
    assert point.container is not None and point.container.rim == pytest.approx(0.9)
    assert "near half only" in point.reason and not point.default
    # Over the middle of the extent seen, not at the mean the dense front wall drags toward the robot.
    assert abs(point.position[0] - 1.35) < 0.06 and abs(point.position[1]) < 0.06, point.position
    # Over the middle of the extent seen, not at the mean the dense front wall drags toward the robot.
    assert abs(point.position[0] - 1.35) < 0.06 and abs(point.position[1]) < 0.06, point.position
    # A low bin is seen to its rim all round: the paper's rule as it is.
    low = [Box(b.lo, (b.hi[0], b.hi[1], min(b.hi[2], 0.5))) for b in BIN]
    seen = bin_drop_point(fixed_cameras(low + WALL), CONFIG.drop_point, 0.0, PIXELS, band)
    assert seen.position[2] == pytest.approx(0.5 + CONFIG.drop_point.bin_clearance, abs=0.01)
    assert "near half" not in seen.reason
    assert seen.container is not None and seen.container.rim == pytest.approx(0.5, abs=0.01)


def test_a_bin_seen_short_all_round_is_taken_as_tall_as_the_default_bin_when_asked():
    # A bin as tall as the default one whose rim the cameras miss even on the far half: they see it to 0.64 m.
    cut = [Box(b.lo, (b.hi[0], b.hi[1], min(b.hi[2], 0.64))) for b in BIN]
    cloud = fixed_cameras(cut + WALL)
    trusted = bin_drop_point(cloud, CONFIG.drop_point, 0.0, PIXELS)
    assert trusted.container is not None and trusted.container.rim == pytest.approx(0.64, abs=0.01)
    point = bin_drop_point(cloud, CONFIG.drop_point, 0.0, PIXELS, rim_at_least_default=True)
    default_rim = CONFIG.drop_point.bin_default_position[2] - CONFIG.drop_point.bin_clearance
    assert point.container is not None and point.container.rim == pytest.approx(default_rim)
    assert point.position[2] == pytest.approx(CONFIG.drop_point.bin_default_position[2])
    assert "default pose's" in point.reason
    # A bin seen taller than the default keeps its own rim.
    tall = bin_drop_point(
        fixed_cameras(cut + WALL),
        dataclasses.replace(CONFIG.drop_point, bin_default_position=(1.35, 0.0, 0.5)),
        0.0,
        PIXELS,
        rim_at_least_default=True,
    )
    assert tall.container is not None and tall.container.rim == pytest.approx(0.64, abs=0.01)
