"""Perception leaves: register the cameras' clouds for grasping."""

from __future__ import annotations

import time
import typing
from collections.abc import Mapping
from typing import Any

from py_trees.common import Status

from autotrans.behaviours.base import Action
from autotrans.behaviours.ports import input_port, output_port
from autotrans.config import Config
from autotrans.errors import InputError
from autotrans.interfaces import PointCloud, Robot
from autotrans.skills.perception.registration import register_fixed_cameras


class RegisterCloud(Action):
    """Capture the fixed cameras and register their clouds on the picking area, robot base frame.

    The computation finishes within the tick; the feedback gives the points kept and the wall time.
    FAILURE when the area holds no point (nothing in view).
    """

    NODE_ID = "RegisterCloud"
    PORTS = (
        input_port("cameras", str, default="left;right", description="the cameras to merge, separated by ;"),
        output_port("cloud", PointCloud, required=True, description="the registered cloud, robot base frame"),
    )
    REQUIRES = ("robot", "config")

    @classmethod
    def check(cls, literals: Mapping[str, Any], children: int) -> list[str]:
        cameras = literals.get("cameras")
        if cameras is not None and not [name for name in cameras.split(";") if name.strip()]:
            return ["cameras must name at least one camera, e.g. left;right"]
        return []

    def update(self) -> Status:
        robot = typing.cast(Robot, self.resources["robot"])
        config = typing.cast(Config, self.resources["config"])
        names = [name.strip() for name in self.get_input("cameras").split(";") if name.strip()]
        started = time.perf_counter()
        try:
            cloud = register_fixed_cameras(dict(robot.cameras), names, config.registration)
        except InputError as error:
            self.feedback_message = str(error)
            return Status.FAILURE
        elapsed = time.perf_counter() - started
        if len(cloud) == 0:
            self.feedback_message = f"no point of the picking area in view of {', '.join(names)}"
            return Status.FAILURE
        self.set_output("cloud", cloud)
        self.feedback_message = f"{len(cloud)} points from {', '.join(names)} in {elapsed:.2f} s"
        return Status.SUCCESS
