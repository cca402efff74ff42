"""Leaves around the hand after a grasp: is the object held, and where to drop it.

CheckHandState (``CheckHandStateError``), a long-running action: 0 NONE (held); 1001 INVALID_INPUT (an
input could not be read); 1002 TIMEOUT; 1003 NOT_HELD (the gripper closed on nothing: the hand-eye
camera sees the ground under it); 1004 UNKNOWN_CAMERA (the named camera is not on the robot).

ComputeDropPoint (``ComputeDropPointError``), a computation: 0 NONE; 1101 INVALID_INPUT (an input could
not be read); 1102 BAD_TARGET (``target`` is neither basket nor bin); 1103 NO_CLOUD (``target="bin"``
without a cloud). No bin seen is no failure: the paper then drops at a default pose in front of the
robot, and the pose says so (``DropPoint.default``).
"""

from __future__ import annotations

import enum
import time
from collections.abc import Mapping
from dataclasses import replace
from typing import Any

import numpy as np
from py_trees.common import Status

from autotrans.behaviours.base import Action
from autotrans.behaviours.grasping import SUPPORTS, support_height
from autotrans.behaviours.long_running import Abort, LongRunningAction, ReportsErrors, error_ports, long_running_ports
from autotrans.behaviours.ports import input_port, output_port
from autotrans.interfaces import Grasp, JointTrajectory, PointCloud
from autotrans.skills.grasping.feasibility import FeasibleGrasp
from autotrans.skills.manipulation.collision import CollisionScene
from autotrans.skills.manipulation.drop_point import (
    Container,
    DropPoint,
    HeldObject,
    basket_drop_point,
    bin_drop_point,
    held_object,
    is_long_and_thin,
    place_held_object,
    upright_release,
)
from autotrans.skills.manipulation.hand_state import (
    HandState,
    camera_rise,
    flange_pose,
    forward_wrist_position,
    points_under_gripper,
    state_from_view,
    state_from_width,
)
from autotrans.skills.manipulation.kinematics import base_to_arm, inverse_many
from autotrans.skills.manipulation.motion import plan_motion

DROP_TARGETS = ("basket", "bin")


class CheckHandStateError(enum.IntEnum):
    """Why CheckHandState failed."""

    NONE = 0
    INVALID_INPUT = 1001
    TIMEOUT = 1002
    NOT_HELD = 1003
    UNKNOWN_CAMERA = 1004


class CheckHandState(LongRunningAction):
    """The paper's hand-state check: partly open -> held; closed -> turn the wrist and count the hand-eye points.

    Fully closed, the wrist (joint 6) turns so the hand-eye camera is on the forward side of the gripper,
    looking down past the fingers; where the support under the camera (the floor, or the basket's floor
    over the basket) lies nearer than the camera's Min-Z plus ``hand_view.beyond_min_range``, the hand also
    rises in the same collision-free motion (or as far as it can: a half, a quarter, ...), since an empty
    hand seeing only what is nearer than Min-Z would count as holding. Once the arm has settled, the
    camera's points in the box under the gripper are counted. Under the threshold (the paper's 100 000 of
    1280x720, scaled to the rendered pixels) the view is occluded by a hanging object: held. SUCCESS when
    held, FAILURE with NOT_HELD (1003) when not; ``held`` is written either way.
    """

    NODE_ID = "CheckHandState"
    PORTS = (
        input_port("camera", str, default="hand", description="the hand-eye camera's name"),
        output_port("held", bool, description="whether an object is held"),
        *long_running_ports(),
    )
    REQUIRES = ("clock", "robot", "config")
    ERROR_CODES = CheckHandStateError

    def setup(self, **kwargs: Any) -> None:
        super().setup(**kwargs)
        self._scene: CollisionScene | None = None

    def start(self) -> None:
        robot = self.resources.need_robot()
        config = self.resources.config
        self._state: HandState | None = state_from_width(robot.gripper.width(), config.hand_state)
        self._turning = False
        self._rise = 0.0
        self._camera = self.get_input("camera")
        if self._state is not None:
            return
        if self._camera not in robot.cameras:
            raise Abort(
                CheckHandStateError.UNKNOWN_CAMERA,
                f"camera {self._camera!r} not on the robot (it has {', '.join(sorted(robot.cameras))})",
            )
        here = np.asarray(robot.arm.joint_state().positions, dtype=float)
        turned = here.copy()
        turned[5] = forward_wrist_position(here, config.arm, config.robot.hand_camera_offset)
        trajectory = self._rise_and_turn(here, turned)
        if trajectory is None:
            speed = config.arm.max_velocity[5] * config.hand_state.wrist_speed_fraction
            duration = max(abs(turned[5] - here[5]) / speed, 1e-3)
            trajectory = JointTrajectory(np.array([duration]), turned.reshape(1, 6))
        robot.arm.follow(trajectory)
        self._turning = True

    def _rise_and_turn(self, here: np.ndarray, turned: np.ndarray) -> JointTrajectory | None:
        """A collision-free motion to the turned wrist with the hand raised so the support is beyond Min-Z.

        None when no rise is needed (the wrist turns alone) or no rise is reachable (the check looks from
        where the hand is).
        """
        config = self.resources.config
        flange = flange_pose(turned, config.arm)
        camera = config.camera
        min_range = camera.min_range_1280 * camera.modelled_width / 1280.0
        offset = config.robot.hand_camera_offset
        support = self._support_under(flange @ np.array([*offset, 1.0]))
        rise = camera_rise(flange, offset, support, min_range, config.hand_view.beyond_min_range)
        self._rise = 0.0
        if rise <= 0.0:
            return None
        if self._scene is None:
            self._scene = CollisionScene.from_config(config)
        opening = self.resources.need_robot().gripper.width()
        to_arm = np.linalg.inv(base_to_arm(config.arm))
        for attempt in range(config.hand_view.rise_tries):
            raised = flange.copy()
            raised[2, 3] += rise / 2.0**attempt
            solutions, valid = inverse_many(
                (to_arm @ raised)[None], config.arm, q6_hint=config.feasibility.wrist_singularity_q6, q_ref=turned
            )
            found = solutions[valid]
            order = np.argsort(np.linalg.norm(found - turned, axis=1), kind="stable")
            free = [found[i] for i in order if not self._scene.in_collision(found[i], opening)]
            for goal in free[:2]:
                plan = plan_motion(
                    self._scene, here, goal, opening, config.motion, config.arm, self.resources.random("hand_state")
                )
                if plan.trajectory is not None:
                    self._rise = rise / 2.0**attempt
                    return plan.trajectory
        return None

    def _support_under(self, point: np.ndarray) -> float:
        """The support's height under ``point`` (base frame): the basket's floor over its footprint, else the floor."""
        robot = self.resources.config.robot
        offset = np.abs(point[:2] - np.asarray(robot.basket_xy, dtype=float))
        if bool(np.all(offset <= np.asarray(robot.basket_size[:2], dtype=float) / 2.0)):
            return robot.base_size[2]
        return self.resources.config.feasibility.floor_height

    def poll(self) -> Status:
        robot = self.resources.need_robot()
        config = self.resources.config
        if self._state is None:
            if not robot.arm.is_done():
                return Status.RUNNING
            self._turning = False
            cloud = robot.cameras[self._camera].capture("base")
            pixels = config.camera.width * config.camera.height
            flange = flange_pose(robot.arm.joint_state().positions, config.arm)
            count = points_under_gripper(cloud.points, flange, config.gripper, config.hand_state)
            self._state = state_from_view(robot.gripper.width(), count, pixels, config.hand_state)
            if self._rise > 0.0:
                self._state = replace(self._state, reason=f"{self._state.reason} (looked {self._rise:.2f} m higher)")
        self.set_output("held", self._state.held)
        self.feedback_message = self._state.reason
        if not self._state.held:
            raise Abort(CheckHandStateError.NOT_HELD, self._state.reason)
        return Status.SUCCESS

    def cancel(self) -> None:
        if self._turning:
            self.resources.need_robot().arm.cancel()
            self._turning = False

    def summary_of_success(self) -> str:
        return self._state.reason if self._state is not None else ""


class ComputeDropPointError(enum.IntEnum):
    """Why ComputeDropPoint failed."""

    NONE = 0
    INVALID_INPUT = 1101
    BAD_TARGET = 1102
    NO_CLOUD = 1103


class ComputeDropPoint(ReportsErrors, Action):
    """Where to drop the held object: over the bin by the paper's rule, or at the next spot over the basket.

    ``bin``: the fixed cameras' cloud, points above the floor + 0.05 m, clustered, the biggest cluster's
    mean x, y and max z + 0.30 m (the paper's equations 5-7); a default pose in front of the robot when
    that cluster is too small (flagged in the pose). ``basket``: spots on a grid over the basket, the
    ``index``-th (or, unbound, the one after this node's previous basket drop point).

    With the executed ``grasp`` and the ``grasped_in`` cloud it was chosen in, the held object is that
    cloud's cluster at the grasp (what the robot saw, not the world's truth): the pose then carries release
    poses where the object's outline fits inside the container (as near the spot as it fits; a long object
    along the heading that overhangs least, over the middle, across the rim) and how far the hand is lowered
    onto them (:func:`~autotrans.skills.manipulation.drop_point.place_held_object`). Into the bin, a held
    object seen at least ``drop_release.upright_min_length`` long hangs upright over the opening's middle instead
    (:func:`~autotrans.skills.manipulation.drop_point.upright_release`), when it is thin as well
    (``drop_spill.upright_max_thickness``: a full bag is as long, but not thin).
    """

    NODE_ID = "ComputeDropPoint"
    PORTS = (
        input_port("target", str, required=True, description="where to drop: basket or bin"),
        input_port(
            "cloud",
            PointCloud,
            description="the fixed cameras' cloud after the lift, robot base frame (for bin; for either target, what "
            "left the grasped_in cloud's cluster is the held object when the same cameras saw both)",
        ),
        input_port("index", int, description="basket spot: objects dropped into it before; unbound, this node counts"),
        input_port("grasp", FeasibleGrasp, description="the executed grasp (SelectGrasp's): the held object is at it"),
        input_port(
            "grasped_in", PointCloud, description="the registered cloud the grasp was chosen in (robot base frame)"
        ),
        input_port(
            "source",
            str,
            default="",
            description="what the object lay on: floor or basket (unbound: basket for the bin, else floor)",
        ),
        output_port("pose", DropPoint, required=True, description="the drop point, robot base frame, gripper down"),
        *error_ports(),
    )
    REQUIRES = ("config",)
    ERROR_CODES = ComputeDropPointError

    @classmethod
    def check(cls, literals: Mapping[str, Any], children: int) -> list[str]:
        problems = []
        target = literals.get("target")
        if target is not None and target not in DROP_TARGETS:
            problems.append(f"target={target!r} must be one of {', '.join(DROP_TARGETS)}")
        index = literals.get("index")
        if index is not None and index < 0:
            problems.append(f"index={index} counts objects dropped before; it cannot be negative")
        source = literals.get("source")
        if source and source not in SUPPORTS:
            problems.append(f"source={source!r} must be one of {', '.join(SUPPORTS)}")
        return problems

    def setup(self, **kwargs: Any) -> None:
        super().setup(**kwargs)
        self._basket_drops = 0

    def initialise(self) -> None:
        self.clear_outcome()
        self._found = ""

    def update(self) -> Status:
        config = self.resources.config
        target = self.get_input("target")
        if target not in DROP_TARGETS:
            return self.fail(ComputeDropPointError.BAD_TARGET, f"target {target!r} is not one of basket, bin")
        source = self.get_input("source")
        if source and source not in SUPPORTS:
            return self.fail(ComputeDropPointError.INVALID_INPUT, f"source {source!r} is not one of floor, basket")
        started = time.perf_counter()
        container: Container | None
        if target == "basket":
            index = self.get_input("index")
            if index is not None and index < 0:
                return self.fail(ComputeDropPointError.INVALID_INPUT, f"index {index} cannot be negative")
            point = basket_drop_point(self._basket_drops if index is None else index, config.drop_point, config.robot)
            self._basket_drops += 1
            container = point.container
        else:
            cloud: PointCloud | None = self.get_input("cloud")
            if cloud is None:
                return self.fail(ComputeDropPointError.NO_CLOUD, "target bin needs the fixed cameras' cloud")
            pixels = config.camera.width * config.camera.height
            point = bin_drop_point(
                cloud,
                config.drop_point,
                config.feasibility.floor_height,
                pixels,
                config.drop_placement.bin_top_band,
                config.drop_carry.bin_wall_inset,
                config.drop_release.rim_at_least_default,
            )
            container = point.container
        held = self._held_object(target)
        if held is not None and container is not None:
            floor = container.floor + config.drop_placement.release_height if target == "basket" else None
            if target == "bin" and is_long_and_thin(held, config.drop_release, config.drop_spill):
                point = upright_release(
                    point, held, container, config.gripper, config.drop_placement, config.drop_release
                )
            else:
                point = place_held_object(point, held, container, floor, config.gripper, config.drop_placement)
        elapsed = time.perf_counter() - started
        self.set_output("pose", point)
        self._found = f"drop over the {target} at {point}"
        self.feedback_message = f"{self._found} ({elapsed:.3f} s)"
        return self.succeed()

    def _held_object(self, target: str) -> HeldObject | None:
        """The held object's cluster at the grasp, when the grasp and its cloud are given and a cluster is there."""
        chosen = self.get_input("grasp")
        cloud: PointCloud | None = self.get_input("grasped_in")
        grasp = chosen.grasp if isinstance(chosen, FeasibleGrasp) else chosen
        if not isinstance(grasp, Grasp) or cloud is None or grasp.frame != "base" or cloud.frame != "base":
            return None
        config = self.resources.config
        source = self.get_input("source") or ("basket" if target == "bin" else "floor")
        return held_object(
            cloud,
            grasp,
            config.gripper,
            config.drop_placement,
            config.segmentation,
            self.resources.random("drop_point"),
            support_height(config, source),
            self.get_input("cloud"),
            config.drop_carry,
        )

    def summary(self) -> str:
        return self._found if self.error_code == ComputeDropPointError.NONE else ""
