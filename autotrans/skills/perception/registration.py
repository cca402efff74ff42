"""Cloud registration: the views of the robot's cameras, in the robot base frame, on the working area.

The paper registers the floor's cloud from its two fixed D415s at once (their poses on the base are
calibrated, so the views only need merging in the base frame) and crops it to the area in front of
the robot where the arm works. Each point keeps the viewpoint of the camera that saw it, which the
normals need.
"""

from __future__ import annotations

from collections.abc import Sequence

from autotrans.config import RegistrationConfig
from autotrans.errors import InputError
from autotrans.interfaces import DepthCamera, PointCloud
from autotrans.skills.perception.pointcloud import crop_box, merge


def register_views(views: Sequence[PointCloud], lo: Sequence[float], hi: Sequence[float]) -> PointCloud:
    """Merge views of one frame and keep the points inside the box ``lo``..``hi`` of that frame."""
    return crop_box(merge(views), lo, hi)


def register_fixed_cameras(
    cameras: dict[str, DepthCamera], names: Sequence[str], config: RegistrationConfig
) -> PointCloud:
    """Capture the named cameras now and register their clouds on the picking area (robot base frame).

    Raises:
        InputError: for a camera the robot does not have.
    """
    missing = [name for name in names if name not in cameras]
    if missing:
        raise InputError(f"camera(s) {', '.join(missing)} not on the robot (it has {', '.join(sorted(cameras))})")
    return register_views([cameras[name].capture("base") for name in names], config.pick_area_min, config.pick_area_max)
