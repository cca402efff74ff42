import xml.etree.ElementTree as ET

import numpy as np
import pybullet as p
from dh_reference import dh_forward

from autotrans.config import Config
from autotrans.config_loading import load
from autotrans.interfaces import Pose2D
from autotrans.robot_geometry import robot_geometry
from autotrans.sim import urdf
from autotrans.sim.simulated_robot import SimRobot
from autotrans.sim.world import World


def test_committed_urdf_matches_the_default_config():
    committed = urdf.urdf_path().read_bytes()
    assert urdf.build_urdf(Config()).encode("utf-8") == committed, "regenerate with: python -m autotrans.sim.urdf"


def test_write_urdf_is_atomic_and_identical(tmp_path):
    target = urdf.write_urdf(Config(), tmp_path / "robot.urdf")
    assert target.read_bytes() == urdf.urdf_path().read_bytes()
    assert [f.name for f in tmp_path.iterdir()] == ["robot.urdf"]


def test_pybullet_flange_matches_standard_dh(config):
    rng = np.random.default_rng(3)
    with World(config, seed=0) as world:
        robot = SimRobot(world, Pose2D(0.0, 0.0, 0.0))
        for _ in range(20):
            q = rng.uniform(-np.pi, np.pi, 6)
            for index, value in zip(robot.arm_joints, q, strict=True):
                p.resetJointState(robot.body_id, index, value, physicsClientId=world.client)
            expected = dh_forward(config, q)
            flange = robot.link_matrix("tool0")
            np.testing.assert_allclose(flange, expected, atol=1e-6)


def test_base_envelope_and_basket(config):
    with World(config, seed=0) as world:
        robot = SimRobot(world, Pose2D(0.0, 0.0, 0.0))
        lower, upper = p.getAABB(robot.body_id, robot.base_link, physicsClientId=world.client)
        size = np.subtract(upper, lower)
        # PyBullet pads AABBs by the collision margin; allow it.
        np.testing.assert_allclose(size, config.robot.base_size, atol=0.03)
        assert abs(lower[2]) < 0.02
        lower, upper = p.getAABB(robot.body_id, robot.link_index("basket"), physicsClientId=world.client)
        inside = np.subtract(upper, lower)[:2] - 2 * config.robot.basket_wall
        np.testing.assert_allclose(inside, config.robot.basket_size[:2], atol=0.03)
        basket = robot.link_matrix("basket")
        np.testing.assert_allclose(basket[:3, 3], [*config.robot.basket_xy, config.robot.base_size[2]], atol=1e-6)


def test_camera_frames_look_at_the_target(config):
    with World(config, seed=0) as world:
        robot = SimRobot(world, Pose2D(1.0, 2.0, 0.5))
        base = robot.base_matrix()
        target = base @ np.array([*config.robot.camera_target, 1.0])
        for name in ("left_camera", "right_camera"):
            frame = robot.link_matrix(name)
            direction = target[:3] - frame[:3, 3]
            direction /= np.linalg.norm(direction)
            np.testing.assert_allclose(frame[:3, 2], direction, atol=1e-6)
            assert frame[2, 1] < 0.0  # image y points down-ish
        hand = robot.link_matrix("hand_camera")
        np.testing.assert_allclose(hand[:3, 2], robot.link_matrix("tool0")[:3, 2], atol=1e-9)


def test_home_pose_is_stowed_over_the_deck_without_self_contact(config):
    with World(config, seed=0) as world:
        robot = SimRobot(world, Pose2D(0.0, 0.0, 0.0))
        world.step_for(1.0)
        flange = robot.link_matrix("tool0")
        length, width, height = config.robot.base_size
        assert abs(flange[0, 3]) < length / 2 and abs(flange[1, 3]) < width / 2
        fingertips = flange[2, 3] - config.gripper.palm_offset - config.gripper.hand_depth
        assert fingertips > height + config.robot.basket_size[2]
        assert world.contacts(robot.body_id, robot.body_id) == []
        np.testing.assert_allclose(robot.arm.joint_state().positions, config.arm.home, atol=1e-3)


def test_a_config_that_changes_the_model_gets_its_own_urdf():
    config = load(overrides=["robot.base_size=[1.2, 1.0, 0.7]", "arm.mount_xyz=[0.4, 0.0, 0.7]"])
    with World(config, seed=0) as world:
        robot = SimRobot(world, Pose2D(0.0, 0.0, 0.0))
        lower, upper = p.getAABB(robot.body_id, robot.base_link, physicsClientId=world.client)
        np.testing.assert_allclose(np.subtract(upper, lower), (1.2, 1.0, 0.7), atol=0.03)
        np.testing.assert_allclose(robot.link_matrix("arm_base")[:3, 3], (0.4, 0.0, 0.7), atol=1e-9)


def test_urdf_joints_are_the_geometry_s():
    config = Config()
    root = ET.fromstring(urdf.build_urdf(config))
    written = {joint.attrib["name"]: joint for joint in root.iter("joint")}
    geometry = robot_geometry(config.robot, config.arm, config.gripper)
    assert set(written) == {joint.name for joint in geometry.joints} | set(urdf.PLANAR_JOINTS)
    for joint in geometry.joints:
        element = written[joint.name]
        assert element.attrib["type"] == joint.kind
        assert (element.find("parent").attrib["link"], element.find("child").attrib["link"]) == (
            joint.parent,
            joint.child,
        )
        origin = element.find("origin").attrib
        np.testing.assert_allclose([float(v) for v in origin["xyz"].split()], joint.xyz, atol=1e-9)
        np.testing.assert_allclose([float(v) for v in origin["rpy"].split()], joint.rpy, atol=1e-9)
        if joint.kind != "fixed":
            np.testing.assert_allclose([float(v) for v in element.find("axis").attrib["xyz"].split()], joint.axis)
