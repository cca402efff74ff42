"""Perception leaves: register the cameras' clouds for grasping, without the robot's own points.

The cameras see the robot; RegisterCloud removes its points with the robot's geometry at the arm's
current joint state and gripper opening (read from the Arm and Gripper ports), as ROS's
robot_self_filter does.

``source="fixed"`` (the default) captures the fixed cameras now and finishes within the tick.
``source="auto"`` chooses by ``over``: the hand-eye camera over the basket (the fixed cameras cannot see
into it), the fixed cameras over the floor; a pick tree passes its own source as ``over``.
``source="hand_eye"`` is the paper's basket registration: the arm moves (collision-free, as MoveArm
moves it: the arm stages of :mod:`autotrans.behaviours.manipulation`) to the three view poses of
``registration.hand_eye_views_basket`` (``over="basket"``) or ``hand_eye_views_floor`` (``over="floor"``),
the hand-eye camera is captured at each, and the views are stitched in the base frame on the area (the
basket's inside, or the picking area), each without the robot's points at its joint state (but for the
basket's bottom: the deck there is the support the objects lie on, as the floor is). The
registration's simulated and wall time go to the ``registration`` output and the feedback.

RegisterCloud fails with error codes (:mod:`autotrans.behaviours.long_running`), ``RegisterCloudError``:
0 NONE; 101 INVALID_INPUT (an input could not be read, or ``source`` / ``over`` is not one of theirs);
102 UNKNOWN_CAMERA (a named camera is not on the robot); 103 NO_POINTS (no point of the area in view: no
cloud); 104 TIMEOUT; 105 NO_IK (a view pose has no IK solution); 106 NO_TRAJECTORY (no collision-free motion
to a view pose); 107 ARM_TIMEOUT; 108 GRIPPER_TIMEOUT (unused: the gripper does not move).
"""

from __future__ import annotations

import enum
import functools
import time
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np
from py_trees.common import Status

from autotrans.behaviours.long_running import Abort, long_running_ports
from autotrans.behaviours.manipulation import Waiter, _ArmSequence, drop_flanges
from autotrans.behaviours.ports import input_port, output_port
from autotrans.errors import InputError
from autotrans.interfaces import PointCloud
from autotrans.skills.perception.registration import (
    basket_area,
    basket_floor,
    register_fixed_cameras,
    register_hand_eye_views,
)
from autotrans.skills.perception.self_filter import SelfFilter

SOURCES = ("fixed", "hand_eye", "auto")
VIEW_SUPPORTS = ("basket", "floor")


class RegisterCloudError(enum.IntEnum):
    """Why RegisterCloud failed."""

    NONE = 0
    INVALID_INPUT = 101
    UNKNOWN_CAMERA = 102
    NO_POINTS = 103
    TIMEOUT = 104
    NO_IK = 105
    NO_TRAJECTORY = 106
    ARM_TIMEOUT = 107
    GRIPPER_TIMEOUT = 108


class RegisterCloud(_ArmSequence):
    """Register a cloud of the picking area or the basket, robot base frame, robot removed.

    ``fixed``: the fixed cameras now, within the tick. ``hand_eye``: the hand-eye camera from three view
    poses over the basket or the floor, the arm moving between them (RUNNING until the last view is
    stitched). The robot's own points are removed with its geometry at the arm's joint state and the
    gripper's opening. The feedback gives the points kept, the robot's points removed and the time.
    FAILURE when the area holds no point (nothing in view, error code NO_POINTS, 103), a camera is
    unknown, or a view pose cannot be reached.
    """

    NODE_ID = "RegisterCloud"
    PORTS = (
        input_port(
            "source",
            str,
            default="fixed",
            description="fixed: the fixed cameras; hand_eye: the hand camera; auto: hand_eye over a basket, else fixed",
        ),
        input_port(
            "cameras", str, default="left;right", description="source fixed: the cameras to merge, separated by ;"
        ),
        input_port(
            "over", str, default="basket", description="source hand_eye or auto: view the basket or the floor's pile"
        ),
        output_port("cloud", PointCloud, required=True, description="the registered cloud, robot base frame"),
        output_port(
            "registration", dict, description="registration time: sim_s (simulated), wall_s, views, planning_s"
        ),
        output_port("stages", list, description="hand_eye: each arm stage with its planner, times and outcome"),
        *long_running_ports(),
    )
    REQUIRES = ("robot", "config")
    USES = ("clock",)
    ERROR_CODES = RegisterCloudError

    @classmethod
    def check(cls, literals: Mapping[str, Any], children: int) -> list[str]:
        problems = super().check(literals, children)
        cameras = literals.get("cameras")
        if cameras is not None and not [name for name in cameras.split(";") if name.strip()]:
            problems.append("cameras must name at least one camera, e.g. left;right")
        source, over = literals.get("source"), literals.get("over")
        if source is not None and source not in SOURCES:
            problems.append(f"source={source!r} must be one of {', '.join(SOURCES)}")
        if over is not None and over not in VIEW_SUPPORTS:
            problems.append(f"over={over!r} must be one of {', '.join(VIEW_SUPPORTS)}")
        return problems

    def setup(self, **kwargs: Any) -> None:
        super().setup(**kwargs)
        self._self_filter = SelfFilter.from_config(self.resources.config)
        self._instant = True

    # -- the lifecycle: fixed within the tick, hand_eye as a long-running arm sequence -----------------

    def initialise(self) -> None:
        self._registered = ""
        self._source = self.get_input("source")
        if self._source == "auto":
            self._source = "hand_eye" if self.get_input("over") == "basket" else "fixed"
        self._instant = self._source != "hand_eye"
        if self._instant:
            self.clear_outcome()
            return
        self._wall_start = time.perf_counter()
        self._views: list[tuple[PointCloud, np.ndarray, float]] = []
        super().initialise()

    def update(self) -> Status:
        if not self._instant:
            return super().update()
        if self._source != "fixed":
            return self.fail(
                RegisterCloudError.INVALID_INPUT, f"source {self._source!r} is not one of {', '.join(SOURCES)}"
            )
        return self._register_fixed()

    def summary(self) -> str:
        return self._registered if self.error_code == RegisterCloudError.NONE else ""

    # -- fixed cameras --------------------------------------------------------------------------------

    def _register_fixed(self) -> Status:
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
        self.set_output("registration", {"source": "fixed", "sim_s": 0.0, "wall_s": elapsed, "views": len(names)})
        self._registered = (
            f"{len(cloud)} points from {', '.join(names)} ({len(area) - len(cloud)} of the robot's own removed)"
        )
        self.feedback_message = f"{self._registered} in {elapsed:.2f} s"
        return self.succeed()

    # -- hand-eye camera ------------------------------------------------------------------------------

    def stages(self) -> list[tuple[str, Callable[[], Waiter]]]:
        config = self.resources.config
        over = self.get_input("over")
        if over not in VIEW_SUPPORTS:
            raise Abort(RegisterCloudError.INVALID_INPUT, f"over {over!r} is not one of {', '.join(VIEW_SUPPORTS)}")
        camera = config.registration.hand_eye_camera
        if camera not in self.robot.cameras:
            raise Abort(
                RegisterCloudError.UNKNOWN_CAMERA,
                f"camera {camera} not on the robot (it has {', '.join(sorted(self.robot.cameras))})",
            )
        registration = config.registration
        flat = registration.hand_eye_views_basket if over == "basket" else registration.hand_eye_views_floor
        positions = np.asarray(flat, dtype=float).reshape(-1, 3)
        _, bare = self.scenes(None)
        steps: list[tuple[str, Callable[[], Waiter]]] = []
        for index, position in enumerate(positions, start=1):
            steps.append((f"view {index}", functools.partial(self._to_view, position, index, bare)))
            steps.append((f"capture {index}", lambda: self._capture(camera)))
        steps.append(("stitch", lambda: self._stitch(over, camera)))
        return steps

    def _to_view(self, position: np.ndarray, index: int, scene: Any) -> Waiter:
        """Move the hand, tool down, to the view pose at ``position`` (the nearest collision-free heading)."""
        config = self.resources.config
        flanges = drop_flanges(position, config.gripper.palm_offset, config.motion.drop_yaw_samples)
        goal = self.free_solutions(flanges, scene, f"view pose {index}")[0]
        return self.move_to(goal, scene, f"to view pose {index}")

    def _capture(self, camera: str) -> Waiter:
        """Capture the hand-eye camera here, with the joint state and opening for its self filter."""
        cloud = self.robot.cameras[camera].capture("base")
        self._views.append((cloud, self.joints(), self.robot.gripper.width()))
        return lambda: True

    def _stitch(self, over: str, camera: str) -> Waiter:
        """Stitch the views on the area, record the time; NO_POINTS when nothing is left."""
        config = self.resources.config
        support = None
        if over == "basket":
            lo, hi = basket_area(config.robot, config.registration)
            support = basket_floor(config.robot, config.registration)
        else:
            lo, hi = config.registration.pick_area_min, config.registration.pick_area_max
        cloud = register_hand_eye_views(self._views, lo, hi, self._self_filter, support)
        wall = time.perf_counter() - self._wall_start
        simulated = self.elapsed()
        planning = sum(record.planning_time for record in self.records)
        if len(cloud) == 0:
            raise Abort(
                RegisterCloudError.NO_POINTS, f"no point of the {over} area in {len(self._views)} views of {camera}"
            )
        self.set_output("cloud", cloud)
        self.set_output(
            "registration",
            {
                "source": "hand_eye",
                "sim_s": simulated,
                "wall_s": wall,
                "views": len(self._views),
                "planning_s": planning,
            },
        )
        self._registered = (
            f"{len(cloud)} points from {len(self._views)} views of {camera} over the {over} "
            f"in {simulated:.1f} s simulated, {wall:.2f} s wall"
        )
        self.feedback_message = self._registered
        return lambda: True
