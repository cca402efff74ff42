"""Arm leaves: move the arm, execute a grasp (pre-grasp, approach, close, lift), drop at a pose.

All three are long-running actions (:mod:`autotrans.behaviours.long_running`) that run a sequence of
stages through the robot's ports: each motion stage plans within the tick it starts in
(:mod:`autotrans.skills.manipulation.motion`, wall time recorded) and then follows the trajectory
while the world steps; gripper stages open or close and wait for the fingers to stop. The collision
scene is built from the configuration (``CollisionScene.from_config``); the gripper opening the
checks assume is the one the gripper reports when the stage plans (ExecuteGrasp opens fully on the
floor, and in the basket only as wide as SelectGrasp checked the grasp: ``grasp_opening``). A ``stages`` output lists
each stage with its planner, planning time (wall s), trajectory duration and simulated start and end,
and the stage that failed.

MoveArm (``MoveArmError``): 0 NONE; 901 INVALID_INPUT; 902 TIMEOUT (``timeout_msec`` ran out); 903
BAD_GOAL (``goal`` is neither home nor six joint values within the limits); 904 NO_TRAJECTORY (no
collision-free motion: start or goal in collision, or no path); 905 ARM_TIMEOUT (the arm did not
settle within the trajectory's duration plus ``motion.arm_timeout_margin``, or stopped short of the goal,
with ``arm_recovery.free_and_retry`` off); 906 ARM_BLOCKED (it stopped short again after the recovery: ``ArmFree`` fails
until a MoveArm arrives); 907 GRIPPER_TIMEOUT (the recovery's open did not end within ``motion.gripper_timeout``).

ExecuteGrasp (``ExecuteGraspError``): 0 NONE; 701 INVALID_INPUT; 702 TIMEOUT; 703 NO_IK (the pre-grasp
pose, or a pose along the approach or the lift, has no IK solution within the limits); 704 NO_TRAJECTORY
(no collision-free motion to the pre-grasp, along the approach or along the lift, or every IK solution of
the pre-grasp is in collision); 705 GRIPPER_TIMEOUT (the fingers did not
stop within ``motion.gripper_timeout``); 706 ARM_TIMEOUT; 707 OBJECT_MOVED (the look from the pre-grasp saw
the grasp's object gone: register again).

DropAt (``DropAtError``): 0 NONE; 801 INVALID_INPUT; 802 TIMEOUT; 803 BAD_POSE (``pose`` is neither
x;y;z nor a 4x4 pose); 804 NO_IK (no tool-down hand pose over the point has an IK solution);
805 NO_TRAJECTORY (every solution is in collision, or no collision-free motion there, up or home);
806 GRIPPER_TIMEOUT; 807 ARM_TIMEOUT.

Grasp attempts: ExecuteGrasp begins an attempt in the run's :class:`~autotrans.skills.manipulation.attempts.AttemptLog`
(``RunResources.attempts``) when it starts, and reports the close and the lift to it; DropAt reports
the release. Whichever node's stage point decides the attempt's class writes it to its ``attempt``
output (an AttemptClass value such as ``success`` or ``no_grip``): ExecuteGrasp for a motion failure,
a miss or a slip, DropAt otherwise. The log records only when the trial gave it the world's ground
truth; the nodes' decisions never read it.
"""

from __future__ import annotations

import abc
import enum
import math
from collections.abc import Callable, Mapping
from dataclasses import asdict, dataclass, replace
from typing import Any, ClassVar

import numpy as np
from py_trees.common import Status

from autotrans.behaviours.base import Condition, InputUnavailable
from autotrans.behaviours.grasping import SUPPORTS, grasp_opening, pregrasp_distances, support_height
from autotrans.behaviours.long_running import Abort, LongRunningAction, long_running_ports
from autotrans.behaviours.ports import inout_port, input_port, output_port
from autotrans.config import MotionConfig
from autotrans.interfaces import Grasp, PointCloud, Robot
from autotrans.skills.grasping.contact_escape import free_nearby
from autotrans.skills.grasping.execution import deepened, depth_room
from autotrans.skills.grasping.feasibility import FeasibleGrasp, grasp_flange_poses
from autotrans.skills.grasping.recheck import recheck_grasp
from autotrans.skills.manipulation.attempts import CONTAINERS, AttemptClass, AttemptRecord
from autotrans.skills.manipulation.collision import CollisionScene
from autotrans.skills.manipulation.drop_point import DropPoint, carry_swing, carry_waypoints, tool_tilt
from autotrans.skills.manipulation.kinematics import base_to_arm, forward, inverse_many
from autotrans.skills.manipulation.motion import (
    MotionOutcome,
    MotionPlan,
    load_libraries,
    plan_linear,
    plan_motion,
    time_parametrize,
)

#: A started stage's check: True once it is done; raises Abort when it fails.
Waiter = Callable[[], bool]


@dataclass
class StageRecord:
    """What one stage of an arm action did.

    Attributes:
        name: the stage ("open", "pregrasp", "approach", "close", "lift", ...).
        planner: the motion's planner ("straight", "rrt_connect", "linear"; "" for gripper stages).
        planning_time: wall seconds spent planning.
        duration: the trajectory's duration (simulated s).
        started: simulated time the stage started.
        ended: simulated time it ended (None while it runs).
        outcome: "done", "running" or why it failed.
    """

    name: str
    planner: str = ""
    planning_time: float = 0.0
    duration: float = 0.0
    started: float = 0.0
    ended: float | None = None
    outcome: str = "running"


def parse_joint_goal(text: str, home: tuple[float, ...]) -> np.ndarray:
    """``home`` or six joint values separated by ';' (rad).

    Raises:
        ValueError: for anything else.
    """
    if text.strip().lower() == "home":
        return np.array(home, dtype=float)
    parts = [part.strip() for part in text.split(";")]
    if len(parts) != len(home):
        raise ValueError(f"write home or {len(home)} joint values separated by ';', not {text!r}")
    values = np.array([float(part) for part in parts])
    if not np.isfinite(values).all():
        raise ValueError(f"joint values must be finite, not {text!r}")
    return values


class _ArmSequence(LongRunningAction):
    """Runs ``stages()`` one after the other: each starts something and returns its waiter.

    The stages fail with the subclass's codes named NO_IK, NO_TRAJECTORY, ARM_TIMEOUT and GRIPPER_TIMEOUT.
    """

    REQUIRES: ClassVar[tuple[str, ...]] = ("clock", "config", "robot")

    def setup(self, **kwargs: Any) -> None:
        super().setup(**kwargs)
        load_libraries()  # before the run, so that stage planning times are the planners' own
        self._scene: CollisionScene | None = None
        self._bare_scene: CollisionScene | None = None
        self._cloud_source: object = None
        self.records: list[StageRecord] = []
        self._ended = True
        self.attempt_message = ""
        self._attempt: AttemptRecord | None = None  # the grasp attempt this node's stages belong to
        self._container = "basket"

    # -- what subclasses give -----------------------------------------------------------------------

    @abc.abstractmethod
    def stages(self) -> list[tuple[str, Callable[[], Waiter]]]:
        """The stages, by name, each a function that starts it and returns its waiter (read inputs here)."""

    # -- the sequence ---------------------------------------------------------------------------------

    def start(self) -> None:
        self.records = []
        self._ended = False
        self.attempt_message = ""
        self._steps = self.stages()
        self._index = -1
        self._waiter: Waiter | None = None
        self.set_output("stages", [])

    def poll(self) -> Status:
        while True:
            if self._waiter is not None:
                try:
                    done = self._waiter()
                except Abort as abort:
                    self._finish_record(abort.message)
                    self._end(abort)
                    raise
                if not done:
                    return Status.RUNNING
                self._finish_record("done")
                self.stage_done(self.records[-1].name)
            self._index += 1
            if self._index == len(self._steps):
                self._end(None)
                return Status.SUCCESS
            name, begin = self._steps[self._index]
            self.records.append(StageRecord(name, started=self.robot.clock.now()))
            self.feedback_message = f"stage {name}"
            try:
                self._waiter = begin()
            except Abort as abort:
                self._finish_record(abort.message)
                self._end(abort)
                raise

    def cancel(self) -> None:
        robot = self.resources.robot
        if robot is not None:
            robot.arm.cancel()
        if self.records and self.records[-1].ended is None:
            self._finish_record("cancelled")
        self._end(None, cancelled=True)

    def _end(self, abort: Abort | None, cancelled: bool = False) -> None:
        if not self._ended:
            self._ended = True
            self.sequence_ended(abort, cancelled)

    # -- hooks for the attempt's stage points -----------------------------------------------------------

    def stage_done(self, name: str) -> None:
        """Called when the stage ``name`` has finished well (override)."""

    def sequence_ended(self, abort: Abort | None, cancelled: bool) -> None:
        """Called once when the sequence ends: done (``abort`` None), failed (``abort``), or ``cancelled``."""

    def motion_failure(self, abort: Abort) -> bool:
        """Whether ``abort`` is a motion failure (NO_IK or NO_TRAJECTORY), which classifies an attempt NO_TRAJECTORY."""
        return abort.code in (self.code("NO_IK"), self.code("NO_TRAJECTORY"))

    def report_class(self, attempt_class: AttemptClass | None) -> None:
        """Write an attempt's class to the ``attempt`` output once a stage point has decided it."""
        if attempt_class is not None:
            self.set_output("attempt", attempt_class.value)
            self.attempt_message = f"attempt: {attempt_class.value}"

    def _finish_record(self, outcome: str) -> None:
        record = self.records[-1]
        record.ended = self.robot.clock.now()
        record.outcome = outcome
        self.set_output("stages", [asdict(r) for r in self.records])

    # -- helpers for the stages ---------------------------------------------------------------------

    @property
    def robot(self) -> Robot:
        """The robot's ports."""
        return self.resources.need_robot()

    def code(self, name: str) -> enum.IntEnum:
        """This node's error code called ``name``."""
        return self.ERROR_CODES[name]

    def scenes(self, cloud: PointCloud | None) -> tuple[CollisionScene, CollisionScene]:
        """The scene with ``cloud`` registered (its octree rebuilt only for a new cloud) and one without."""
        config = self.resources.config
        if self._scene is None or self._bare_scene is None:
            self._scene = CollisionScene.from_config(config)
            self._bare_scene = CollisionScene.from_config(config)
            self._cloud_source = None
        if cloud is not self._cloud_source:
            self._scene.set_cloud(None if cloud is None else cloud.points)
            self._cloud_source = cloud
        return self._scene, self._bare_scene

    def now(self) -> float:
        """Simulated time now."""
        return self.robot.clock.now()

    def joints(self) -> np.ndarray:
        """The arm's joint positions now."""
        return np.asarray(self.robot.arm.joint_state().positions, dtype=float)

    def follow_until_stopped(self, plan: MotionPlan, what: str) -> Waiter:
        """:meth:`follow`, with the arm stopping short of the goal counting as arrived (cancelled where it stopped).

        For moves that end where something stops them: a rise as far as it goes, a lowering onto what lies below.
        """

        def as_far_as_it_goes(_: Abort) -> bool:
            self.robot.arm.cancel()
            return True

        return self.when_short(self.follow(plan, what), as_far_as_it_goes)

    def when_short(self, arrived: Waiter, short: Callable[[Abort], bool]) -> Waiter:
        """``arrived``, but its stop short of the goal (ARM_TIMEOUT) goes to ``short``, which answers or raises."""

        def waiter() -> bool:
            try:
                return arrived()
            except Abort as abort:
                if abort.code != self.code("ARM_TIMEOUT"):
                    raise
                return short(abort)

        return waiter

    def follow(self, plan: MotionPlan, what: str) -> Waiter:
        """Record the plan, fail when there is none, else start following it and return its waiter."""
        record = self.records[-1]
        record.planner, record.planning_time, record.duration = plan.planner, plan.planning_time, plan.duration
        if plan.trajectory is None:
            name = "NO_IK" if plan.outcome is MotionOutcome.NO_IK else "NO_TRAJECTORY"
            raise Abort(self.code(name), f"{what}: {plan.reason}")
        self.robot.arm.follow(plan.trajectory)
        motion = self.resources.config.motion
        deadline = self.robot.clock.now() + plan.duration + motion.arm_timeout_margin
        goal = plan.path[-1]

        def arrived() -> bool:
            if not self.robot.arm.is_done():
                if self.robot.clock.now() > deadline:
                    raise Abort(self.code("ARM_TIMEOUT"), f"{what}: the arm did not settle by {deadline:.1f} s")
                return False
            error = float(np.max(np.abs(self.joints() - goal)))
            if error > motion.reached_tolerance:
                raise Abort(
                    self.code("ARM_TIMEOUT"),
                    f"{what}: the arm stopped {error:.3f} rad from its goal (tolerance {motion.reached_tolerance:g})",
                )
            return True

        return arrived

    def move_to(self, goal: np.ndarray, scene: CollisionScene, what: str) -> Waiter:
        """Plan a joint motion to ``goal`` against ``scene`` (out of a contact first: ``escaped``) and follow it."""
        config = self.resources.config

        def plan(start: np.ndarray) -> MotionPlan:
            return plan_motion(
                scene,
                start,
                goal,
                self.robot.gripper.width(),
                config.motion,
                config.arm,
                self.resources.random("arm_motion"),
            )

        return self.follow(self.escaped(plan, scene), what)

    def hand_line(self, flange: np.ndarray, scene: CollisionScene) -> MotionPlan:
        """The plan of a straight hand move from where the arm is to ``flange`` (robot base frame).

        From a start in collision the line starts where a small shift leaves the contact (``escaped``).
        """
        config = self.resources.config

        def plan(start: np.ndarray) -> MotionPlan:
            return plan_linear(
                scene,
                start,
                [flange],
                self.robot.gripper.width(),
                config.motion,
                config.arm,
                config.feasibility.wrist_singularity_q6,
            )

        return self.escaped(plan, scene)

    def escaped(self, plan: Callable[[np.ndarray], MotionPlan], scene: CollisionScene) -> MotionPlan:
        """``plan`` from the joints now; when they are in collision, from a free configuration a shift away.

        A hand closed beside the basket's wall can end millimetres into its model, and every motion from
        there would be refused (:mod:`autotrans.skills.grasping.contact_escape`): the shift to the nearest
        free configuration is prepended, unchecked, and the whole path timed again.
        """
        config = self.resources.config
        here = self.joints()
        first = plan(here)
        if first.outcome is not MotionOutcome.START_IN_COLLISION:
            return first
        opening = self.robot.gripper.width()
        free = free_nearby(
            here,
            lambda q: scene.in_collision(q, opening),
            config.arm,
            config.contact_escape,
            config.feasibility.wrist_singularity_q6,
        )
        if free is None:
            return replace(first, reason=f"{first.reason}; no free configuration within a shift of the hand")
        then = plan(free)
        if not then.planned:
            return replace(then, reason=f"after a shift out of the contact: {then.reason}")
        path = np.vstack([here[None], then.path])
        shift = float(np.linalg.norm((forward(free, config.arm) - forward(here, config.arm))[:3, 3]))
        contact = first.reason.removeprefix("the start is in ")
        reason = f"{shift * 100:.1f} cm out of the contact ({contact}), then {then.reason}"
        return replace(then, path=path, trajectory=time_parametrize(path, config.motion, config.arm), reason=reason)

    def move_hand(self, flange: np.ndarray, scene: CollisionScene, what: str) -> Waiter:
        """Move the hand in a straight line to ``flange`` (robot base frame) against ``scene``."""
        return self.follow(self.hand_line(flange, scene), what)

    def gripper(self, close: bool, width: float | None = None) -> Waiter:
        """Open (fully, or to ``width``), or close with the grasp force; wait for the fingers to stop (or to meet)."""
        config = self.resources.config
        if close:
            self.robot.gripper.close(config.gripper.grasp_force)
        elif width is None:
            self.robot.gripper.open()
        else:
            self.robot.gripper.open(width)
        deadline = self.robot.clock.now() + config.motion.gripper_timeout

        picking = config.picking
        met_since: list[float] = []  # when the fingers met (closing only)

        def met() -> bool:
            if not close or self.robot.gripper.width() > picking.closed_end_width:
                met_since.clear()
                return False
            if not met_since:
                met_since.append(self.robot.clock.now())
            return self.robot.clock.now() - met_since[0] >= picking.closed_end_time - 1e-9

        def stopped() -> bool:
            if self.robot.gripper.is_done() or met():
                return True
            if self.robot.clock.now() > deadline:
                raise Abort(
                    self.code("GRIPPER_TIMEOUT"),
                    f"the gripper did not stop within {config.motion.gripper_timeout:g} s of the "
                    f"{'close' if close else 'open'}",
                )
            return False

        return stopped

    def hand_flange(self) -> np.ndarray:
        """The flange pose now, robot base frame."""
        arm = self.resources.config.arm
        return base_to_arm(arm) @ forward(self.joints(), arm)

    def can_rise(self, q: np.ndarray, scene: CollisionScene) -> bool:
        """Whether the open hand can rise ``motion.retreat_height`` straight up from configuration ``q``."""
        config = self.resources.config
        arm = config.arm
        flange = base_to_arm(arm) @ forward(q, arm)
        flange[2, 3] += config.motion.retreat_height
        opening = config.gripper.max_width
        plan = plan_linear(scene, q, [flange], opening, config.motion, arm, config.feasibility.wrist_singularity_q6)
        return plan.planned

    def raised(self, height: float) -> np.ndarray:
        """The flange pose now, ``height`` metres higher."""
        flange = self.hand_flange()
        flange[2, 3] += height
        return flange

    def free_solutions(self, flanges: np.ndarray, scene: CollisionScene, what: str) -> list[np.ndarray]:
        """Collision-free IK solutions of ``flanges`` (robot base frame), nearest the arm's joints first.

        Raises:
            Abort: NO_IK when no flange pose has an IK solution within the limits, NO_TRAJECTORY when
                every solution is in collision.
        """
        config = self.resources.config
        here = self.joints()
        solutions, valid = inverse_many(
            np.linalg.inv(base_to_arm(config.arm)) @ flanges,
            config.arm,
            q6_hint=config.feasibility.wrist_singularity_q6,
            q_ref=here,
        )
        found = solutions[valid]
        if len(found) == 0:
            raise Abort(self.code("NO_IK"), f"{what}: no IK solution within the joint limits")
        order = np.argsort(np.linalg.norm(found - here, axis=1), kind="stable")
        opening = self.robot.gripper.width()
        free = [found[i] for i in order if not scene.in_collision(found[i], opening)]
        if not free:
            raise Abort(self.code("NO_TRAJECTORY"), f"{what}: all {len(found)} IK solutions are in collision")
        return free

    def summary_of_success(self) -> str:
        planning = sum(r.planning_time for r in self.records)
        planners = ", ".join(f"{r.name} {r.planner}" for r in self.records if r.planner)
        attempt = f"; {self.attempt_message}" if self.attempt_message else ""
        return f"{len(self.records)} stages in {self.elapsed():.1f} s; planning {planning:.3f} s ({planners}){attempt}"


def _stage_ports() -> tuple[Any, ...]:
    return (
        output_port("stages", list, description="each stage: planner, planning time, duration, start, end, outcome"),
        *long_running_ports(),
    )


def _attempt_port() -> Any:
    return output_port(
        "attempt", str, description="the grasp attempt's class when this node ended it (with a ground truth)"
    )


class MoveArmError(enum.IntEnum):
    """Why MoveArm failed."""

    NONE = 0
    INVALID_INPUT = 901
    TIMEOUT = 902
    BAD_GOAL = 903
    NO_TRAJECTORY = 904
    ARM_TIMEOUT = 905
    ARM_BLOCKED = 906
    GRIPPER_TIMEOUT = 907


class MoveArm(_ArmSequence):
    """Move the arm to ``goal`` (home, or six joint values) on a collision-free trajectory; wait until it settles.

    When the arm stops short of the goal (or does not settle: blocked by a contact the collision scene does
    not hold, such as a held long tool against the arm's own links or an object standing out of the basket),
    the same move tried again stops at the same place. So MoveArm frees the arm once (``arm_recovery``):
    it opens the gripper (whatever it holds or pinches is let go), rises the hand straight up as far as the
    scene allows, and plans the move again from the joints the arm has. When that stops short too it fails
    with ARM_BLOCKED (906) and writes ``blocked`` (true; false after a move that arrived), for ``ArmFree`` to
    end the trees' retries; without the recovery a stop short is ARM_TIMEOUT (905).
    """

    NODE_ID = "MoveArm"
    PORTS = (
        input_port("goal", str, default="home", description="home, or six joint positions (rad) separated by ';'"),
        input_port("cloud", PointCloud, description="the registered cloud to avoid (robot base frame)"),
        output_port(
            "blocked",
            bool,
            default="{@arm_blocked}",
            description="whether the arm stayed blocked after the recovery (false once a move arrived)",
        ),
        *_stage_ports(),
    )
    ERROR_CODES = MoveArmError

    def stages(self) -> list[tuple[str, Callable[[], Waiter]]]:
        config = self.resources.config
        text: str = self.get_input("goal")
        try:
            goal = parse_joint_goal(text, config.arm.home)
        except ValueError as error:
            raise Abort(MoveArmError.BAD_GOAL, str(error)) from None
        low, high = np.array(config.arm.joint_min), np.array(config.arm.joint_max)
        if np.any(goal < low) or np.any(goal > high):
            raise Abort(MoveArmError.BAD_GOAL, f"goal {text!r} is outside the joint limits")
        scene, _ = self.scenes(self.get_input("cloud"))
        what = f"move to {text}"
        self.recovered_from = ""
        if not config.arm_recovery.free_and_retry:
            return [("move", lambda: self.move_to(goal, scene, what))]
        return [("move", lambda: self.short_is_recovered(self.move_to(goal, scene, what), goal, scene, what))]

    def short_is_recovered(self, arrived: Waiter, goal: np.ndarray, scene: CollisionScene, what: str) -> Waiter:
        """``arrived``, but a stop short (ARM_TIMEOUT) adds the recovery stages instead of failing."""

        def recover(abort: Abort) -> bool:
            self.robot.arm.cancel()  # hold where it stopped
            self.recovered_from = abort.message
            self._steps.extend(self.recovery(goal, scene, what, abort.message))
            return True

        return self.when_short(arrived, recover)

    def recovery(
        self, goal: np.ndarray, scene: CollisionScene, what: str, first: str
    ) -> list[tuple[str, Callable[[], Waiter]]]:
        """Open the gripper, rise, and the move again from where the arm is; that one stopping short is ARM_BLOCKED."""
        recovery = self.resources.config.arm_recovery
        done: list[str] = []
        steps: list[tuple[str, Callable[[], Waiter]]] = []
        if recovery.open_gripper:

            def release() -> Waiter:
                done.append("opened the gripper")
                return self.gripper(close=False)

            steps.append(("release", release))
        if recovery.rise_height > 0.0:
            steps.append(("rise", lambda: self.rise(recovery.rise_height, scene, done)))

        def blocked(abort: Abort) -> bool:
            freed = ", ".join(done) or "nothing freed"
            raise Abort(MoveArmError.ARM_BLOCKED, f"{first}; after a recovery ({freed}): {abort.message}") from None

        def again() -> Waiter:
            return self.when_short(self.move_to(goal, scene, f"{what} again"), blocked)

        steps.append(("again", again))
        return steps

    def rise(self, height: float, scene: CollisionScene, done: list[str]) -> Waiter:
        """The hand straight up ``height``, or half or a quarter of it where the scene stops that (best effort)."""
        plans = (self.hand_line(self.raised(height * fraction), scene) for fraction in (1.0, 0.5, 0.25))
        plan = next((plan for plan in plans if plan.trajectory is not None), None)
        if plan is None:
            done.append("no room to rise")
            return lambda: True
        arm = self.resources.config.arm
        rise = float((forward(plan.path[-1], arm) - forward(self.joints(), arm))[2, 3])
        done.append(f"rose {rise:.2f} m")
        # The move again starts from wherever the rise stopped.
        return self.follow_until_stopped(plan, "rise")

    def summary_of_success(self) -> str:
        recovered = f"; recovered: {self.recovered_from}" if self.recovered_from else ""
        return super().summary_of_success() + recovered

    def sequence_ended(self, abort: Abort | None, cancelled: bool) -> None:
        if cancelled:
            return
        if abort is None:
            self.set_output("blocked", False)
        elif abort.code == MoveArmError.ARM_BLOCKED:
            self.set_output("blocked", True)


class ArmFree(Condition):
    """SUCCESS unless the last MoveArm left the arm blocked (``blocked``, MoveArm's output; unwritten: free).

    The trees check it where they would try again: a blocked arm stops short of every move, so a retry
    of the same pick or round only repeats the failure until the run's budget ends.
    """

    NODE_ID = "ArmFree"
    PORTS = (
        inout_port("blocked", bool, default="{@arm_blocked}", description="MoveArm's blocked output (unwritten: free)"),
    )

    def update(self) -> Status:
        try:
            blocked = bool(self.get_input("blocked"))
        except InputUnavailable:
            blocked = False
        self.feedback_message = "the arm is blocked" if blocked else "the arm is free"
        return Status.FAILURE if blocked else Status.SUCCESS


class ExecuteGraspError(enum.IntEnum):
    """Why ExecuteGrasp failed."""

    NONE = 0
    INVALID_INPUT = 701
    TIMEOUT = 702
    NO_IK = 703
    NO_TRAJECTORY = 704
    GRIPPER_TIMEOUT = 705
    ARM_TIMEOUT = 706
    OBJECT_MOVED = 707


class ExecuteGrasp(_ArmSequence):
    """Open, move to the pre-grasp, look, approach straight along the grasp's axis, close with the grasp force, lift.

    The pre-grasp is the grasp backed off ``feasibility.pregrasp_distance`` against its approach; the
    motion there avoids the registered ``cloud``. The approach is a straight hand move (checked against
    the cloud but for the fingers, as grasp feasibility is) that ends deeper than the grasp while the
    cloud and the support (``source``: floor or basket) leave room, up to ``grip.extra_depth``
    (:mod:`autotrans.skills.grasping.execution`), or at the grasp when the deeper pose is out of reach;
    the lift rises ``motion.lift_height`` straight up, checked without the cloud (the object is in the
    hand). SUCCESS once lifted: whether the object is held is for the hand-state check to say.

    At the pre-grasp it looks (``recheck``, :mod:`autotrans.skills.grasping.recheck`): the cameras of
    ``recheck.cameras`` are captured and, with the registered cloud's later views, tested for seen-free
    space where the grasp's object was; when the object has left (the wind, a finger brushing it on the
    way), it fails with OBJECT_MOVED (707) before the hand goes in, so that the tree registers again.

    It begins a grasp attempt once the look found the object in place (without the look: at its start),
    with the attempt's perception time at its start (the cloud was taken in the same tick or before, and
    computing takes no simulated time), and reports the close and the lift to the run's attempt log; a
    motion failure on the way to the pre-grasp begins and ends one (no collision-free trajectory), a
    grasp given up at the look is none. ``attempt`` gets the class when the attempt ends here.
    """

    NODE_ID = "ExecuteGrasp"
    PORTS = (
        input_port("grasp", FeasibleGrasp, required=True, description="the grasp (SelectGrasp's), robot base frame"),
        input_port("cloud", PointCloud, description="the registered cloud to avoid (robot base frame)"),
        input_port("source", str, default="", description="where the object lies (floor or basket), for the record"),
        _attempt_port(),
        *_stage_ports(),
    )
    USES = ("ground_truth",)
    ERROR_CODES = ExecuteGraspError

    def setup(self, **kwargs: Any) -> None:
        super().setup(**kwargs)
        self._begin_attempt: Callable[[], None] | None = None
        self.look_message = ""

    def summary_of_success(self) -> str:
        look = f"; look: {self.look_message}" if self.look_message else ""
        return super().summary_of_success() + look

    def stages(self) -> list[tuple[str, Callable[[], Waiter]]]:
        chosen = self.get_input("grasp")
        if isinstance(chosen, FeasibleGrasp):
            grasp, preferred = chosen.grasp, chosen.q_pregrasp
        elif isinstance(chosen, Grasp):
            grasp, preferred = chosen, None
        else:
            raise Abort(ExecuteGraspError.INVALID_INPUT, f"grasp is a {type(chosen).__name__}, not a grasp")
        if grasp.frame != "base":
            raise Abort(ExecuteGraspError.INVALID_INPUT, f"the grasp is in frame {grasp.frame!r}, not base")
        scene, bare = self.scenes(self.get_input("cloud"))
        config = self.resources.config
        source = self.get_input("source")
        flanges, pregrasps = grasp_flange_poses([grasp], scene, pregrasp_distances(config, [grasp], source))
        cloud = self.get_input("cloud")
        # In the basket the hand opens only as wide as SelectGrasp checked it.
        opening = grasp_opening(config, grasp, source)
        room = depth_room(
            grasp,
            None if cloud is None else cloud.points,
            support_height(config, source if source in SUPPORTS else "floor"),
            config.gripper,
            config.grip,
            opening,
        )
        deep_flanges, _ = grasp_flange_poses([deepened(grasp, room)], scene)
        lift = config.motion.lift_height
        log = self.resources.attempts
        started = self.now()

        def begin_attempt() -> None:
            if self._attempt is None:
                log.begin(grasp_point(grasp, config.gripper.hand_depth), source, started)
                self._attempt = log.open_attempt

        self._begin_attempt = begin_attempt
        self.look_message = ""
        if not config.recheck.look:
            begin_attempt()

        def to_pregrasp() -> Waiter:
            # SelectGrasp's configuration when it is free at the opening the gripper has, else the nearest free one.
            if preferred is not None and not scene.in_collision(preferred, self.robot.gripper.width()):
                goal = np.asarray(preferred, dtype=float)
            else:
                goal = self.free_solutions(pregrasps, scene, "the pre-grasp")[0]
            return self.move_to(goal, scene, "to the pre-grasp")

        return [
            ("open", lambda: self.gripper(close=False, width=opening)),
            ("pregrasp", to_pregrasp),
            ("look", lambda: self.look(grasp, cloud, source, begin_attempt)),
            ("approach", lambda: self.approach(deep_flanges[0], flanges[0], scene)),
            ("close", lambda: self.gripper(close=True)),
            ("lift", lambda: self.move_hand(self.raised(lift), bare, "lift")),
        ]

    def look(self, grasp: Grasp, cloud: PointCloud | None, source: str, begin_attempt: Callable[[], None]) -> Waiter:
        """Check that the grasp's object is still in place (``recheck``); begin the attempt when it is.

        Raises:
            Abort: OBJECT_MOVED when the registered points at the grasp are seen free now.
        """
        config = self.resources.config
        if config.recheck.look and cloud is not None:
            cameras = self.robot.cameras
            fresh = [cameras[name].capture("base") for name in config.recheck.cameras if name in cameras]
            found = recheck_grasp(
                grasp,
                cloud,
                fresh,
                config.gripper,
                support_height(config, source if source in SUPPORTS else "floor"),
                config.grasping.visibility_bin,
                config.recheck,
            )
            self.look_message = (
                f"{found.free} of {found.points} points at the grasp seen free in {found.later_views} later views"
            )
            if found.moved(config.recheck):
                raise Abort(
                    ExecuteGraspError.OBJECT_MOVED,
                    f"the object left the grasp: {self.look_message} ({found.free_share:.0%} >= "
                    f"{config.recheck.max_free_share:.0%})",
                )
        begin_attempt()
        return lambda: True

    def approach(self, deep: np.ndarray, grasp: np.ndarray, scene: CollisionScene) -> Waiter:
        """Approach to the deepened grasp's flange pose ``deep``, or to the grasp's own when that cannot be reached.

        An approach the object stops (a soft bag the cloud saw only in part, with holes in its film)
        still ends well once the hand is as deep as the detector's grasp: the arm holds there and the
        fingers close; stopped short of that, it fails as any motion does.
        """
        for flange in (deep, grasp):
            plan = self.hand_line(flange, scene)
            if plan.planned:
                break
        arrived = self.follow(plan, "approach")
        approach_axis = grasp[:3, 2]  # the flange's z axis is the tool's: the grasp's approach

        def deep_enough() -> bool:
            try:
                return arrived()
            except Abort as abort:
                short = float((grasp[:3, 3] - self.hand_flange()[:3, 3]) @ approach_axis)
                if abort.code != self.code("ARM_TIMEOUT") or short > self.resources.config.grip.blocked_tolerance:
                    raise
                self.robot.arm.cancel()
                return True

        return deep_enough

    def stage_done(self, name: str) -> None:
        log = self.resources.attempts
        if self._attempt is None or log.open_attempt is not self._attempt:
            return
        if name == "close":
            met = self.robot.gripper.width() <= self.resources.config.picking.closed_end_width
            self.report_class(log.closed(self.now(), fingers_met=met))
        elif name == "lift":
            self.report_class(log.lifted(self.now()))

    def sequence_ended(self, abort: Abort | None, cancelled: bool) -> None:
        begin, self._begin_attempt = self._begin_attempt, None
        if self._attempt is None and begin is not None and abort is not None and self.motion_failure(abort):
            begin()  # no way to the pre-grasp: an attempt, of no collision-free trajectory
        attempt, self._attempt = self._attempt, None
        if attempt is None:
            return
        attempt.stages.extend(asdict(r) for r in self.records)
        log = self.resources.attempts
        if log.open_attempt is not attempt:
            return
        if abort is not None and self.motion_failure(abort):
            self.report_class(log.motion_failed(self.now(), abort.message))
        elif abort is not None or cancelled:
            self.report_class(log.finish(self.now(), abort.message if abort is not None else "cancelled"))


class DropAtError(enum.IntEnum):
    """Why DropAt failed."""

    NONE = 0
    INVALID_INPUT = 801
    TIMEOUT = 802
    BAD_POSE = 803
    NO_IK = 804
    NO_TRAJECTORY = 805
    GRIPPER_TIMEOUT = 806
    ARM_TIMEOUT = 807


def drop_flanges(position: np.ndarray, palm_offset: float, yaws: int) -> np.ndarray:
    """Tool-down flange poses putting the hand base at ``position``, at ``yaws`` evenly spread headings."""
    angles = np.arange(yaws) * (2.0 * np.pi / yaws)
    flanges = np.tile(np.eye(4), (yaws, 1, 1))
    closing = np.stack([np.cos(angles), np.sin(angles), np.zeros(yaws)], axis=1)
    down = np.array([0.0, 0.0, -1.0])
    flanges[:, :3, 0] = np.cross(closing, down)
    flanges[:, :3, 1] = closing
    flanges[:, :3, 2] = down
    flanges[:, :3, 3] = np.asarray(position, dtype=float) + palm_offset * np.array([0.0, 0.0, 1.0])
    return flanges


def grasp_point(grasp: Grasp, hand_depth: float) -> np.ndarray:
    """The middle of the closing region: the hand base moved half the fingers' length along the approach."""
    return np.asarray(grasp.position, dtype=float) + 0.5 * hand_depth * np.asarray(grasp.approach, dtype=float)


def parse_drop_pose(value: Any) -> np.ndarray:
    """A drop pose: ``x;y;z`` (or a 3-vector) of the hand base, a 4x4 flange pose, or a DropPoint; robot base frame.

    Raises:
        ValueError: for anything else.
    """
    if isinstance(value, DropPoint):
        if value.frame != "base":
            raise ValueError(f"the drop point is in frame {value.frame!r}, not base")
        value = value.position
    if isinstance(value, str):
        parts = [part.strip() for part in value.split(";")]
        if len(parts) != 3:
            raise ValueError(f"write the drop point as x;y;z (m, robot base frame), not {value!r}")
        array = np.array([float(part) for part in parts])
    else:
        array = np.asarray(value, dtype=float)
    if array.shape not in ((3,), (4, 4)) or not np.isfinite(array).all():
        raise ValueError(f"a drop pose is x;y;z or a 4x4 flange pose, not {np.asarray(value).tolist()!r}")
    return array


class DropAt(_ArmSequence):
    """Move the hand over ``pose``, open the gripper, rise straight up, and go home.

    ``pose`` is the point where the hand base goes, ``x;y;z`` in the robot base frame, with the tool
    pointing straight down and the heading (one of ``motion.drop_yaw_samples``) whose collision-free IK
    solution is nearest the arm's joints; or a 4x4 flange pose, taken as it is; or ComputeDropPoint's
    point. The motions over the point and home avoid the registered ``cloud`` when given (the bin's
    walls) and, over the bin, the bin's box up to the rim ComputeDropPoint found (the fixed cameras may
    not see its top); the retreat straight up is checked without them. The carried object is not in the collision scene.

    A point with release poses for the held object (ComputeDropPoint's, given the grasp) is placed in
    stages, its motions timed slower (``drop_placement.carry_speed_fraction``): ``rise`` straight up to the
    carrying height (the object's lowest point over the rim; skipped when the hand is that high or cannot
    rise straight), ``over`` to the best release pose (joint motions that keep the tool within
    ``drop_carry.max_tilt_deg`` of down first, then by rank, then the arm motion keeping the hand lowest)
    that has a free IK solution at that height and a free straight descent, ``lower`` straight down onto it
    (stopping short counts as set down), then open, retreat back up to the carrying height (or
    ``motion.retreat_height``, or not at all, when that is out of reach straight up: the way home is
    planned) and home around the object as it was set down (its points added to the collision scene).
    When every joint motion to a release tips the tool (the grasp left the arm on another wrist branch; a
    held orange or bag fell out sideways halfway), ``over`` is a hand path around the base joint's axis
    that keeps the tool down (:func:`~autotrans.skills.manipulation.drop_point.carry_waypoints`), to the
    best release place it reaches, down to the least height that clears the rim (not for a long object hung
    upright over the bin, ``DropPoint.upright``, whose release turns the tool horizontal). When no release pose can
    be descended onto, the best reachable one is released higher up. Unplaced points (no release poses)
    prefer, among the nearest headings, configurations whose joint motion keeps the tool upright.

    When it ends, it reports the release of the open grasp attempt over ``container`` (unbound: the
    basket when the point lies over the basket's footprint, else the bin); ``attempt`` gets the class.
    """

    NODE_ID = "DropAt"
    PORTS = (
        input_port(
            "pose",
            str,
            required=True,
            description="x;y;z of the hand base (tool down), a 4x4 flange pose, or ComputeDropPoint's point",
        ),
        input_port("cloud", PointCloud, description="the registered cloud to avoid (robot base frame)"),
        input_port("container", str, default="", description="basket or bin, for the record (unbound: by the pose)"),
        _attempt_port(),
        *_stage_ports(),
    )
    USES = ("ground_truth",)
    ERROR_CODES = DropAtError

    @classmethod
    def check(cls, literals: Mapping[str, Any], children: int) -> list[str]:
        problems = super().check(literals, children)
        pose = literals.get("pose")
        if pose is not None:
            try:
                parse_drop_pose(pose)
            except ValueError as error:
                problems.append(str(error))
        container = literals.get("container")
        if container and container not in CONTAINERS:
            problems.append(f"container={container!r} must be one of {', '.join(CONTAINERS)}")
        return problems

    def stages(self) -> list[tuple[str, Callable[[], Waiter]]]:
        config = self.resources.config
        given = self.get_input("pose")
        try:
            pose = parse_drop_pose(given)
        except ValueError as error:
            raise Abort(DropAtError.BAD_POSE, str(error)) from None
        container = self.get_input("container") or self.container_under(pose)
        if container not in CONTAINERS:
            raise Abort(DropAtError.INVALID_INPUT, f"container {container!r} is not one of {', '.join(CONTAINERS)}")
        self._container = container
        self._attempt = self.resources.attempts.open_attempt
        scene, bare = self.scenes(self.get_input("cloud"))
        bin_box = self._bin_box(given, container)
        scene.set_bin(bin_box)
        self._attach_held(given, (scene, bare))
        lower = 0.0
        ranks: np.ndarray | None = None
        clear = -1.0  # no hand path: the object is laid across the rim, or no held object is known
        if isinstance(given, DropPoint) and given.flanges is not None and len(given.flanges):
            flanges, lower, ranks = np.asarray(given.flanges, dtype=float), given.lower, given.ranks
            if not given.across and not given.upright:  # a tool-down hand path cannot end upright
                clear = given.clear
        elif pose.shape == (4, 4):
            flanges = pose[None]
        else:
            flanges = drop_flanges(pose, config.gripper.palm_offset, config.motion.drop_yaw_samples)
        chosen: list[np.ndarray] = []  # the release configuration, once "over" has chosen it

        def above(flange: np.ndarray) -> np.ndarray:
            raised = flange.copy()
            raised[2, 3] += lower
            return raised

        def rise() -> Waiter:
            # Straight up to the carrying height first, so the held object does not sweep the deck or the rim.
            flange = self.hand_flange()
            height = above(flanges[0])[2, 3]
            if lower <= 0.0 or flange[2, 3] >= height:
                return lambda: True
            flange[2, 3] = height
            plan = plan_linear(
                bare,
                self.joints(),
                [flange],
                self.robot.gripper.width(),
                self._carrying_motion(),
                config.arm,
                config.feasibility.wrist_singularity_q6,
            )
            if not plan.planned:
                return lambda: True  # not reachable straight up: the joint move over the point rises instead
            return self.follow(plan, "rise to the carrying height")

        carrying = self._carrying_motion()

        def over() -> Waiter:
            if lower > 0.0:
                release, carry = self._release_over(flanges, ranks, (lower, clear), (scene, bare), chosen, carrying)
                if carry is None:
                    carry = plan_motion(
                        scene,
                        self.joints(),
                        release,
                        self.robot.gripper.width(),
                        carrying,
                        config.arm,
                        self.resources.random("arm_motion"),
                    )
                return self.follow(carry, "over the drop point")
            candidates = self.free_solutions(flanges, scene, "over the drop point")
            # The nearest configuration from which the hand can also rise straight up (a folded arm may
            # fold into itself on the way up); the nearest one when none can.
            # Motions that keep the tool upright first (the sort is stable: nearest first among them).
            candidates.sort(key=lambda q: self._path_profile(self.joints(), q)[1] > 0.0)
            goal = next((q for q in candidates[: config.motion.drop_yaw_samples] if self.can_rise(q, bare)), None)
            return self.move_to(candidates[0] if goal is None else goal, scene, "over the drop point")

        def down() -> Waiter:
            if not chosen:
                return lambda: True
            plan = plan_linear(
                bare,
                self.joints(),
                [chosen[0]],
                self.robot.gripper.width(),
                carrying,
                config.arm,
                config.feasibility.wrist_singularity_q6,
            )
            # The held object meeting what is under it stops the hand short: it has been set down.
            return self.follow_until_stopped(plan, "lower onto the release pose")

        def retreat() -> Waiter:
            # Back up to the carrying height after a lowered release, so the way home passes over what was set down.
            height = max(config.motion.retreat_height, lower if chosen else 0.0)
            plan = plan_linear(
                bare,
                self.joints(),
                [self.raised(height)],
                self.robot.gripper.width(),
                config.motion,
                config.arm,
                config.feasibility.wrist_singularity_q6,
            )
            if not plan.planned and height > config.motion.retreat_height:
                plan = plan_linear(
                    bare,
                    self.joints(),
                    [self.raised(config.motion.retreat_height)],
                    self.robot.gripper.width(),
                    config.motion,
                    config.arm,
                    config.feasibility.wrist_singularity_q6,
                )
            if not plan.planned:
                # No straight way up (the folded arm meets itself, forearm on wrist): the planned way home leaves,
                # around what was set down.
                return lambda: True
            return self.follow(plan, "retreat")

        def release() -> Waiter:
            self._attach_held(None, (scene, bare))  # let go: what was held stays where it was set down
            return self.gripper(close=False)

        home = np.array(config.arm.home, dtype=float)
        steps: list[tuple[str, Callable[[], Waiter]]] = [("over", over)]
        if lower > 0.0:
            steps = [("rise", rise), ("over", over), ("lower", down)]
        return [
            *steps,
            ("open", release),
            ("retreat", retreat),
            ("home", lambda: self.move_to(home, self._set_down_scene(given, chosen, scene), "home")),
        ]

    def _attach_held(self, given: Any, scenes: tuple[CollisionScene, ...]) -> None:
        """Carry the held object ComputeDropPoint saw (``given.held``) on the flange in ``scenes``; None: let go.

        As MoveIt's attached objects: the carries then keep a long tool held off its middle clear of the arm's
        own links and the chassis (the campaign's tools-003: a hoe pressed on the upper arm until the arm
        stalled). Not attached when the arm, holding it, is already in collision where it stands (the object
        seen before the grasp may have shifted in the fingers): no motion could start then.
        """
        held = given.held if isinstance(given, DropPoint) else None
        for scene in scenes:
            scene.set_held(None if held is None else held.points)
        if held is not None and scenes and scenes[-1].in_collision(self.joints(), self.robot.gripper.width()):
            for scene in scenes:
                scene.set_held(None)

    def _set_down_scene(self, given: Any, chosen: list[np.ndarray], scene: CollisionScene) -> CollisionScene:
        """``scene`` with the object just set down added to its cloud, so the way home goes around it.

        The object's points are placed where it was released; ``scene`` itself is returned when nothing was.
        """
        if not chosen or not isinstance(given, DropPoint) or given.held is None:
            return scene
        flange = chosen[0]
        placed = given.held.points @ flange[:3, :3].T + flange[:3, 3]
        cloud: PointCloud | None = self.get_input("cloud")
        points = placed if cloud is None else np.vstack([np.asarray(cloud.points, dtype=float), placed])
        around = CollisionScene.from_config(self.resources.config)
        around.set_cloud(points)
        around.set_bin(self._bin_box(given, self._container))
        return around

    @staticmethod
    def _bin_box(given: Any, container: str) -> tuple[tuple[float, ...], tuple[float, ...]] | None:
        """The bin as a box up to its rim, as ComputeDropPoint found it (the cloud may miss its top), or None."""
        opening = given.container if isinstance(given, DropPoint) else None
        if container != "bin" or opening is None:
            return None
        centre = (float(opening.centre[0]), float(opening.centre[1]), (opening.floor + opening.rim) / 2.0)
        size = (2.0 * float(opening.half[0]), 2.0 * float(opening.half[1]), opening.rim - opening.floor)
        return centre, size

    def _upright_carry(
        self,
        ordered: list[tuple[float, float, float, float, int, np.ndarray]],
        flanges: np.ndarray,
        heights: tuple[float, float],
        scene: CollisionScene,
        bare: CollisionScene,
        motion: MotionConfig,
    ) -> tuple[int, MotionPlan] | None:
        """A tool-down hand path (:func:`carry_waypoints`) to over one of the release poses, and which one.

        The release poses are taken in the candidates' order (``ordered``: rank first), one per place and
        swing (at most ``drop_carry.max_tries``); each at the carrying height ``heights[0]``, halfway down to
        the least height that clears the rim (``heights[1]``), and at that one, since the arm reaches less far
        higher up. The path must end where the hand can still be lowered onto the release. None: there is none.
        """
        config = self.resources.config
        arm = config.arm
        axis = base_to_arm(arm)[:2, 3]
        here, start, width = self.joints(), self.hand_flange(), self.robot.gripper.width()
        lower, clear = heights
        levels = sorted({lower, (lower + clear) / 2.0, clear}, reverse=True)
        tried: set[tuple[int, int, int]] = set()

        def heading_change(candidate: tuple[float, float, float, float, int, np.ndarray]) -> float:
            # How far the wrist turns the hand about the tool axis on the way, beyond the swing: a can held by a
            # hand turning 150 degrees in the folded arm's ramp was knocked out of the fingers.
            flange, q = flanges[candidate[4]], candidate[5]
            swing = carry_swing(start, flange, axis, float(q[0] - here[0]))
            carried = math.atan2(start[1, 1], start[0, 1]) + swing
            return abs(math.remainder(math.atan2(flange[1, 1], flange[0, 1]) - carried, math.pi))

        # By rank, then the least turn of the hand (the closing axis either way round: the fingers are alike).
        ordered = sorted(ordered, key=lambda c: (c[1], round(heading_change(c), 1)))
        for *_, index, q in ordered:
            flange = flanges[index]
            turn = float(q[0] - here[0])
            way = int(np.sign(carry_swing(start, flange, axis, turn)))
            place = (round(float(flange[0, 3]) / 0.02), round(float(flange[1, 3]) / 0.02), way)
            if place in tried:
                continue
            if len(tried) == config.drop_carry.max_tries:
                return None
            tried.add(place)
            for level in levels:
                raised = flange.copy()
                raised[2, 3] += level
                waypoints = carry_waypoints(start, raised, axis, turn, config.drop_carry)
                plan = plan_linear(scene, here, waypoints, width, motion, arm, config.feasibility.wrist_singularity_q6)
                if not plan.planned:
                    continue
                descent = plan_linear(
                    bare, plan.path[-1], [flange], width, motion, arm, config.feasibility.wrist_singularity_q6
                )
                if descent.planned:
                    return index, plan
        return None

    def _path_profile(self, start: np.ndarray, goal: np.ndarray, samples: int = 8) -> tuple[float, float]:
        """The flange's highest point (to 0.1 m) along the straight joint motion from ``start`` to ``goal``.

        Also how far the tool tilts beyond both ``max_tilt_deg`` and its tilt at the start (rad, 0 when it
        never does): a motion onto the other wrist branch turns the hand on its side halfway.
        """
        arm = self.resources.config.arm
        mount = base_to_arm(arm)
        poses = [mount @ forward(start + (goal - start) * t, arm) for t in np.linspace(0.0, 1.0, samples)]
        allowed = max(math.radians(self.resources.config.drop_carry.max_tilt_deg), tool_tilt(poses[0]))
        tipping = max(0.0, max(tool_tilt(pose) for pose in poses) - allowed)
        return round(max(float(pose[2, 3]) for pose in poses), 1), tipping

    def _carrying_motion(self) -> MotionConfig:
        """The motion settings for carrying a placed object: slower and gentler by ``carry_speed_fraction``."""
        config = self.resources.config
        fraction = config.drop_placement.carry_speed_fraction
        motion = config.motion
        return replace(
            motion,
            velocity_scale=motion.velocity_scale * fraction,
            max_acceleration=tuple(a * fraction for a in motion.max_acceleration),
        )

    def _release_over(
        self,
        flanges: np.ndarray,
        ranks: np.ndarray | None,
        heights: tuple[float, float],
        scenes: tuple[CollisionScene, CollisionScene],
        chosen: list[np.ndarray],
        carrying: MotionConfig,
    ) -> tuple[np.ndarray, MotionPlan | None]:
        """The configuration over the first release pose the hand can be lowered onto and rise from.

        ``heights`` are how far above the release the hand is carried and the least of that which clears the rim
        (``DropPoint.lower`` and ``clear``; a negative ``clear``: no hand path, as for a long tool laid across the
        rim, which turned in the fingers during the slower hand path); ``scenes`` are the scene with the cloud
        and the bare one. Returns the configuration and, when the carry there must be a hand path
        (:meth:`_upright_carry`), its plan.

        Each release pose is tried with the hand ``lower`` above it: configurations whose straight joint motion
        keeps the tool upright (:meth:`_path_profile`) first, then by the pose's rank (``DropPoint.ranks``; among
        equal ranks, the configuration whose straight joint motion keeps the hand lowest, then the nearest):
        a collision-free IK solution there from which the straight descent is free. When none can descend, the best pose
        reachable at the carrying height, or at 2/3, 1/3 or none of the way up from the release, is taken
        and released there. When every joint motion from here tips the tool, a hand path that keeps it down is
        looked for first. Appends the release flange pose to ``chosen`` when the hand is to be lowered.
        """
        lower, clear = heights
        scene, bare = scenes
        config = self.resources.config
        width = self.robot.gripper.width()
        here = self.joints()
        ranks = np.zeros(len(flanges)) if ranks is None else np.asarray(ranks, dtype=float)
        candidates: list[tuple[float, float, float, float, int, np.ndarray]] = []
        for index, flange in enumerate(flanges):
            raised = flange.copy()
            raised[2, 3] += lower
            try:
                solutions = self.free_solutions(raised[None], scene, "over the drop point")
            except Abort:
                continue
            for order, q in enumerate(solutions):
                peak, tipping = self._path_profile(here, q)
                # Beyond the two nearest, a solution is worth trying only when its motion keeps the tool upright.
                if tipping == 0.0 or order < 2:
                    distance = float(np.linalg.norm(q - here))
                    candidates.append((float(tipping > 0.0), float(ranks[index]), peak, distance, index, q))
        # Motions that keep the tool within max_tilt_deg of straight down first (a joint motion onto the other
        # wrist branch turns the hand on its side halfway, and the object falls out); then the best rank; among
        # equally good poses the one whose joint motion keeps the hand lowest (a shoulder swung over the top
        # lifts the object 2.5 m and throws it), then the nearest.
        ordered = sorted(candidates, key=lambda c: c[:5])
        for tipped in (False, True):
            if tipped:
                # Every joint motion from here turns the hand on its side (the grasp left the arm on another
                # wrist branch than the releases take): a hand path that keeps the tool down, if there is one.
                carried = None
                if clear >= 0.0:
                    carried = self._upright_carry(ordered, flanges, (lower, clear), scene, bare, carrying)
                if carried is not None:
                    index, carry = carried
                    chosen.append(flanges[index])
                    return carry.path[-1], carry
            for tipping, *_, index, q in ordered:
                if bool(tipping) != tipped:
                    continue
                plan = plan_linear(
                    bare, q, [flanges[index]], width, config.motion, config.arm, config.feasibility.wrist_singularity_q6
                )
                if plan.planned:
                    chosen.append(flanges[index])
                    return q, None
        # None can be descended onto: release at the highest reachable of the carrying height and lower ones.
        failure: Abort | None = None
        for fraction in (1.0, 2.0 / 3.0, 1.0 / 3.0, 0.0):
            raised = np.asarray(flanges, dtype=float).copy()
            raised[:, 2, 3] += lower * fraction
            try:
                return self.free_solutions(raised, scene, "over the drop point")[0], None
            except Abort as abort:
                failure = failure or abort
        assert failure is not None
        raise failure

    def container_under(self, pose: np.ndarray) -> str:
        """The container under ``pose`` (hand base or flange, base frame): the basket over its footprint, else bin."""
        robot = self.resources.config.robot
        point = pose[:3, 3] if pose.shape == (4, 4) else pose
        offset = np.abs(point[:2] - np.asarray(robot.basket_xy, dtype=float))
        return "basket" if bool(np.all(offset <= np.asarray(robot.basket_size[:2], dtype=float) / 2.0)) else "bin"

    def sequence_ended(self, abort: Abort | None, cancelled: bool) -> None:
        attempt, self._attempt = self._attempt, None
        log = self.resources.attempts
        if attempt is None or log.open_attempt is not attempt:
            return
        attempt.stages.extend(asdict(r) for r in self.records)
        if abort is not None and self.motion_failure(abort):
            self.report_class(log.motion_failed(self.now(), abort.message))
        elif abort is not None or cancelled:
            reason = abort.message if abort is not None else "cancelled"
            self.report_class(log.finish(self.now(), reason, self._container))
        else:
            self.report_class(log.released(self._container, self.now()))
