"""MoveArm, ExecuteGrasp and DropAt on a mocked blackboard with a fake arm, gripper and clock."""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from types import SimpleNamespace

import numpy as np
import pytest

from autotrans.behaviours.manipulation import DropAtError, ExecuteGraspError, MoveArmError
from autotrans.config import Config
from autotrans.interfaces import Grasp, JointState, JointTrajectory, PointCloud
from autotrans.skills.grasping.execution import depth_room
from autotrans.skills.manipulation import kinematics
from autotrans.skills.manipulation.collision import CollisionScene
from autotrans.testing import F, FakeClock, R, S, make_node, read_blackboard, seed_blackboard, tick

CONFIG = Config()
SCENE = CollisionScene.from_config(CONFIG)


@dataclass
class FakeArm:
    """An arm that reaches a trajectory's end when the test says so."""

    positions: np.ndarray = field(default_factory=lambda: np.array(CONFIG.arm.home))
    followed: list[JointTrajectory] = field(default_factory=list)
    done: bool = True
    cancels: int = 0

    def joint_state(self) -> JointState:
        return JointState(self.positions.copy(), np.zeros(6))

    def follow(self, trajectory: JointTrajectory) -> None:
        self.followed.append(trajectory)
        self.done = False

    def is_done(self) -> bool:
        return self.done

    def cancel(self) -> None:
        self.cancels += 1
        self.done = True

    def arrive(self, offset: float = 0.0) -> None:
        self.positions = self.followed[-1].positions[-1] + offset
        self.done = True


@dataclass
class FakeGripper:
    opening: float = 0.0
    done: bool = True
    commands: list[str] = field(default_factory=list)

    def open(self, width: float | None = None) -> None:
        self.commands.append("open" if width is None else f"open {width:g}")
        self.opening, self.done = CONFIG.gripper.max_width if width is None else width, False

    def close(self, force: float) -> None:
        self.commands.append(f"close {force:g}")
        self.done = False

    def width(self) -> float:
        return self.opening

    def is_done(self) -> bool:
        return self.done


def robot_and_clock():
    clock = FakeClock()
    robot = SimpleNamespace(clock=clock, arm=FakeArm(), gripper=FakeGripper(), cameras={})
    return robot, clock


def node(node_id: str, robot, clock, config: Config = CONFIG, **ports: str):
    bound = {"error_code": "{code}", "error_msg": "{msg}", "stages": "{stages}", **ports}
    return make_node(node_id, ports=bound, resources={"clock": clock, "robot": robot, "config": config})


def tool_down_joints(xyz) -> np.ndarray:
    flange = np.eye(4)
    flange[:3, :3] = np.diag([1.0, -1.0, -1.0])
    flange[:3, 3] = xyz
    mount = kinematics.base_to_arm(CONFIG.arm)
    solutions = kinematics.inverse(np.linalg.inv(mount) @ flange, CONFIG.arm, q_ref=np.array(CONFIG.arm.home))
    free = [q for q in solutions if not SCENE.in_collision(q, CONFIG.gripper.max_width)]
    return min(free, key=lambda q: float(np.abs(q - np.array(CONFIG.arm.home)).sum()))


def floor_grasp(x: float = 1.3, y: float = 0.1, z: float = 0.08) -> Grasp:
    """A top-down grasp: approach straight down, closing along y."""
    rotation = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])
    return Grasp(np.array([x, y, z]), rotation, width=0.06)


# -- MoveArm ----------------------------------------------------------------------------------------


def test_move_arm_plans_follows_and_succeeds_once_the_arm_has_arrived():
    robot, clock = robot_and_clock()
    robot.arm.positions = tool_down_joints((1.2, 0.3, 0.6))
    mover = node("MoveArm", robot, clock, goal="home")
    assert tick(mover) == R and len(robot.arm.followed) == 1
    trajectory = robot.arm.followed[0]
    assert np.allclose(trajectory.positions[-1], CONFIG.arm.home)
    clock.advance(trajectory.times[-1])
    assert tick(mover) == R
    robot.arm.arrive()
    assert tick(mover) == S and read_blackboard("code") == 0
    [stage] = read_blackboard("stages")
    assert stage["name"] == "move" and stage["outcome"] == "done" and stage["planner"] in ("straight", "rrt_connect")
    assert stage["planning_time"] > 0.0 and stage["duration"] == pytest.approx(trajectory.times[-1])
    assert "1 stages" in mover.summary()


def test_move_arm_takes_six_joint_values():
    robot, clock = robot_and_clock()
    goal = tool_down_joints((1.2, -0.3, 0.6))
    mover = node("MoveArm", robot, clock, goal="{goal}")
    seed_blackboard({"goal": ";".join(f"{v:.6f}" for v in goal)})
    assert tick(mover) == R
    assert np.allclose(robot.arm.followed[0].positions[-1], goal, atol=1e-6)


@pytest.mark.parametrize("goal", ["1;2;3", "somewhere", "0;0;9;0;0;0"])
def test_move_arm_refuses_a_bad_goal(goal):
    robot, clock = robot_and_clock()
    mover = node("MoveArm", robot, clock, goal="{goal}")
    seed_blackboard({"goal": goal})
    assert tick(mover) == F and read_blackboard("code") == MoveArmError.BAD_GOAL
    assert robot.arm.followed == []


def test_move_arm_fails_without_a_collision_free_trajectory():
    robot, clock = robot_and_clock()
    flange = np.eye(4)
    flange[:3, :3] = np.diag([1.0, -1.0, -1.0])
    flange[:3, 3] = (1.2, -0.3, 0.6)
    solutions = kinematics.inverse(np.linalg.inv(kinematics.base_to_arm(CONFIG.arm)) @ flange, CONFIG.arm)
    goal = next(q for q in solutions if SCENE.in_collision(q, 0.0))  # a branch that folds the arm into the robot
    mover = node("MoveArm", robot, clock, goal=";".join(f"{v:.6f}" for v in goal))
    assert tick(mover) == F and read_blackboard("code") == MoveArmError.NO_TRAJECTORY
    assert "goal is in collision" in read_blackboard("msg")
    assert read_blackboard("stages")[0]["outcome"].startswith("move to")


def hand_into_the_basket_wall(depth: float, z: float = 1.03) -> np.ndarray:
    """Tool-down joints with the palm ``depth`` metres past where it first meets the basket's side wall."""
    mount = kinematics.base_to_arm(CONFIG.arm)

    def nearest(y: float, ref: np.ndarray) -> np.ndarray:
        flange = np.eye(4)
        flange[:3, :3] = np.diag([1.0, -1.0, -1.0])
        flange[:3, 3] = (-0.18, y, z)
        solutions = kinematics.inverse(np.linalg.inv(mount) @ flange, CONFIG.arm, q_ref=ref)
        return min(solutions, key=lambda q: float(np.abs(q - ref).max()))

    q = tool_down_joints((-0.18, 0.1, z))
    for y in np.arange(0.1, 0.31, 0.001):
        q = nearest(float(y), q)
        if SCENE.in_collision(q, 0.06):
            return nearest(float(y) + depth, q)
    raise AssertionError("the hand never met the wall")


def test_move_arm_from_a_hand_pressed_into_the_basket_wall_shifts_out_of_the_contact_first():
    robot, clock = robot_and_clock()
    start = hand_into_the_basket_wall(0.002)
    robot.arm.positions, robot.gripper.opening = start, 0.06
    assert ("palm", "basket") in SCENE.colliding_pairs(start, 0.06)  # every plan from here would be refused
    mover = node("MoveArm", robot, clock, goal="home")
    assert tick(mover) == R
    trajectory = robot.arm.followed[0]
    assert np.allclose(trajectory.positions[0], start, atol=0.02)
    assert np.allclose(trajectory.positions[-1], CONFIG.arm.home)
    robot.arm.arrive()
    assert tick(mover) == S


def test_move_arm_from_a_hand_deep_in_the_basket_wall_has_no_trajectory_and_says_why():
    robot, clock = robot_and_clock()
    robot.arm.positions, robot.gripper.opening = hand_into_the_basket_wall(0.05), 0.06
    mover = node("MoveArm", robot, clock, goal="home")
    assert tick(mover) == F and read_blackboard("code") == MoveArmError.NO_TRAJECTORY
    message = read_blackboard("msg")
    assert "the start is in collision" in message and "no free configuration within a shift of the hand" in message


NO_RECOVERY = replace(CONFIG, arm_recovery=replace(CONFIG.arm_recovery, free_and_retry=False))


def test_move_arm_times_out_when_the_arm_does_not_settle_and_cancels_it():
    robot, clock = robot_and_clock()
    robot.arm.positions = tool_down_joints((1.2, 0.3, 0.6))
    mover = node("MoveArm", robot, clock, goal="home", config=NO_RECOVERY)
    assert tick(mover) == R
    clock.advance(robot.arm.followed[0].times[-1] + CONFIG.motion.arm_timeout_margin + 0.1)
    assert tick(mover) == F and read_blackboard("code") == MoveArmError.ARM_TIMEOUT
    assert robot.arm.cancels == 1


def test_move_arm_without_the_recovery_fails_when_the_arm_stops_short():
    robot, clock = robot_and_clock()
    robot.arm.positions = tool_down_joints((1.2, 0.3, 0.6))
    mover = node("MoveArm", robot, clock, goal="home", config=NO_RECOVERY)
    assert tick(mover) == R
    robot.arm.arrive(offset=0.2)
    assert tick(mover) == F and read_blackboard("code") == MoveArmError.ARM_TIMEOUT
    assert "stopped 0.200 rad from its goal" in read_blackboard("msg")


def stopped_short_then(robot, clock, mover, offset_again: float) -> list[str]:
    """Stop the first move 0.2 rad short, let the recovery run, end the move again ``offset_again`` off its goal."""
    assert tick(mover) == R
    robot.arm.arrive(offset=0.2)
    assert tick(mover) == R  # the recovery began: the gripper opens
    assert robot.gripper.commands == ["open"]
    robot.gripper.done = True
    assert tick(mover) == R  # rising
    assert len(robot.arm.followed) == 2
    rise = robot.arm.followed[1].positions
    arm = CONFIG.arm
    up = kinematics.forward(rise[-1], arm)[2, 3] - kinematics.forward(rise[0], arm)[2, 3]
    assert up == pytest.approx(CONFIG.arm_recovery.rise_height, abs=2e-3)
    robot.arm.arrive()
    assert tick(mover) == R  # the move again, planned from where the rise left the arm
    assert len(robot.arm.followed) == 3
    np.testing.assert_allclose(robot.arm.followed[2].positions[-1], CONFIG.arm.home, atol=1e-9)
    robot.arm.arrive(offset=offset_again)
    tick(mover)
    return [stage["name"] for stage in read_blackboard("stages")]


def test_move_arm_stopped_short_opens_the_gripper_rises_and_arrives_on_the_move_again():
    robot, clock = robot_and_clock()
    robot.arm.positions = tool_down_joints((1.2, 0.3, 0.6))
    mover = node("MoveArm", robot, clock, goal="home", blocked="{blocked}")
    assert stopped_short_then(robot, clock, mover, 0.0) == ["move", "release", "rise", "again"]
    assert mover.status == S and read_blackboard("blocked") is False
    assert "recovered: move to home: the arm stopped 0.200 rad" in mover.summary_of_success()


def test_move_arm_stopped_short_again_after_the_recovery_is_blocked():
    robot, clock = robot_and_clock()
    robot.arm.positions = tool_down_joints((1.2, 0.3, 0.6))
    mover = node("MoveArm", robot, clock, goal="home", blocked="{blocked}")
    stopped_short_then(robot, clock, mover, 0.1)
    assert mover.status == F and read_blackboard("code") == MoveArmError.ARM_BLOCKED
    assert read_blackboard("blocked") is True
    message = read_blackboard("msg")
    assert message.startswith("move to home: the arm stopped 0.200 rad")
    assert (
        "after a recovery (opened the gripper, rose 0.10 m): move to home again: the arm stopped 0.100 rad" in message
    )


def test_arm_free_until_a_move_arm_says_the_arm_is_blocked():
    free = make_node("ArmFree", ports={"blocked": "{blocked}"})
    assert tick(free) == S  # nothing has said otherwise
    seed_blackboard({"blocked": True})
    assert tick(free) == F and "blocked" in free.feedback_message
    seed_blackboard({"blocked": False})
    assert tick(free) == S


def test_move_arm_halted_cancels_the_arm():
    robot, clock = robot_and_clock()
    robot.arm.positions = tool_down_joints((1.2, 0.3, 0.6))
    mover = node("MoveArm", robot, clock, goal="home")
    assert tick(mover) == R
    mover.stop(R.__class__.INVALID)
    assert robot.arm.cancels == 1 and read_blackboard("stages")[0]["outcome"] == "cancelled"


# -- ExecuteGrasp -----------------------------------------------------------------------------------


def run_grasp_to_the_end(robot, clock, grasper) -> list[str]:
    """Drive the fakes through every stage; return the stage names seen running."""
    seen = []
    for _ in range(12):
        status = tick(grasper)
        if status != R:
            break
        seen.append(grasper.feedback_message)
        clock.advance(0.5)
        if not robot.gripper.done:
            robot.gripper.done = True
            if robot.gripper.commands[-1].startswith("close"):
                robot.gripper.opening = 0.06
        elif not robot.arm.done:
            robot.arm.arrive()
    return seen


def test_execute_grasp_opens_moves_approaches_closes_and_lifts():
    robot, clock = robot_and_clock()
    grasper = node("ExecuteGrasp", robot, clock, grasp="{grasp}")
    grasp = floor_grasp()
    seed_blackboard({"grasp": grasp})
    seen = run_grasp_to_the_end(robot, clock, grasper)
    assert grasper.status == S and read_blackboard("code") == 0, read_blackboard("msg")
    assert seen == [f"stage {name}" for name in ("open", "pregrasp", "approach", "close", "lift")]
    assert robot.gripper.commands == ["open", f"close {CONFIG.gripper.grasp_force:g}"]
    stages = read_blackboard("stages")
    # The look (no cloud, nothing to check) finishes within the tick the pre-grasp ends in.
    assert [s["name"] for s in stages] == ["open", "pregrasp", "look", "approach", "close", "lift"]
    assert [s["planner"] for s in stages][3:] == ["linear", "", "linear"]
    mount = kinematics.base_to_arm(CONFIG.arm)
    hand = [mount @ kinematics.forward(t.positions[-1], CONFIG.arm) for t in robot.arm.followed]
    pregrasp, at_grasp, lifted = (pose[:3, 3] for pose in hand)
    offset = CONFIG.gripper.palm_offset
    # Without a cloud only the floor bounds the approach: it ends deeper, the fingertips clear of the floor.
    deeper = depth_room(grasp, None, CONFIG.feasibility.floor_height, CONFIG.gripper, CONFIG.grip)
    assert 0.0 < deeper <= CONFIG.grip.extra_depth
    assert at_grasp == pytest.approx(grasp.position + [0.0, 0.0, offset - deeper], abs=1e-6)
    at_detected = grasp.position + [0.0, 0.0, offset]
    assert pregrasp == pytest.approx(at_detected + [0.0, 0.0, CONFIG.feasibility.pregrasp_distance], abs=1e-6)
    assert lifted == pytest.approx(at_grasp + [0.0, 0.0, CONFIG.motion.lift_height], abs=1e-6)


def test_execute_grasp_without_a_grasp_is_invalid_input():
    robot, clock = robot_and_clock()
    grasper = node("ExecuteGrasp", robot, clock, grasp="{grasp}")
    assert tick(grasper) == F and read_blackboard("code") == ExecuteGraspError.INVALID_INPUT
    seed_blackboard({"grasp": "a text"})
    assert tick(grasper) == F and read_blackboard("code") == ExecuteGraspError.INVALID_INPUT


def test_execute_grasp_out_of_reach_has_no_ik():
    robot, clock = robot_and_clock()
    grasper = node("ExecuteGrasp", robot, clock, grasp="{grasp}")
    seed_blackboard({"grasp": floor_grasp(x=3.0)})
    assert tick(grasper) == R
    robot.gripper.done = True
    assert tick(grasper) == F and read_blackboard("code") == ExecuteGraspError.NO_IK
    assert read_blackboard("stages")[-1]["name"] == "pregrasp"


def test_execute_grasp_with_the_approach_blocked_has_no_trajectory():
    robot, clock = robot_and_clock()
    grasp = floor_grasp()
    # A blob where the palm passes during the approach, below the pre-grasp's palm.
    rng = np.random.default_rng(0)
    blob = grasp.position + [0.0, 0.0, 0.07] + rng.uniform(-0.02, 0.02, size=(400, 3))
    grasper = node("ExecuteGrasp", robot, clock, grasp="{grasp}", cloud="{cloud}")
    seed_blackboard({"grasp": grasp, "cloud": PointCloud(blob)})
    seen = run_grasp_to_the_end(robot, clock, grasper)
    assert grasper.status == F and read_blackboard("code") == ExecuteGraspError.NO_TRAJECTORY
    assert seen == ["stage open", "stage pregrasp"] and read_blackboard("msg").startswith("approach")


def test_execute_grasp_times_out_on_a_gripper_that_never_stops():
    robot, clock = robot_and_clock()
    grasper = node("ExecuteGrasp", robot, clock, grasp="{grasp}")
    seed_blackboard({"grasp": floor_grasp()})
    assert tick(grasper) == R
    clock.advance(CONFIG.motion.gripper_timeout + 0.1)
    assert tick(grasper) == F and read_blackboard("code") == ExecuteGraspError.GRIPPER_TIMEOUT


def test_execute_grasp_times_out_on_an_arm_that_never_arrives():
    robot, clock = robot_and_clock()
    grasper = node("ExecuteGrasp", robot, clock, grasp="{grasp}")
    seed_blackboard({"grasp": floor_grasp()})
    assert tick(grasper) == R
    robot.gripper.done = True
    assert tick(grasper) == R and len(robot.arm.followed) == 1
    clock.advance(robot.arm.followed[0].times[-1] + CONFIG.motion.arm_timeout_margin + 0.1)
    assert tick(grasper) == F and read_blackboard("code") == ExecuteGraspError.ARM_TIMEOUT


# -- DropAt -----------------------------------------------------------------------------------------


def test_drop_at_moves_over_the_point_opens_rises_and_goes_home():
    robot, clock = robot_and_clock()
    robot.gripper.opening = 0.06
    dropper = node("DropAt", robot, clock, pose="{drop}")
    seed_blackboard({"drop": "-0.18;0.1;1.25"})  # over the basket
    seen = run_grasp_to_the_end(robot, clock, dropper)
    assert dropper.status == S, read_blackboard("msg")
    assert seen == ["stage over", "stage open", "stage retreat", "stage home"]
    mount = kinematics.base_to_arm(CONFIG.arm)
    over = mount @ kinematics.forward(robot.arm.followed[0].positions[-1], CONFIG.arm)
    assert over[:3, 3] == pytest.approx([-0.18, 0.1, 1.25 + CONFIG.gripper.palm_offset], abs=1e-6)
    assert over[:3, 2] == pytest.approx([0.0, 0.0, -1.0], abs=1e-6)
    up = mount @ kinematics.forward(robot.arm.followed[1].positions[-1], CONFIG.arm)
    assert up[2, 3] == pytest.approx(over[2, 3] + CONFIG.motion.retreat_height, abs=1e-6)
    assert np.allclose(robot.arm.followed[-1].positions[-1], CONFIG.arm.home)


@pytest.mark.parametrize(
    ("pose", "code"),
    [("1;2", DropAtError.BAD_POSE), ("3;0;1", DropAtError.NO_IK), ("1.2;0;0.01", DropAtError.NO_TRAJECTORY)],
)
def test_drop_at_fails_with_its_code(pose, code):
    robot, clock = robot_and_clock()
    dropper = node("DropAt", robot, clock, pose="{drop}")
    seed_blackboard({"drop": pose})
    assert tick(dropper) == F and read_blackboard("code") == code
    assert robot.arm.followed == []


def test_drop_at_literals_are_checked_when_the_tree_loads():
    from autotrans.behaviours.manipulation import DropAt

    assert DropAt.check({"pose": "1;2"}, 0) and DropAt.check({"pose": "1;2;3"}, 0) == []


def test_drop_at_carries_a_placed_object_over_the_rim_and_lowers_it_before_opening():
    from autotrans.skills.manipulation.drop_point import (
        HeldObject,
        basket_container,
        basket_drop_point,
        place_held_object,
        tool_down_flange,
    )

    robot, clock = robot_and_clock()
    robot.arm.positions = tool_down_joints((1.3, 0.1, 0.55))  # lifted over the floor in front
    robot.gripper.opening = 0.06
    # A 0.2 m object hanging under the hand, as ComputeDropPoint finds it.
    flange = tool_down_flange(np.zeros(3), 0.0, CONFIG.gripper.palm_offset)
    hanging = np.array([[0.0, 0.0, -0.02], [0.05, 0.05, -0.2], [-0.05, -0.05, -0.2]])
    held = HeldObject((hanging - flange[:3, 3]) @ flange[:3, :3], 3, 0.0)
    basket = basket_container(CONFIG.robot)
    spot = basket_drop_point(0, CONFIG.drop_point, CONFIG.robot)
    release = basket.floor + CONFIG.drop_placement.release_height
    placed = place_held_object(spot, held, basket, release, CONFIG.gripper, CONFIG.drop_placement)
    dropper = node("DropAt", robot, clock, pose="{drop}")
    seed_blackboard({"drop": placed})
    assert tick(dropper) == R and dropper.feedback_message == "stage rise"
    # Carried as MoveIt's attached objects are, in both scenes, until the release lets go of it.
    assert all(scene.holding for scene in dropper.scenes(None))
    seen = run_grasp_to_the_end(robot, clock, dropper)
    assert not any(scene.holding for scene in dropper.scenes(None))
    assert dropper.status == S, read_blackboard("msg")
    assert seen == [f"stage {name}" for name in ("rise", "over", "lower", "open", "retreat", "home")]
    mount = kinematics.base_to_arm(CONFIG.arm)
    ends = [mount @ kinematics.forward(t.positions[-1], CONFIG.arm) for t in robot.arm.followed]
    rise, over, lowered = ends[0], ends[1], ends[2]
    carry = placed.flanges[0][2, 3] + placed.lower
    assert rise[2, 3] == pytest.approx(carry, abs=1e-6) and over[2, 3] == pytest.approx(carry, abs=1e-6)
    assert any(np.allclose(lowered, f, atol=1e-6) for f in placed.flanges)  # on one of the release poses
    # The object's lowest point passes over the rim and is set down near the basket's floor.
    assert carry - CONFIG.gripper.palm_offset - 0.2 >= basket.rim + CONFIG.drop_placement.carry_clearance - 1e-6
    assert robot.gripper.commands == ["open"]


def test_drop_at_counts_a_lowering_stopped_short_as_set_down():
    from autotrans.skills.manipulation.drop_point import DropPoint, tool_down_flange

    robot, clock = robot_and_clock()
    robot.arm.positions = tool_down_joints((-0.18, 0.0, 1.45))
    robot.gripper.opening = 0.06
    release = tool_down_flange(np.array([-0.18, 0.0, 1.2]), 0.0, CONFIG.gripper.palm_offset)
    point = DropPoint(
        release[:3, 3] - [0, 0, CONFIG.gripper.palm_offset], False, "test", flanges=release[None], lower=0.1
    )
    dropper = node("DropAt", robot, clock, pose="{drop}")
    seed_blackboard({"drop": point})
    for _ in range(6):  # rise (none needed), over
        if tick(dropper) != R or dropper.feedback_message == "stage lower":
            break
        clock.advance(0.5)
        robot.arm.arrive()
    assert dropper.feedback_message == "stage lower"
    robot.arm.arrive(offset=0.2)  # the held object met the basket's floor: the hand stopped short
    clock.advance(0.5)
    assert tick(dropper) == R and dropper.feedback_message == "stage open"
    assert robot.arm.cancels == 1
