"""Is the object still where the grasp was found? A look before the hand goes in.

Light garbage moves between registration and grasp (issue 9): the wind slides a paper cup during the
3-4 s move to the pre-grasp, a cup standing in the basket slides between the first and the last of
the hand-eye views, a finger brushing a clear bottle the cloud barely shows knocks it over. A grasp
executed on the old cloud then closes on nothing. Before the approach, the grasp is checked against
newer views: the registered cloud's points inside the grasp's closing region (the object's, a little
above the support) are tested for seen-free space (:func:`autotrans.skills.perception.pointcloud.seen_free`)
in every view taken after them: the registered cloud's later views (the hand-eye registration's
views follow one another in time) and fresh captures. A view that looks through a point to a surface
well behind it (``recheck.margin``, above the depth noise of both views) saw the place empty; a point
behind an occluder (the arm itself, in a fresh view from the fixed cameras) or in a depth hole (a
clear bottle, the hand camera's Min-Z) is not known to be free, so an occluded view never condemns a
grasp. When at least ``recheck.max_free_share`` of the region's points are seen free the object has
moved, and the grasp should be found again on a new registration.

The region test and the share are a few numpy lines over the existing seen-free test: no library
computes this.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from autotrans.config import GripperConfig, RecheckConfig
from autotrans.interfaces import Grasp, PointCloud
from autotrans.skills.grasping.selection import hand_frame, in_closing_region
from autotrans.skills.perception.pointcloud import seen_free


@dataclass(frozen=True)
class Recheck:
    """What the look before the approach found.

    Attributes:
        points: registered points inside the grasp's closing region (above the support).
        free: of those, the ones a later view saw to be empty.
        later_views: views taken after the region's points that were tested (registered and fresh).
    """

    points: int
    free: int
    later_views: int

    @property
    def free_share(self) -> float:
        """The share of the region's points seen free (0 without points)."""
        return self.free / self.points if self.points else 0.0

    def moved(self, config: RecheckConfig) -> bool:
        """Whether the object left the grasp: enough points to judge and at least ``max_free_share`` seen free."""
        return self.points >= config.least_points and self.free_share >= config.max_free_share - 1e-12


def closing_region(
    grasp: Grasp, points: np.ndarray, gripper: GripperConfig, support_height: float, config: RecheckConfig
) -> np.ndarray:
    """Which ``points`` lie in the grasp's closing region, at least ``config.support_margin`` above the support.

    The region is the hand's: from the hand base to the fingertips along the approach, the grasp's
    width and ``config.region_margin`` across, the fingers' height along the hand axis.

    Args:
        grasp: the grasp (hand base, rotation [approach, closing, axis]), in the points' frame, z up.
        points: (N, 3) points.
        gripper: the hand's depth and height.
        support_height: the support's height (m) in that frame.
        config: the margins.

    Returns:
        (N,) boolean mask.
    """
    points = np.asarray(points, dtype=float).reshape(-1, 3)
    half_width = 0.5 * min(grasp.width + config.region_margin, gripper.max_width)
    inside = in_closing_region(hand_frame(grasp, points), gripper, half_width)
    return inside & (points[:, 2] >= support_height + config.support_margin)


def _single_view(cloud: PointCloud, view: int) -> PointCloud:
    """The points of one of a cloud's views, as a cloud of its own."""
    mask = cloud.view_index == view
    return PointCloud(cloud.points[mask], cloud.frame, cloud.viewpoints[view][None])


def recheck_grasp(
    grasp: Grasp,
    registered: PointCloud,
    fresh: Sequence[PointCloud],
    gripper: GripperConfig,
    support_height: float,
    bin_angle: float,
    config: RecheckConfig,
) -> Recheck:
    """Test the grasp's region of the registered cloud against the views taken after it.

    A point of registered view ``k`` is tested against the registered views after ``k`` (in the order
    the registration took them) and against every fresh cloud (taken now). Every cloud must be in the
    grasp's frame.

    Args:
        grasp: the grasp being executed.
        registered: the cloud the grasp was found in, with its viewpoints and view indices.
        fresh: clouds captured now (robot points left in: they hide what lies behind them).
        gripper: the hand geometry.
        support_height: the support's height (m).
        bin_angle: angular bin of the depth maps (rad), ``grasping.visibility_bin``.
        config: the margins and thresholds.

    Returns:
        The region's point count, how many were seen free, and the views tested.
    """
    inside = closing_region(grasp, registered.points, gripper, support_height, config)
    points = registered.points[inside]
    views = registered.view_index[inside]
    if not len(points):
        return Recheck(0, 0, 0)
    if len(points) > config.tested_points:
        # Evenly spread, deterministic thinning: the share is what matters, not every point.
        keep = np.linspace(0, len(points) - 1, config.tested_points).astype(np.int64)
        points, views = points[keep], views[keep]
    free = np.zeros(len(points), dtype=bool)
    tested = 0
    for later in np.unique(registered.view_index):
        earlier = views < later
        if not earlier.any():
            continue
        tested += 1
        free[earlier] |= seen_free(_single_view(registered, int(later)), points[earlier], bin_angle, config.margin)
    for cloud in fresh:
        if len(cloud) == 0:
            continue
        tested += 1
        free |= seen_free(cloud, points, bin_angle, config.margin)
    return Recheck(len(points), int(np.count_nonzero(free)), tested)
