"""Where to drop a held object: over the collection bin (the paper's rule) or over the basket.

Bin (the paper, equations 5-7): from the fixed cameras' cloud C, drop the points up to
``bin_floor_margin`` above the floor; cluster the rest; the biggest cluster C_bin is the bin; the
target is t = (mean x of C_bin, mean y of C_bin, max z of C_bin + ``bin_clearance``), gripper pointing
down. When C_bin has fewer than ``bin_min_points`` points (scaled from the paper's 1280x720 to the
rendered image), the bin is not seen and a default pose in front of the robot is used instead.

Basket: spots on a grid over the basket's floor, above its rim: consecutive drops take consecutive
spots (row by row, wrapping around), so objects do not pile on one spot.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from autotrans.config import PAPER_CAMERA_PIXELS, DropPointConfig, RobotConfig
from autotrans.interfaces import PointCloud
from autotrans.skills.perception.segmentation import euclidean_clusters


@dataclass(frozen=True)
class DropPoint:
    """A place to open the gripper over, gripper pointing down.

    Attributes:
        position: (3,) where the hand base goes, robot base frame (m).
        default: True when the rule fell back to its default (no bin seen).
        reason: one line on how the point was found.
        frame: the frame of ``position``.
    """

    position: np.ndarray
    default: bool
    reason: str
    frame: str = "base"

    def __str__(self) -> str:
        where = ", ".join(f"{v:+.3f}" for v in self.position)
        return f"({where}) m{' (default)' if self.default else ''}: {self.reason}"


def scaled_point_count(paper_count: int, pixels: int) -> int:
    """A point count of the paper's 1280x720 camera, scaled to an image of ``pixels`` pixels (at least 1)."""
    return max(1, round(paper_count * pixels / PAPER_CAMERA_PIXELS))


def bin_drop_point(
    cloud: PointCloud, config: DropPointConfig, floor_height: float = 0.0, pixels: int = PAPER_CAMERA_PIXELS
) -> DropPoint:
    """The paper's drop point over the bin, from the fixed cameras' cloud.

    Args:
        cloud: the fixed cameras' cloud, robot base frame (the robot's own points removed).
        config: floor margin, clearance, fewest bin points, clustering distance, default position.
        floor_height: h_min, the floor's height in the base frame (m).
        pixels: pixels of one rendered camera image; the paper's threshold is scaled by it.

    Returns:
        The target over the biggest cluster, or the default in front of the robot (flagged).
    """
    if cloud.frame != "base":
        raise ValueError(f"the drop point is computed in the base frame, not {cloud.frame!r}")
    points = cloud.points[np.isfinite(cloud.points).all(axis=1)]
    above = points[points[:, 2] > floor_height + config.bin_floor_margin]
    needed = scaled_point_count(config.bin_min_points, pixels)
    default = np.asarray(config.bin_default_position, dtype=float)
    if len(above) == 0:
        return DropPoint(default, True, f"no point above the floor + {config.bin_floor_margin:g} m; default pose")
    # Grouped into cells of half the linking distance, so links may reach 2.7 times it (13.7 cm for 5 cm): the
    # bin's 50 000 points are clustered in 0.2 s instead of 5 s, and a bin stands far from anything as big.
    cell = config.bin_cluster_tolerance / 2.0
    labels, sizes = euclidean_clusters(above, config.bin_cluster_tolerance, cell)
    if sizes[0] < needed:
        return DropPoint(
            default, True, f"biggest cluster has {sizes[0]} points, under {needed}: no bin seen; default pose"
        )
    bin_points = above[labels == 0]
    target = np.array([bin_points[:, 0].mean(), bin_points[:, 1].mean(), bin_points[:, 2].max() + config.bin_clearance])
    return DropPoint(target, False, f"over the biggest cluster ({sizes[0]} of {len(above)} points above the floor)")


def basket_drop_point(index: int, config: DropPointConfig, robot: RobotConfig) -> DropPoint:
    """The ``index``-th spot over the basket (0 first), row by row over a grid, wrapping around.

    Args:
        index: how many objects were dropped into the basket before (>= 0).
        config: the grid, the margin to the walls and the height above the rim.
        robot: where the basket stands on the deck and its size.

    Returns:
        The spot, robot base frame.

    Raises:
        ValueError: for a negative index.
    """
    if index < 0:
        raise ValueError(f"the drop index counts objects dropped before; it cannot be {index}")
    along, across = config.basket_grid
    length, width, height = robot.basket_size
    spot = index % (along * across)
    row, column = divmod(spot, across)

    def offset(slot: int, count: int, size: float) -> float:
        span = max(size - 2.0 * config.basket_margin, 0.0)
        return 0.0 if count == 1 else -span / 2.0 + span * slot / (count - 1)

    position = np.array(
        [
            robot.basket_xy[0] + offset(row, along, length),
            robot.basket_xy[1] + offset(column, across, width),
            robot.base_size[2] + height + config.basket_clearance,
        ]
    )
    return DropPoint(position, False, f"basket spot {spot + 1} of {along * across} (drop {index + 1})")
