"""RegisterCloud with fake cameras on a mocked blackboard: merged views, the picking area, failures."""

from __future__ import annotations

import numpy as np
import pytest
from robot_fakes import FakeCamera, FakeRobot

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
