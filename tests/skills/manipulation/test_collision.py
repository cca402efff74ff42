import dataclasses

import fcl
import numpy as np
import pytest

from autotrans.config import Config
from autotrans.robot_geometry import ARM_LINKS, robot_geometry
from autotrans.skills.manipulation import kinematics as kin
from autotrans.skills.manipulation.collision import CollisionScene, octree_from_points, octree_stream

CONFIG = Config()
# Arm reaching forward and down over the floor in front of the robot; touches nothing.
# The forearm tube lies beside the DH line, along the joint axes (ur_description's offsets).
FOREARM_LATERAL = CONFIG.arm.shoulder_offset - CONFIG.arm.elbow_offset
# Reaching forward, tool straight down, free of self-collision with the UR10's lateral tube offsets.
REACH = np.array([0.0, -0.5, 1.7, -2.75, -1.57, 0.0])


def frames(q: np.ndarray) -> np.ndarray:
    return kin.base_to_arm(CONFIG.arm) @ kin.link_frames(q, CONFIG.arm)


def blob(center: np.ndarray, rng: np.random.Generator, spread: float = 0.002, n: int = 30) -> np.ndarray:
    return center + rng.uniform(-spread, spread, (n, 3))


def test_free_poses_are_free():
    scene = CollisionScene.from_config(CONFIG)
    for q in (REACH, np.array(CONFIG.arm.home), np.zeros(6)):
        assert scene.colliding_pairs(q, CONFIG.gripper.max_width) == []
        assert not scene.in_collision(q, 0.0)


def test_box_where_the_forearm_passes():
    scene = CollisionScene.from_config(CONFIG)
    f = frames(REACH)
    middle = (f[2, :3, 3] + f[3, :3, 3]) / 2.0 + FOREARM_LATERAL * f[3, :3, 2]
    scene.set_bin((middle, (0.05, 0.05, 0.05)))
    assert scene.in_collision(REACH, 0.05)
    assert ("forearm", "bin") in scene.colliding_pairs(REACH, 0.05)
    scene.set_bin((middle + np.array([0.0, 0.5, 0.0]), (0.05, 0.05, 0.05)))
    assert not scene.in_collision(REACH, 0.05)
    scene.set_bin(None)
    assert not scene.in_collision(REACH, 0.05)


def test_folded_arm_hits_itself_and_the_base():
    scene = CollisionScene.from_config(CONFIG)
    folded = np.array([0.0, -np.pi / 2, 3.0, 0.0, 0.0, 0.0])  # forearm folded back onto the shoulder
    pairs = scene.colliding_pairs(folded, 0.085)
    assert ("shoulder", "forearm") in pairs
    assert scene.in_collision(folded, 0.085)
    into_deck = np.array([0.0, 0.6, 0.0, 0.0, 0.0, 0.0])  # upper arm pointing down through the deck edge
    assert ("upper_arm", "base") in scene.colliding_pairs(into_deck, 0.085)
    backwards = np.array([np.pi, 0.0, 0.0, 0.0, 0.0, 0.0])  # reaching back through the basket
    assert ("upper_arm", "basket") in scene.colliding_pairs(backwards, 0.085)


def test_floor_below_the_wrist():
    wrist_z = frames(REACH)[5, 2, 3]
    high = dataclasses.replace(CONFIG.feasibility, floor_height=float(wrist_z + 0.02))
    scene = CollisionScene(CONFIG.arm, CONFIG.gripper, CONFIG.robot, high)
    pairs = scene.colliding_pairs(REACH, 0.05)
    assert ("wrist_2", "floor") in pairs or ("wrist_3", "floor") in pairs
    low = dataclasses.replace(CONFIG.feasibility, floor_height=float(wrist_z - 0.3))
    assert not CollisionScene(CONFIG.arm, CONFIG.gripper, CONFIG.robot, low).in_collision(REACH, 0.05)


def test_cloud_against_palm_but_not_between_or_at_the_fingers():
    rng = np.random.default_rng(0)
    flange = frames(REACH)[6]
    g = CONFIG.gripper
    opening = 0.05

    def at(x: float, y: float, z: float) -> np.ndarray:
        return (flange @ np.array([x, y, z, 1.0]))[:3]

    inside_palm = blob(at(0.0, 0.0, g.palm_offset / 2.0), rng)
    scene = CollisionScene.from_config(CONFIG, cloud=inside_palm)
    assert ("palm", "cloud") in scene.colliding_pairs(REACH, opening)
    just_in_front = blob(at(0.0, 0.0, g.palm_offset - 0.015), rng)
    scene.set_cloud(just_in_front)
    assert scene.in_collision(REACH, opening)

    between_fingers = blob(at(0.0, 0.0, g.palm_offset + 0.03), rng, spread=0.015, n=300)
    at_hand_base = blob(at(0.0, 0.0, g.palm_offset + 0.001), rng, spread=0.001)
    on_a_finger = blob(at(0.0, opening / 2 + g.finger_width / 2, g.palm_offset + 0.03), rng)
    scene.set_cloud(np.concatenate([between_fingers, at_hand_base, on_a_finger]))
    assert not scene.in_collision(REACH, opening)
    scene.set_cloud(None)
    assert not scene.in_collision(REACH, opening)


def test_fingers_follow_the_opening():
    scene = CollisionScene.from_config(CONFIG)
    flange = frames(REACH)[6]
    g = CONFIG.gripper
    wall_y = 0.03 + g.finger_width  # a thin box beside the closing region, touched by a finger opened to 6 cm
    center = (flange @ np.array([0.0, wall_y, g.palm_offset + 0.03, 1.0]))[:3]
    scene.set_bin((center, (0.005, 0.005, 0.005)))
    assert ("left_finger", "bin") in scene.colliding_pairs(REACH, 0.06)
    assert not scene.in_collision(REACH, 0.02)


def test_gripper_check_matches_the_full_check_for_the_gripper():
    rng = np.random.default_rng(1)
    flange = frames(REACH)[6]
    cloud = blob((flange @ np.array([0.0, 0.0, 0.05, 1.0]))[:3], rng)
    scene = CollisionScene.from_config(CONFIG, cloud=cloud)
    assert scene.gripper_in_collision(flange, 0.05)
    assert not scene.arm_in_collision(REACH, 0.05)  # only the palm touches the cloud
    scene.set_cloud(cloud + np.array([0.0, 0.0, 1.0]))
    assert not scene.gripper_in_collision(flange, 0.05)


def test_octree_matches_the_points():
    rng = np.random.default_rng(2)
    points = np.column_stack([rng.uniform(-0.3, 0.3, 5000), rng.uniform(-0.3, 0.3, 5000), rng.uniform(0, 0.05, 5000)])
    resolution = 0.01
    tree = fcl.CollisionObject(octree_from_points(points, resolution), fcl.Transform())
    slack = resolution * np.sqrt(3)
    for _ in range(100):
        center = rng.uniform([-0.4, -0.4, -0.05], [0.4, 0.4, 0.1])
        half = rng.uniform(0.005, 0.04, 3)
        box = fcl.CollisionObject(fcl.Box(*(2 * half)), fcl.Transform(center))
        hit = fcl.collide(box, tree, fcl.CollisionRequest()) > 0
        local = np.abs(points - center)
        surely_in = (local <= np.maximum(half - slack, 0)).all(axis=1).any()
        maybe_in = (local <= half + slack).all(axis=1).any()
        assert surely_in <= hit <= maybe_in


def test_octree_stream_layout():
    # One voxel: 16 inner nodes down the tree, the last with one occupied leaf.
    stream = octree_stream(np.array([[0.001, 0.001, 0.001]]), 0.01)
    assert len(stream) == 32
    with pytest.raises(ValueError):
        octree_stream(np.zeros((0, 3)), 0.01)
    with pytest.raises(ValueError):
        octree_stream(np.array([[1e6, 0.0, 0.0]]), 0.01)


def test_far_and_broken_cloud_points_are_left_out():
    rng = np.random.default_rng(3)
    flange = frames(REACH)[6]
    inside_palm = blob((flange @ np.array([0.0, 0.0, 0.05, 1.0]))[:3], rng)
    far = np.array([[1e6, 0.0, 0.0], [np.nan, 0.0, 0.0], [0.0, 5.0, 0.0]])
    scene = CollisionScene.from_config(CONFIG, cloud=far)
    assert not scene.in_collision(REACH, 0.05)
    scene.set_cloud(np.concatenate([far, inside_palm]))
    assert scene.in_collision(REACH, 0.05)


def test_link_poses_follow_the_chain_and_the_opening():
    scene = CollisionScene.from_config(CONFIG)
    f = frames(REACH)
    poses = scene.link_poses(REACH, 0.04)
    assert set(poses) == {"base", "basket", "arm_base", *ARM_LINKS, "palm", "left_finger", "right_finger"}
    # Arm link i has DH frame i-1 turned by joint i: same origin and z axis as frame i-1.
    for i, link in enumerate(ARM_LINKS):
        np.testing.assert_allclose(poses[link][:3, 3], f[i, :3, 3], atol=1e-12)
        np.testing.assert_allclose(poses[link][:3, 2], f[i, :3, 2], atol=1e-12)
    np.testing.assert_allclose(poses["palm"], f[6], atol=1e-12)
    # The fingers' frames lie on their pads' inner faces, the opening apart.
    gap = np.linalg.norm(poses["left_finger"][:3, 3] - poses["right_finger"][:3, 3])
    assert gap == pytest.approx(0.04)
    capsules = [
        pose for link, shape, pose in scene.shape_poses(REACH, 0.04) if link == "forearm" and shape.kind == "capsule"
    ]
    np.testing.assert_allclose(
        capsules[0][:3, 3], (f[2, :3, 3] + f[3, :3, 3]) / 2 + FOREARM_LATERAL * f[3, :3, 2], atol=1e-12
    )


def test_opening_is_clamped_to_the_gripper_s_range():
    scene = CollisionScene.from_config(CONFIG)
    widest = scene.link_poses(REACH, CONFIG.gripper.max_width)
    beyond = scene.link_poses(REACH, 1.0)
    np.testing.assert_allclose(widest["left_finger"], beyond["left_finger"], atol=1e-12)
    closed = scene.link_poses(REACH, -0.1)
    assert np.linalg.norm(closed["left_finger"][:3, 3] - closed["right_finger"][:3, 3]) == pytest.approx(0.0)


def test_scene_shapes_are_the_robot_geometry_s():
    scene = CollisionScene.from_config(CONFIG)
    geometry = robot_geometry(CONFIG.robot, CONFIG.arm, CONFIG.gripper)
    placed = [(link, shape) for link, shape, _ in scene.shape_poses(REACH, 0.05)]
    expected = [(link.name, shape) for link in geometry.links for shape in link.collision_shapes]
    assert sorted(placed, key=str) == sorted(expected, key=str)


def test_a_palm_clearance_beyond_the_palm_leaves_the_palm_out_of_the_cloud_check():
    rng = np.random.default_rng(5)
    flange = frames(REACH)[6]
    inside_palm = blob((flange @ np.array([0.0, 0.0, CONFIG.gripper.palm_offset / 2, 1.0]))[:3], rng)
    assert CollisionScene.from_config(CONFIG, cloud=inside_palm).in_collision(REACH, 0.05)
    cleared = dataclasses.replace(CONFIG.feasibility, palm_cloud_clearance=CONFIG.gripper.palm_offset)
    scene = CollisionScene(CONFIG.arm, CONFIG.gripper, CONFIG.robot, cleared, cloud=inside_palm)
    assert not scene.in_collision(REACH, 0.05)


def test_a_held_object_is_carried_on_the_flange_and_checked_against_the_arm_away_from_the_hand():
    scene = CollisionScene.from_config(CONFIG)
    f = frames(REACH)
    forearm_middle = (f[2, :3, 3] + f[3, :3, 3]) / 2.0 + FOREARM_LATERAL * f[3, :3, 2]
    flange = f[6]
    to_flange = np.linalg.inv(flange)
    middle_in_flange = (to_flange @ np.append(forearm_middle, 1.0))[:3]
    hand_end = np.array([0.0, 0.0, 0.2])  # between the fingers
    # A tool held at one end whose other end reaches through the forearm (a hoe held off its middle).
    long_tool = np.linspace(hand_end, middle_in_flange + 0.1 * (middle_in_flange - hand_end), 50)
    scene.set_held(long_tool)
    assert ("held", "forearm") in scene.colliding_pairs(REACH, 0.03)
    assert scene.in_collision(REACH, 0.03)
    # A short object between the fingers is free, and so is the arm once the hand has let go.
    scene.set_held(np.linspace(hand_end, hand_end + np.array([0.1, 0.0, 0.0]), 10))
    assert not scene.in_collision(REACH, 0.03)
    scene.set_held(None)
    assert not scene.in_collision(REACH, 0.03)
    # The box turns with the flange: with the wrist turned half a turn the tool points away from the forearm.
    scene.set_held(long_tool)
    turned = REACH + np.array([0.0, 0.0, 0.0, 0.0, 0.0, np.pi])
    assert ("held", "forearm") not in scene.colliding_pairs(turned, 0.03)
