"""Support-plane removal and object clusters on synthetic clouds: floor and boxes, empty floors, tilted planes."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from autotrans.config import SegmentationConfig
from autotrans.interfaces import PointCloud
from autotrans.skills.perception.segmentation import euclidean_clusters, segment_objects
from autotrans.skills.perception.synthetic import BOX, CAMERA, CYLINDER, TARGET, Box, floor_scene, on_shapes, render

CONFIG = SegmentationConfig()


def rng() -> np.random.Generator:
    return np.random.default_rng(7)


def test_floor_and_two_objects_give_the_floor_plane_and_two_clusters():
    cloud = floor_scene(rng=np.random.default_rng(5))
    result = segment_objects(cloud, CONFIG, rng())
    plane = result.plane
    assert plane is not None and plane.fitted
    assert plane.tilt_deg < 1.0 and plane.height_at(0.6, 0.0) == pytest.approx(0.0, abs=0.002)
    assert result.cluster_count == 2
    # Every kept point lies on the box or the cylinder, and each cluster is one of them.
    assert on_shapes(result.objects.points, [BOX, CYLINDER], margin=0.01).all()
    centres = sorted(tuple(np.round(result.cluster(i).points[:, :2].mean(axis=0), 2)) for i in range(2))
    assert centres[0] == pytest.approx((0.58, 0.0), abs=0.02)  # the box's middle, seen from the camera's side
    assert centres[1] == pytest.approx((0.59, 0.15), abs=0.02)  # the cylinder at (0.60, 0.15)
    assert list(result.cluster_sizes) == sorted(result.cluster_sizes, reverse=True)
    assert result.counts["support"] > 10 * result.counts["objects"]
    # Each point keeps the camera it came from.
    np.testing.assert_allclose(result.objects.viewpoints, cloud.viewpoints)


def test_an_empty_floor_leaves_no_cluster():
    cloud = render(CAMERA, TARGET, [], 240, 180, fov_deg=25.0, noise=0.0005, rng=np.random.default_rng(1))
    result = segment_objects(cloud, CONFIG, rng())
    assert result.plane is not None and result.plane.fitted
    assert result.cluster_count == 0 and len(result.objects) == 0
    assert result.counts["support"] == len(cloud)


def tilted(cloud: PointCloud, degrees: float) -> PointCloud:
    angle = math.radians(degrees)
    turn = np.array(
        [[1.0, 0.0, 0.0], [0.0, math.cos(angle), -math.sin(angle)], [0.0, math.sin(angle), math.cos(angle)]]
    )
    pivot = np.array([0.6, 0.0, 0.0])
    return PointCloud((cloud.points - pivot) @ turn.T + pivot, cloud.frame, (cloud.viewpoints - pivot) @ turn.T + pivot)


def test_a_plane_tilted_beyond_the_limit_is_refused_and_one_within_is_taken():
    floor = render(CAMERA, TARGET, [], 200, 150, fov_deg=25.0)
    steep = segment_objects(tilted(floor, 30.0), CONFIG, rng())
    assert steep.plane is None  # no support: everything counts as lying above it
    assert steep.cluster_count == 1 and len(steep.objects) == len(floor)
    gentle = segment_objects(tilted(floor, 10.0), CONFIG, rng())
    assert gentle.plane is not None and gentle.plane.tilt_deg == pytest.approx(10.0, abs=0.2)
    assert gentle.cluster_count == 0
    # A narrower limit refuses the 10-degree plane too.
    strict = dataclasses.replace(CONFIG, plane_max_tilt_deg=5.0)
    assert segment_objects(tilted(floor, 10.0), strict, rng()).plane is None


def test_basket_bottom_at_a_known_height_and_the_fallback_without_a_plane():
    deck = 0.83
    # A basket's floor seen from above with two objects on it, 0.83 m up.
    shapes = [Box((0.45, -0.05, 0.0), (0.52, 0.03, 0.07)), Box((0.66, 0.08, 0.0), (0.72, 0.16, 0.10))]
    cloud = render((0.3, 0.0, 0.9), (0.6, 0.05, 0.0), shapes, 200, 150, fov_deg=30.0)
    lifted = PointCloud(cloud.points + [0.0, 0.0, deck], cloud.frame, cloud.viewpoints + [0.0, 0.0, deck])
    result = segment_objects(lifted, CONFIG, rng(), support_height=deck)
    assert result.plane is not None and result.plane.fitted
    assert result.plane.height_at(0.6, 0.0) == pytest.approx(deck, abs=0.002)
    assert result.cluster_count == 2
    # The bottom already gone (the self filter took it with the deck): the known height is the support.
    objects_only = PointCloud(lifted.points[lifted.points[:, 2] > deck + 0.005], lifted.frame, lifted.viewpoints)
    fallback = segment_objects(objects_only, CONFIG, rng(), support_height=deck)
    assert fallback.plane is not None and not fallback.plane.fitted
    assert fallback.cluster_count == 2
    # A plane far from the known height (the objects' tops) is not taken for the support.
    assert fallback.plane.height_at(0.6, 0.0) == pytest.approx(deck)


def test_same_generator_same_segmentation_and_small_clusters_are_noise():
    cloud = floor_scene(rng=np.random.default_rng(5))
    first, second = (segment_objects(cloud, CONFIG, np.random.default_rng(3)) for _ in range(2))
    np.testing.assert_array_equal(first.objects.points, second.objects.points)
    np.testing.assert_array_equal(first.labels, second.labels)
    # A few stray points above the floor make no object.
    stray = np.array([[1.2, -0.3, 0.2], [1.2, -0.29, 0.2], [0.3, 0.4, 0.5]])
    noisy = PointCloud(np.vstack([cloud.points, stray]), cloud.frame, cloud.viewpoints)
    result = segment_objects(noisy, CONFIG, np.random.default_rng(3))
    assert result.cluster_count == 2 and result.counts["noise"] == 3


def test_euclidean_clusters_orders_by_size():
    points = np.array([[0.0, 0, 0], [5.0, 0, 0], [5.01, 0, 0], [5.02, 0, 0], [0.01, 0, 0], [9.0, 0, 0]])
    labels, sizes = euclidean_clusters(points, 0.015)
    assert list(sizes) == [3, 2, 1]
    assert list(labels) == [1, 0, 0, 0, 1, 2]
    empty_labels, empty_sizes = euclidean_clusters(np.zeros((0, 3)), 0.01)
    assert len(empty_labels) == 0 and len(empty_sizes) == 0


def test_object_points_know_their_rows_in_the_input():
    cloud = floor_scene(rng=np.random.default_rng(5))
    points = np.vstack([cloud.points[:10], [[np.nan, 0.0, 0.0]], cloud.points[10:]])
    result = segment_objects(PointCloud(points, cloud.frame, cloud.viewpoints), CONFIG, rng())
    np.testing.assert_array_equal(points[result.indices], result.objects.points)


def test_a_region_leaves_out_what_lies_beyond_it_before_the_plane_and_clusters():
    cloud = floor_scene(rng=np.random.default_rng(5))
    whole = segment_objects(cloud, CONFIG, rng())
    # Only the cylinder (at y 0.15) lies in a region from y 0.08 on: the box is outside, not an object.
    region = (np.array([-10.0, 0.08]), np.array([10.0, 10.0]))
    cropped = segment_objects(cloud, CONFIG, rng(), region=region)
    assert whole.cluster_count == 2 and cropped.cluster_count == 1
    assert on_shapes(cropped.objects.points, [CYLINDER], margin=0.01).all()
    assert cropped.counts["outside"] == np.count_nonzero(cloud.points[:, 1] < 0.08)
    assert cropped.counts["input"] == len(cloud)
    # Rows still index the input cloud.
    np.testing.assert_allclose(cloud.points[cropped.indices], cropped.objects.points)
