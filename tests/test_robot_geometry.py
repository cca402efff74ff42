"""The robot's geometry: frames, shapes and joints, independent of the simulator and of FCL."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from autotrans.config import Config
from autotrans.robot_geometry import (
    ARM_JOINTS,
    Joint,
    Shape,
    look_at_rpy,
    matrix_rpy,
    pose_matrix,
    robot_geometry,
    rpy_matrix,
)

CONFIG = Config()
GEOMETRY = robot_geometry(CONFIG.robot, CONFIG.arm, CONFIG.gripper)


def test_rpy_round_trips_and_is_urdf_s_fixed_axis_order():
    rng = np.random.default_rng(0)
    for rpy in rng.uniform([-math.pi, -1.5, -math.pi], [math.pi, 1.5, math.pi], (50, 3)):
        np.testing.assert_allclose(matrix_rpy(rpy_matrix(rpy)), rpy, atol=1e-12)
    # roll about x first, then pitch about the fixed y, then yaw about the fixed z
    quarter = rpy_matrix((math.pi / 2, 0.0, math.pi / 2))
    np.testing.assert_allclose(quarter @ [0.0, 1.0, 0.0], [0.0, 0.0, 1.0], atol=1e-12)
    np.testing.assert_allclose(quarter @ [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], atol=1e-12)


def test_camera_frames_look_at_their_target():
    position, target = (0.72, 0.52, 0.95), (1.35, 0.0, 0.0)
    frame = rpy_matrix(look_at_rpy(position, target))
    direction = np.subtract(target, position) / np.linalg.norm(np.subtract(target, position))
    np.testing.assert_allclose(frame[:, 2], direction, atol=1e-12)
    assert frame[2, 1] < 0.0  # image y points down


def test_fixed_poses_follow_fixed_joints_only():
    mount = GEOMETRY.fixed_pose("arm_base")
    np.testing.assert_allclose(mount[:3, 3], CONFIG.arm.mount_xyz)
    np.testing.assert_allclose(mount[:3, :3], rpy_matrix((0.0, 0.0, CONFIG.arm.mount_yaw)))
    np.testing.assert_allclose(GEOMETRY.fixed_pose("base"), np.eye(4))
    with pytest.raises(ValueError, match="moves with joint 'shoulder_pan_joint'"):
        GEOMETRY.fixed_pose("shoulder")
    with pytest.raises(KeyError):
        GEOMETRY.link("nope")


def test_joint_motion():
    turn = Joint("j", "revolute", "a", "b", axis=(0.0, 0.0, 1.0)).motion(math.pi / 2)
    np.testing.assert_allclose(turn[:3, :3] @ [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], atol=1e-12)
    slide = Joint("j", "prismatic", "a", "b", axis=(0.0, 1.0, 0.0)).motion(0.03)
    np.testing.assert_allclose(slide[:3, 3], [0.0, 0.03, 0.0])
    np.testing.assert_allclose(Joint("j", "fixed", "a", "b").motion(1.0), np.eye(4))


def test_arm_joints_are_the_standard_dh_chain():
    arm = CONFIG.arm
    expected = [(0.0, 0.0, 0.0), (0.0, 0.0, arm.d1), (arm.a2, 0.0, 0.0), (arm.a3, 0.0, 0.0), (0.0, 0.0, arm.d4)]
    expected.append((0.0, 0.0, arm.d5))
    for name, xyz in zip(ARM_JOINTS, expected, strict=True):
        joint = GEOMETRY.joint(name)
        assert joint.kind == "revolute" and joint.axis == (0.0, 0.0, 1.0)
        np.testing.assert_allclose(joint.xyz, xyz)
    np.testing.assert_allclose(GEOMETRY.joint("tool0_joint").xyz, (0.0, 0.0, arm.d6))


def test_hand_and_basket_come_from_one_key_each():
    gripper, robot = CONFIG.gripper, CONFIG.robot
    [palm] = GEOMETRY.link("palm").collision_shapes
    assert palm.size == (gripper.palm_thickness, gripper.outer_diameter, gripper.palm_offset)
    pad, back = GEOMETRY.link("left_finger").collision_shapes
    assert pad.size[1] + back.size[1] == pytest.approx(gripper.finger_width)
    assert pad.size[0] == back.size[0] == gripper.hand_height
    assert back.size[2] == gripper.hand_depth
    walls = GEOMETRY.link("basket").collision_shapes
    assert sorted(min(wall.size[:2]) for wall in walls) == [robot.basket_wall] * 4
    # The walls enclose the basket's inside exactly.
    inner_x = min(abs(wall.xyz[0]) - wall.size[0] / 2 for wall in walls if wall.xyz[0] != 0.0)
    inner_y = min(abs(wall.xyz[1]) - wall.size[1] / 2 for wall in walls if wall.xyz[1] != 0.0)
    assert (2 * inner_x, 2 * inner_y) == pytest.approx(robot.basket_size[:2])


def test_bad_shapes_are_refused():
    with pytest.raises(ValueError, match="sphere"):
        Shape("sphere", (0.1,))
    with pytest.raises(ValueError, match="a box has 3 sizes"):
        Shape("box", (0.1, 0.2))
    np.testing.assert_allclose(
        Shape("box", (1.0, 1.0, 1.0), (1.0, 2.0, 3.0)).matrix(), pose_matrix((1, 2, 3), (0, 0, 0))
    )


def test_a_pad_as_thick_as_the_finger_is_refused():
    thick = dataclasses.replace(CONFIG.gripper, pad_size=(0.02, 0.01, 0.0375))
    with pytest.raises(ValueError, match="finger_width"):
        robot_geometry(CONFIG.robot, CONFIG.arm, thick)
