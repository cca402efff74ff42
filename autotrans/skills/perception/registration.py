"""Cloud registration: the views of the robot's cameras, in the robot base frame, on the working area.

The paper registers the floor's cloud from its two fixed D415s at once (their poses on the base are
calibrated, so the views only need merging in the base frame) and crops it to the area in front of
the robot where the arm works. Each point keeps the viewpoint of the camera that saw it, which the
normals need.

The cameras see the robot as real ones do (its arm when it is out in front, the chassis' edge);
given a :class:`~autotrans.skills.perception.self_filter.SelfFilter` and the arm's joint state, its
points are removed with the robot's geometry, as ROS's robot_self_filter does.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from autotrans.config import RegistrationConfig
from autotrans.errors import InputError
from autotrans.interfaces import DepthCamera, PointCloud
from autotrans.skills.perception.pointcloud import crop_box, merge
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
