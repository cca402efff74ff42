"""Cloud registration: the views of the robot's cameras, in the robot base frame, on the working area.

The paper registers the floor's cloud from its two fixed D415s at once (their poses on the base are
calibrated, so the views only need merging in the base frame) and crops it to the area in front of
the robot where the arm works. Each point keeps the viewpoint of the camera that saw it, which the
normals need.

The cameras see the robot as real ones do (its arm when it is out in front, the chassis' edge);
given a :class:`~autotrans.skills.perception.self_filter.SelfFilter` and the arm's joint state, its
points are removed with the robot's geometry, as ROS's robot_self_filter does.

The hand-eye registration (the paper's basket registration) views the area from several arm poses:
each view is captured in the base frame through the arm's pose at capture (the camera's pose is the
flange's times its mount), its robot points removed at that view's joint state, and the views are
stitched by merging them on the area (:func:`register_hand_eye_views`).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from autotrans.config import RegistrationConfig, RobotConfig
from autotrans.errors import InputError
from autotrans.interfaces import DepthCamera, PointCloud
from autotrans.skills.perception.pointcloud import _subset, crop_box, merge
from autotrans.skills.perception.self_filter import SelfFilter


def register_views(views: Sequence[PointCloud], lo: Sequence[float], hi: Sequence[float]) -> PointCloud:
    """Merge views of one frame and keep the points inside the box ``lo``..``hi`` of that frame."""
    return crop_box(merge(views), lo, hi)


def register_fixed_cameras(
    cameras: dict[str, DepthCamera],
    names: Sequence[str],
    config: RegistrationConfig,
    self_filter: SelfFilter | None = None,
    joints: Sequence[float] | np.ndarray | None = None,
    opening: float = 0.0,
) -> PointCloud:
    """Capture the named cameras now and register their clouds on the picking area (robot base frame).

    Args:
        cameras: the robot's cameras by name.
        names: those to merge.
        config: the picking area.
        self_filter: removes the robot's own points when given (with ``joints``).
        joints: the arm's six joint positions now (rad), for the self filter.
        opening: the gripper's opening now (m), for the self filter.

    Raises:
        InputError: for a camera the robot does not have.
        ValueError: for a self filter without joint positions.
    """
    missing = [name for name in names if name not in cameras]
    if missing:
        raise InputError(f"camera(s) {', '.join(missing)} not on the robot (it has {', '.join(sorted(cameras))})")
    views = [cameras[name].capture("base") for name in names]
    cloud = register_views(views, config.pick_area_min, config.pick_area_max)
    if self_filter is None:
        return cloud
    if joints is None:
        raise ValueError("the self filter needs the arm's joint positions")
    return self_filter.apply(cloud, joints, opening)


def basket_area(robot: RobotConfig, config: RegistrationConfig) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """The box over the basket's inside (base frame): its footprint, from its bottom up ``basket_area_height``."""
    half_x, half_y = robot.basket_size[0] / 2.0, robot.basket_size[1] / 2.0
    bottom = robot.base_size[2]
    x, y = robot.basket_xy
    return (x - half_x, y - half_y, bottom - 0.01), (x + half_x, y + half_y, bottom + config.basket_area_height)


def basket_floor(
    robot: RobotConfig, config: RegistrationConfig
) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """The thin box on the basket's bottom, inside its walls, whose points are the support, not the robot."""
    half_x = robot.basket_size[0] / 2.0 - config.basket_floor_margin
    half_y = robot.basket_size[1] / 2.0 - config.basket_floor_margin
    bottom = robot.base_size[2]
    x, y = robot.basket_xy
    return (x - half_x, y - half_y, bottom - config.basket_floor_layer), (
        x + half_x,
        y + half_y,
        bottom + config.basket_floor_layer,
    )


def register_hand_eye_views(
    views: Sequence[tuple[PointCloud, np.ndarray, float]],
    lo: Sequence[float],
    hi: Sequence[float],
    self_filter: SelfFilter,
    support: tuple[Sequence[float], Sequence[float]] | None = None,
) -> PointCloud:
    """Stitch hand-eye views (base frame) on the box ``lo``..``hi``, each without the robot's points at its capture.

    Args:
        views: each view's cloud in the robot base frame, the arm's joint positions and the gripper's
            opening when it was captured.
        lo: the area's lower corner (base frame, m).
        hi: its upper corner.
        self_filter: removes the robot's points of each view at that view's joint state.
        support: a box (lower, upper corner) whose points are kept though they lie on the robot: the
            basket's bottom (:func:`basket_floor`), which is the deck, but is the support objects lie on.

    Returns:
        The merged cloud on the area, each point with the viewpoint of the view that saw it.
    """
    kept = []
    for cloud, joints, opening in views:
        area = crop_box(cloud, lo, hi)
        keep = ~self_filter.robot_mask(area.points, joints, opening)
        if support is not None:
            low, high = np.asarray(support[0]), np.asarray(support[1])
            keep |= np.all((area.points >= low) & (area.points <= high), axis=1)
        kept.append(_subset(area, keep))
    return register_views(kept, lo, hi)
