"""Perception leaves: register the cameras' clouds for grasping, without the robot's own points.

The cameras see the robot; RegisterCloud removes its points with the robot's geometry at the arm's
current joint state and gripper opening (read from the Arm and Gripper ports), as ROS's
robot_self_filter does.

RegisterCloud fails with error codes (:mod:`autotrans.behaviours.long_running`), ``RegisterCloudError``:
0 NONE; 101 INVALID_INPUT (the cameras input could not be read); 102 UNKNOWN_CAMERA (a named camera is not
on the robot); 103 NO_POINTS (no point of the picking area in view: no cloud).
"""

from __future__ import annotations

import enum
import time
from collections.abc import Mapping
from typing import Any

from py_trees.common import Status

from autotrans.behaviours.base import Action
from autotrans.behaviours.long_running import ReportsErrors, error_ports
from autotrans.behaviours.ports import input_port, output_port
from autotrans.errors import InputError
from autotrans.interfaces import PointCloud
from autotrans.skills.perception.registration import register_fixed_cameras
from autotrans.skills.perception.self_filter import SelfFilter


class RegisterCloudError(enum.IntEnum):
    """Why RegisterCloud failed."""

    NONE = 0
    INVALID_INPUT = 101
    UNKNOWN_CAMERA = 102
    NO_POINTS = 103


class RegisterCloud(ReportsErrors, Action):
    """Capture the fixed cameras and register their clouds on the picking area, robot base frame, robot removed.

    The robot's own points are removed with its geometry at the arm's joint state and the gripper's
    opening. The computation finishes within the tick; the feedback gives the points kept, the robot's
    points removed and the wall time.
    FAILURE when the area holds no point (nothing in view, error code NO_POINTS, 103) or a camera is unknown.
    """

    NODE_ID = "RegisterCloud"
    PORTS = (
        input_port("cameras", str, default="left;right", description="the cameras to merge, separated by ;"),
        output_port("cloud", PointCloud, required=True, description="the registered cloud, robot base frame"),
        *error_ports(),
    )
    REQUIRES = ("robot", "config")
    ERROR_CODES = RegisterCloudError

    @classmethod
    def check(cls, literals: Mapping[str, Any], children: int) -> list[str]:
        cameras = literals.get("cameras")
        if cameras is not None and not [name for name in cameras.split(";") if name.strip()]:
            return ["cameras must name at least one camera, e.g. left;right"]
        return []

    def setup(self, **kwargs: Any) -> None:
        super().setup(**kwargs)
        self._self_filter = SelfFilter.from_config(self.resources.config)

    def initialise(self) -> None:
        self.clear_outcome()
        self._registered = ""

    def update(self) -> Status:
        robot = self.resources.need_robot()
        config = self.resources.config
        names = [name.strip() for name in self.get_input("cameras").split(";") if name.strip()]
        started = time.perf_counter()
        joints = robot.arm.joint_state().positions
        opening = robot.gripper.width()
        try:
            area = register_fixed_cameras(dict(robot.cameras), names, config.registration)
        except InputError as error:
            return self.fail(RegisterCloudError.UNKNOWN_CAMERA, str(error))
        cloud = self._self_filter.apply(area, joints, opening)
        elapsed = time.perf_counter() - started
        if len(cloud) == 0:
            return self.fail(
                RegisterCloudError.NO_POINTS,
                f"no point of the picking area in view of {', '.join(names)}"
                + (f" but the robot's own {len(area)}" if len(area) else ""),
            )
        self.set_output("cloud", cloud)
        self._registered = (
            f"{len(cloud)} points from {', '.join(names)} ({len(area) - len(cloud)} of the robot's own removed)"
        )
        self.feedback_message = f"{self._registered} in {elapsed:.2f} s"
        return self.succeed()

    def summary(self) -> str:
        return self._registered if self.error_code == RegisterCloudError.NONE else ""
