"""CheckHandState and ComputeDropPoint on a mocked blackboard with fake robot ports."""

from __future__ import annotations

import math

import numpy as np
import pytest
from py_trees.common import Status
from robot_fakes import FakeCamera, FakeRobot

from autotrans.behaviours.hand import CheckHandStateError, ComputeDropPointError
from autotrans.config import Config
from autotrans.engine.loader import load
from autotrans.errors import InputError
from autotrans.interfaces import PointCloud
from autotrans.skills.manipulation.hand_state import flange_pose, forward_wrist_position
from autotrans.skills.perception.synthetic import Box, render
from autotrans.testing import F, FakeClock, R, S, make_node, read_blackboard, seed_blackboard, tick

CONFIG = Config()
# Lifted after a floor grasp: the flange 1.2 m up, 1.65 m in front of the base centre, tool pointing down.
LIFTED = np.array([0.0, -1.0, 1.3, -1.87, -1.5708, 0.4])
THRESHOLD = round(100_000 * CONFIG.camera.width * CONFIG.camera.height / (1280 * 720))  # 6 250


def robot_seeing(count: int, opening: float) -> FakeRobot:
    """A robot whose hand-eye camera returns ``count`` points 0.8 m under the gripper (base frame)."""
    robot = FakeRobot()
    robot.gripper.opening = opening
    robot.arm.positions = LIFTED.copy()

    def under_gripper() -> np.ndarray:
        flange = flange_pose(robot.arm.positions, CONFIG.arm)
        side = math.ceil(math.sqrt(count))
        grid = np.stack(np.meshgrid(np.linspace(-0.3, 0.3, side), np.linspace(-0.2, 0.2, side)), -1).reshape(-1, 2)
        local = np.column_stack([grid[:count], np.full(count, 0.8)])
        return local @ flange[:3, :3].T + flange[:3, 3]

    robot.cameras = {"hand": FakeCamera("hand", make=under_gripper)}
    return robot


def checker(robot: FakeRobot, **ports: str):
    return make_node(
        "CheckHandState",
        ports={"held": "{held}", "error_code": "{code}", **ports},
        resources={"robot": robot, "config": CONFIG, "clock": FakeClock()},
    )


def run(node, ticks: int = 10):
    status = R
    for _ in range(ticks):
        status = tick(node)
        if status != R:
            break
    return status


def test_partly_open_means_held_without_moving_the_wrist():
    robot = robot_seeing(10_000, opening=0.03)
    node = checker(robot)
    assert tick(node) == S and read_blackboard("held") is True
    assert not robot.arm.followed and robot.cameras["hand"].captures == 0
    assert "partly open (30.0 mm)" in node.feedback_message


def test_closed_and_seeing_the_ground_means_not_held_after_a_wrist_turn():
    robot = robot_seeing(THRESHOLD + 500, opening=0.0)
    node = checker(robot)
    assert tick(node) == R  # the wrist is turning
    [trajectory] = robot.arm.followed
    start, end = LIFTED, trajectory.positions[-1]
    np.testing.assert_allclose(end[:5], start[:5])  # only wrist 3 moves
    assert end[5] == pytest.approx(forward_wrist_position(start, CONFIG.arm, CONFIG.robot.hand_camera_offset))
    # Its duration keeps the wrist at half its speed limit.
    assert trajectory.times[-1] == pytest.approx(abs(end[5] - start[5]) / (CONFIG.arm.max_velocity[5] * 0.5))
    assert run(node) == F
    assert read_blackboard("held") is False and read_blackboard("code") == CheckHandStateError.NOT_HELD == 1003
    assert f"{THRESHOLD + 500} points under the gripper >= {THRESHOLD}" in node.feedback_message
    assert robot.cameras["hand"].captures == 1


def test_closed_with_the_view_occluded_means_held():
    robot = robot_seeing(THRESHOLD - 1, opening=0.002)  # a bag's knot: the fingers nearly meet
    node = checker(robot)
    assert run(node) == S and read_blackboard("held") is True and read_blackboard("code") == 0
    assert "view is occluded" in node.summary()


def test_the_turn_puts_the_hand_camera_forward_of_the_gripper():
    for q6 in (-3.0, 0.4, 2.5):
        q = LIFTED.copy()
        q[5] = q6
        q[5] = forward_wrist_position(q, CONFIG.arm, CONFIG.robot.hand_camera_offset)
        flange = flange_pose(q, CONFIG.arm)
        camera = flange[:3, :3] @ np.array(CONFIG.robot.hand_camera_offset[:2] + (0.0,))
        # The camera's offset from the tool axis points forward (+x of the base), the tool axis down.
        assert camera[0] == pytest.approx(np.hypot(camera[0], camera[1]), abs=1e-9) and camera[0] > 0.06
        assert abs(q[5] - q6) <= math.pi + 1e-9


def test_an_unknown_camera_and_halting_while_turning():
    robot = robot_seeing(100, opening=0.0)
    node = checker(robot, camera="wrist")
    assert tick(node) == F and read_blackboard("code") == CheckHandStateError.UNKNOWN_CAMERA
    robot = robot_seeing(100, opening=0.0)
    node = checker(robot)
    assert tick(node) == R
    node.stop(Status.INVALID)  # halted by its parent while the wrist turns: the arm stops
    assert robot.arm.cancelled == 1


def dropper(**ports: str):
    return make_node(
        "ComputeDropPoint",
        ports={"pose": "{drop_pose}", "error_code": "{code}", **ports},
        resources={"config": CONFIG},
    )


def test_compute_drop_point_over_the_basket_moves_on_each_time():
    node = dropper(target="basket")
    spots = []
    for _ in range(3):
        assert tick(node) == S
        spots.append(read_blackboard("drop_pose").position)
    assert len({tuple(np.round(s, 6)) for s in spots}) == 3
    assert all(s[2] > CONFIG.robot.base_size[2] + CONFIG.robot.basket_size[2] for s in spots)
    indexed = dropper(target="basket", index="{n}")
    seed_blackboard({"n": 1})
    assert tick(indexed) == S
    np.testing.assert_allclose(read_blackboard("drop_pose").position, spots[1])


def test_compute_drop_point_over_the_bin_and_its_failures():
    bin_box = [Box((1.05, -0.3, 0.0), (1.65, 0.3, 0.9))]
    views = [
        render(pos, CONFIG.robot.camera_target, bin_box, 320, 180, fov_deg=65.0)
        for pos in (CONFIG.robot.left_camera_position, CONFIG.robot.right_camera_position)
    ]
    seed_blackboard({"cloud": PointCloud(np.vstack([v.points for v in views]), "base")})
    node = dropper(target="bin", cloud="{cloud}")
    assert tick(node) == S
    pose = read_blackboard("drop_pose")
    assert not pose.default and 1.05 < pose.position[0] < 1.65 and abs(pose.position[1]) < 0.3
    assert "drop over the bin at" in node.summary()
    seed_blackboard({"cloud": PointCloud(np.zeros((0, 3)), "base")})
    assert tick(node) == S and read_blackboard("drop_pose").default
    no_cloud = dropper(target="bin")
    assert tick(no_cloud) == F and read_blackboard("code") == ComputeDropPointError.NO_CLOUD
    seed_blackboard({"where": "table"})
    bad = dropper(target="{where}")
    assert tick(bad) == F and read_blackboard("code") == ComputeDropPointError.BAD_TARGET


def test_bad_literals_are_refused_at_load():
    text = (
        '<root BTCPP_format="4"><BehaviorTree ID="T">'
        '<ComputeDropPoint target="table" index="-2" pose="{p}"/></BehaviorTree></root>'
    )
    with pytest.raises(InputError) as caught:
        load("t.xml", text=text)
    message = str(caught.value)
    assert "target='table' must be one of basket, bin" in message and "index=-2" in message


def test_closed_low_over_the_floor_the_hand_rises_until_the_floor_lies_beyond_min_range():
    from autotrans.skills.manipulation import kinematics
    from autotrans.skills.manipulation.collision import CollisionScene
    from autotrans.skills.manipulation.hand_state import camera_rise

    robot = robot_seeing(THRESHOLD + 500, opening=0.0)
    # Tool down 0.35 m over the floor: the camera beside the hand sees the floor nearer than its 0.45 m Min-Z.
    flange = np.eye(4)
    flange[:3, :3] = np.diag([1.0, -1.0, -1.0])
    flange[:3, 3] = (1.3, 0.0, 0.35)
    mount = kinematics.base_to_arm(CONFIG.arm)
    scene = CollisionScene.from_config(CONFIG)
    solutions = kinematics.inverse(np.linalg.inv(mount) @ flange, CONFIG.arm, q_ref=LIFTED)
    robot.arm.positions = next(q for q in solutions if not scene.in_collision(q, 0.0))
    node = checker(robot)
    assert tick(node) == R
    [trajectory] = robot.arm.followed
    end = flange_pose(trajectory.positions[-1], CONFIG.arm)
    offset = CONFIG.robot.hand_camera_offset
    camera = end @ np.array([*offset, 1.0])
    assert camera[2] == pytest.approx(0.45 + CONFIG.hand_view.beyond_min_range, abs=1e-6)
    assert camera_rise(end, offset, 0.0, 0.45, CONFIG.hand_view.beyond_min_range) == pytest.approx(0.0, abs=1e-9)
    assert camera[0] - end[0, 3] > 0.06  # the camera turned to the forward side of the gripper
    assert run(node) == F and read_blackboard("code") == CheckHandStateError.NOT_HELD
    assert "looked" in node.feedback_message and "higher" in node.feedback_message


def test_compute_drop_point_fits_the_held_object_from_the_grasp_and_its_cloud():
    from autotrans.interfaces import Grasp
    from autotrans.skills.manipulation.drop_point import basket_container

    box = Box((1.20, -0.21, 0.0), (1.62, 0.09, 0.30))  # a bag-sized object on the floor
    views = [
        render(pos, CONFIG.robot.camera_target, [box], 320, 180, fov_deg=65.0)
        for pos in (CONFIG.robot.left_camera_position, CONFIG.robot.right_camera_position)
    ]
    rotation = np.column_stack([[0.0, 0.0, -1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]])
    grasp = Grasp(np.array([1.41, -0.06, 0.30 + 0.5 * CONFIG.gripper.hand_depth - 0.01]), rotation, 0.04)
    seed_blackboard({"cloud": PointCloud(np.vstack([v.points for v in views]), "base"), "grasp": grasp})
    node = make_node(
        "ComputeDropPoint",
        ports={"pose": "{drop_pose}", "error_code": "{code}", "target": "basket", "grasp": "{grasp}"},
        resources={"config": CONFIG},
    )
    node_with_cloud = make_node(
        "ComputeDropPoint",
        ports={"pose": "{drop_pose}", "target": "basket", "grasp": "{grasp}", "grasped_in": "{cloud}"},
        resources={"config": CONFIG},
    )
    assert tick(node) == S and read_blackboard("drop_pose").flanges is None  # no cloud: the plain spot
    plain = read_blackboard("drop_pose")
    assert tick(node_with_cloud) == S
    placed = read_blackboard("drop_pose")
    basket = basket_container(CONFIG.robot)
    assert placed.flanges is not None and placed.lower > 0.0
    assert "object held" in placed.reason and "fits at" in placed.reason
    assert np.linalg.norm(placed.position[:2] - basket.centre) < np.linalg.norm(plain.position[:2] - basket.centre)
    bad = make_node(
        "ComputeDropPoint",
        ports={"pose": "{drop_pose}", "error_code": "{code}", "target": "basket", "source": "{src}"},
        resources={"config": CONFIG},
    )
    seed_blackboard({"src": "table"})
    assert tick(bad) == F and read_blackboard("code") == ComputeDropPointError.INVALID_INPUT


def test_compute_drop_point_hangs_a_long_thin_object_upright_over_the_bin_and_lays_a_short_or_thick_one():
    from autotrans.interfaces import Grasp

    bin_box = [Box((1.05, -0.3, 0.0), (1.65, 0.3, 0.9))]
    rotation = np.column_stack([[0.0, 0.0, -1.0], [1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])  # closing across a handle

    def views(shapes):
        rendered = [
            render(pos, CONFIG.robot.camera_target, shapes, 320, 180, fov_deg=65.0)
            for pos in (CONFIG.robot.left_camera_position, CONFIG.robot.right_camera_position)
        ]
        return PointCloud(np.vstack([v.points for v in rendered]), "base")

    reasons = {}
    # A tool's handle (long, thin), a short one, and a full bag (as long, but thick): only the first hangs upright.
    for length, width, height in ((0.7, 0.04, 0.04), (0.2, 0.04, 0.04), (0.55, 0.45, 0.22)):
        handle = Box((1.0, -length / 2.0, 0.0), (1.0 + width, length / 2.0, height))  # on the floor, along y
        top = height + 0.5 * CONFIG.gripper.hand_depth - 0.01
        grasp = Grasp(np.array([1.0 + width / 2.0, 0.0, top]), rotation, 0.04)
        seed_blackboard({"before": views([handle]), "after": views(bin_box), "grasp": grasp})
        node = make_node(
            "ComputeDropPoint",
            ports={
                "pose": "{drop_pose}",
                "target": "bin",
                "cloud": "{after}",
                "grasp": "{grasp}",
                "grasped_in": "{before}",
                "source": "floor",
            },
            resources={"config": CONFIG},
        )
        assert tick(node) == S
        pose = read_blackboard("drop_pose")
        assert pose.flanges is not None
        reasons[length] = pose.reason
        # Upright: the hand's approach horizontal at the release; laid: tool down.
        assert pose.upright == (length >= CONFIG.drop_release.upright_min_length and height < 0.1)
        assert abs(pose.flanges[0][2, 2]) < 0.1 if pose.upright else pose.flanges[0][2, 2] == pytest.approx(-1.0)
    assert "upright" in reasons[0.7] and "fits at" in reasons[0.2] and "upright" not in reasons[0.55]
