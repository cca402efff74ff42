"""A point cloud flattened into a planar laser scan, as ROS pointcloud_to_laserscan does.

The fixed cameras look down at the floor in front of the robot; their clouds, turned into scans, let
the costmap see objects too short for the lidar's plane (the paper's use). The algorithm is
pointcloud_to_laserscan's: every point inside the height band and the range band lands in the angle
bin of its bearing, and each bin keeps the nearest one. There is no ray model: an empty bin means
nothing was seen there, and holds +inf (or ``band_max_range + inf_epsilon`` when ``use_inf`` is off,
as the ROS parameter). The scan is in the cloud's frame (pointcloud_to_laserscan with an empty
``target_frame``), so a cloud in the base frame gives a scan about the base's origin, heights above the floor.
"""

from __future__ import annotations

import math

import numpy as np

from autotrans.config import CloudToScanConfig
from autotrans.interfaces import LaserScan, PointCloud


def cloud_to_scan(cloud: PointCloud, config: CloudToScanConfig) -> LaserScan:
    """The planar scan of a cloud: per angle bin, the horizontal range of the nearest point in the bands.

    Args:
        cloud: points in a frame whose z is up from the floor (the base frame).
        config: the height band, the range band, the bins and what empty bins hold.

    Returns:
        A scan in the cloud's frame and at its stamp: ``ceil((angle_max - angle_min) / angle_increment)``
        bins from ``bin_angle_min``; a point exactly at ``bin_angle_max`` falls into the last bin.

    Raises:
        ValueError: when the angle range is empty.
    """
    span = config.bin_angle_max - config.bin_angle_min
    if not span > 0.0:
        raise ValueError(
            f"cloud_to_scan: bin_angle_max ({config.bin_angle_max}) must exceed bin_angle_min ({config.bin_angle_min})"
        )
    bins = math.ceil(span / config.bin_angle_increment)
    empty = math.inf if config.use_inf else config.band_max_range + config.inf_epsilon
    ranges = np.full(bins, empty)
    points = cloud.points
    x, y, z = points[:, 0], points[:, 1], points[:, 2]
    horizontal = np.hypot(x, y)
    bearing = np.arctan2(y, x)
    # NaN points fail every comparison and drop out here, as in pointcloud_to_laserscan.
    keep = (
        (z >= config.band_min_height)
        & (z <= config.band_max_height)
        & (horizontal >= config.band_min_range)
        & (horizontal <= config.band_max_range)
        & (bearing >= config.bin_angle_min)
        & (bearing <= config.bin_angle_max)
    )
    index = np.minimum(((bearing[keep] - config.bin_angle_min) / config.bin_angle_increment).astype(np.int64), bins - 1)
    nearest = np.full(bins, np.inf)
    np.minimum.at(nearest, index, horizontal[keep])
    seen = np.isfinite(nearest)
    ranges[seen] = nearest[seen]
    return LaserScan(
        ranges=ranges,
        angle_min=config.bin_angle_min,
        angle_increment=config.bin_angle_increment,
        range_min=config.band_min_range,
        range_max=config.band_max_range,
        frame=cloud.frame,
        stamp=cloud.stamp,
    )
