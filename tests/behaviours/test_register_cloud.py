"""RegisterCloud with fake cameras on a mocked blackboard: merged views, the picking area, failures."""

from __future__ import annotations

import numpy as np
import pytest
from robot_fakes import FakeArm, FakeCamera, FakeGripper, FakeRobot

from autotrans.config import Config
from autotrans.engine.loader import load
from autotrans.errors import InputError
from autotrans.testing import F, S, make_node, read_blackboard, tick

CONFIG = Config()


def robot_with(left_points, right_points) -> FakeRobot:
    return FakeRobot(
        {
            "left": FakeCamera("left", np.asarray(left_points, float), (0.72, 0.52, 0.95)),
            "right": FakeCamera("right", np.asarray(right_points, float), (0.72, -0.52, 0.95)),
            "hand": FakeCamera("hand", np.zeros((0, 3)), (0.0, 0.0, 1.3)),
        }
    )


def test_merges_both_views_on_the_picking_area_keeping_each_viewpoint():
    robot = robot_with(
        [[1.2, 0.1, 0.0], [0.3, 0.0, 0.9]],  # the second lies on the robot's own deck
        [[1.5, -0.2, 0.05], [5.0, 0.0, 0.0]],
    )  # the second is far beyond the area
    node = make_node("RegisterCloud", ports={"cloud": "{cloud}"}, resources={"robot": robot, "config": CONFIG})
    assert tick(node) == S
    cloud = read_blackboard("cloud")
    np.testing.assert_allclose(cloud.points, [[1.2, 0.1, 0.0], [1.5, -0.2, 0.05]])
    np.testing.assert_allclose(cloud.viewpoints[cloud.view_index], [[0.72, 0.52, 0.95], [0.72, -0.52, 0.95]])
    assert robot.cameras["left"].captures == 1 and robot.cameras["hand"].captures == 0
    assert node.feedback_message.startswith("2 points from left, right (0 of the robot's own removed)")


def test_fails_when_nothing_is_in_the_area_or_a_camera_is_missing():
    robot = robot_with([[5.0, 0.0, 0.0]], [[0.0, 0.0, 0.9]])
    node = make_node("RegisterCloud", ports={"cloud": "{cloud}"}, resources={"robot": robot, "config": CONFIG})
    assert tick(node) == F and "no point of the picking area" in node.feedback_message
    node = make_node(
        "RegisterCloud", ports={"cameras": "left;top", "cloud": "{cloud}"}, resources={"robot": robot, "config": CONFIG}
    )
    assert tick(node) == F and "camera(s) top not on the robot" in node.feedback_message


def test_an_empty_camera_list_is_refused_at_load():
    text = (
        '<root BTCPP_format="4"><BehaviorTree ID="T"><RegisterCloud cameras=" ; " cloud="{c}"/></BehaviorTree></root>'
    )
    with pytest.raises(InputError, match="cameras must name at least one camera"):
        load("t.xml", text=text)


def test_removes_the_robot_s_own_points_at_the_arm_s_joint_state():
    q = np.array([0.0, -0.6, 1.2, -2.1, -1.5708, 0.3])  # reaching out over the floor in front
    from autotrans.skills.manipulation.hand_state import flange_pose

    flange = flange_pose(q, CONFIG.arm)
    on_palm = flange[:3, 3] + flange[:3, 2] * 0.05  # inside the palm block on the tool axis
    floor = [[1.4, 0.2, 0.0], [1.5, -0.3, 0.01]]
    robot = robot_with([on_palm, floor[0]], [floor[1]])
    robot.arm.positions = q
    node = make_node("RegisterCloud", ports={"cloud": "{cloud}"}, resources={"robot": robot, "config": CONFIG})
    assert tick(node) == S
    np.testing.assert_allclose(read_blackboard("cloud").points, floor)
    assert "(1 of the robot's own removed)" in node.feedback_message
    # Only the robot in view: no cloud.
    robot = robot_with([on_palm], [])
    robot.arm.positions = q
    node = make_node("RegisterCloud", ports={"cloud": "{cloud}"}, resources={"robot": robot, "config": CONFIG})
    assert tick(node) == F and "but the robot's own 1" in node.feedback_message


# -- hand_eye: the arm moves to three view poses, the hand camera is stitched -----------------------------


def hand_eye_robot(points_for_view):
    """A fake robot whose hand camera returns ``points_for_view(joints)`` at the arm's joints when captured."""
    from types import SimpleNamespace

    from autotrans.testing import FakeClock

    arm = FakeArm(steps=2)
    hand = FakeCamera("hand", viewpoint=(0.0, 0.0, 1.5), make=lambda: points_for_view(arm.positions))
    clock = FakeClock()
    robot = SimpleNamespace(clock=clock, arm=arm, gripper=FakeGripper(), cameras={"hand": hand})
    return robot, clock


def run_until_done(node, clock, limit: int = 100):
    from autotrans.testing import R

    status = tick(node)
    for _ in range(limit):
        if status != R:
            break
        clock.advance(0.1)
        status = tick(node)
    return status


BASKET_BOTTOM = CONFIG.robot.base_size[2]


def test_hand_eye_moves_to_three_view_poses_and_stitches_their_views_over_the_basket():
    views = iter(range(3))

    def apple_seen(_joints):
        index = next(views)
        # Each view sees a different part of the apple in the basket, and one point outside the basket.
        return np.array([[-0.18 + 0.01 * index, 0.0, BASKET_BOTTOM + 0.04], [1.5, 0.0, 0.0]])

    robot, clock = hand_eye_robot(apple_seen)
    node = make_node(
        "RegisterCloud",
        ports={"source": "hand_eye", "over": "basket", "cloud": "{cloud}", "registration": "{reg}", "stages": "{st}"},
        resources={"robot": robot, "config": CONFIG, "clock": clock},
    )
    assert run_until_done(node, clock) == S, node.feedback_message
    cloud = read_blackboard("cloud")
    np.testing.assert_allclose(cloud.points[:, 0], [-0.18, -0.17, -0.16])  # the basket's points of all three views
    assert len(robot.arm.followed) == 3 and robot.cameras["hand"].captures == 3
    # Each view was captured where the arm stopped: a tool-down hand pose at its configured position.
    from autotrans.skills.manipulation.hand_state import flange_pose

    reached = flange_pose(robot.arm.followed[0].positions[-1], CONFIG.arm)
    view = np.asarray(CONFIG.registration.hand_eye_views_basket[:3])
    np.testing.assert_allclose(reached[:3, 3] + CONFIG.gripper.palm_offset * reached[:3, 2], view, atol=1e-6)
    np.testing.assert_allclose(reached[:3, 2], [0.0, 0.0, -1.0], atol=1e-6)
    registration = read_blackboard("reg")
    assert registration["views"] == 3 and registration["sim_s"] > 0.0 and registration["wall_s"] > 0.0
    assert [s["name"] for s in read_blackboard("st")] == [
        "view 1",
        "capture 1",
        "view 2",
        "capture 2",
        "view 3",
        "capture 3",
        "stitch",
    ]
    assert "3 views of hand over the basket" in node.feedback_message


def test_hand_eye_fails_with_no_points_over_an_empty_view_and_refuses_bad_literals():
    robot, clock = hand_eye_robot(lambda _joints: np.zeros((0, 3)))
    node = make_node(
        "RegisterCloud",
        ports={"source": "hand_eye", "cloud": "{cloud}", "error_code": "{code}"},
        resources={"robot": robot, "config": CONFIG, "clock": clock},
    )
    assert run_until_done(node, clock) == F
    assert read_blackboard("code") == 103 and "no point of the basket area in 3 views" in node.feedback_message
    text = (
        '<root BTCPP_format="4"><BehaviorTree ID="T"><RegisterCloud source="top" over="table" cloud="{c}"/>'
        "</BehaviorTree></root>"
    )
    with pytest.raises(InputError) as caught:
        load("t.xml", text=text)
    assert any("source='top' must be one of fixed, hand_eye" in p for p in caught.value.problems)
    assert any("over='table' must be one of basket, floor" in p for p in caught.value.problems)


def test_auto_uses_the_hand_eye_camera_over_the_basket_and_the_fixed_cameras_over_the_floor():
    robot, clock = hand_eye_robot(lambda _joints: np.array([[-0.18, 0.0, BASKET_BOTTOM + 0.04]]))
    basket = make_node(
        "RegisterCloud",
        ports={"source": "auto", "over": "basket", "cloud": "{cloud}"},
        resources={"robot": robot, "config": CONFIG, "clock": clock},
    )
    assert run_until_done(basket, clock) == S, basket.feedback_message
    assert robot.cameras["hand"].captures == 3 and len(robot.arm.followed) == 3
    floor = robot_with([[1.2, 0.1, 0.0]], [[1.5, -0.2, 0.05]])
    node = make_node(
        "RegisterCloud",
        ports={"source": "auto", "over": "floor", "cloud": "{cloud}"},
        resources={"robot": floor, "config": CONFIG},
    )
    assert tick(node) == S  # within the tick: the fixed cameras
    assert floor.cameras["left"].captures == 1 and floor.cameras["hand"].captures == 0
