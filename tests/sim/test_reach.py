"""The arm reaches where the task needs it: the floor in front, the whole basket, the top of a bin.

Reachability is checked with a numeric solver on the standard DH chain (independent of the sim),
then each solution is set in PyBullet and its flange pose checked by PyBullet's own forward
kinematics, and the arm and hand checked clear of the base and basket.
"""

import itertools

import numpy as np
import pybullet as p
import pytest
from dh_reference import FRONT_SEED, grasp_flange, solve_flange

from autotrans.interfaces import Pose2D
from autotrans.sim import urdf
from autotrans.sim.simulated_robot import SimRobot
from autotrans.sim.world import World

DOWN = np.array([0.0, 0.0, -1.0])


def _branch_seeds() -> list[np.ndarray]:
    """Seeds on every IK branch: arm to the front or back, elbow up or down, wrist flipped or not (tool down)."""
    seeds = []
    for q1 in (0.0, np.pi):
        for q2, q3 in ((-1.0, 1.6), (-0.4, 1.9), (-2.2, -1.6), (-1.6, -1.9)):
            q4 = -np.pi / 2 - q2 - q3  # tool pointing down with q5 = -pi/2
            seeds.append(np.array([q1, q2, q3, q4, -np.pi / 2, 0.0]))
            seeds.append(np.array([q1, q2, q3, q4 + np.pi, np.pi / 2, 0.0]))
    return [FRONT_SEED, *seeds]


SEEDS = _branch_seeds()
CLOSINGS = [np.array([0.0, 1.0, 0.0]), np.array([1.0, 0.0, 0.0])]


def _clear_of_robot(world, robot, clearance):
    """The smallest distance from any arm or hand link to the base and basket."""
    nearest = np.inf
    for mover in (*urdf.ARM_LINKS[1:], *urdf.HAND_LINKS):
        for fixed in ("base", "basket"):
            points = p.getClosestPoints(
                robot.body_id,
                robot.body_id,
                clearance,
                robot.link_index(mover),
                robot.link_index(fixed),
                physicsClientId=world.client,
            )
            nearest = min([nearest, *[pt[8] for pt in points]])
    return nearest


def _reachable(config, world, robot, hand_base, floor_clearance=None):
    """Whether some pointing-down hand pose at ``hand_base`` (base frame) is reachable and collision-free."""
    for closing in CLOSINGS:
        target = grasp_flange(config, np.asarray(hand_base, float), DOWN, closing)
        for q in (q for seed in SEEDS for q in solve_flange(config, target, [seed])):  # lazily: stop at the first
            for index, value in zip(robot.arm_joints, q, strict=True):
                p.resetJointState(robot.body_id, index, value, physicsClientId=world.client)
            flange = np.linalg.inv(robot.base_matrix()) @ robot.link_matrix("tool0")
            np.testing.assert_allclose(flange, target, atol=1e-6)  # PyBullet's FK agrees with the DH chain
            if _clear_of_robot(world, robot, 0.05) < 0.005:
                continue
            if floor_clearance is not None:
                points = p.getClosestPoints(
                    robot.body_id, world.ground_id, 0.05, robot.link_index("left_finger"), physicsClientId=world.client
                )
                if points and min(pt[8] for pt in points) < floor_clearance / 2:
                    continue
            return True
    return False


@pytest.fixture
def scene(config):
    with World(config, seed=0) as world:
        robot = SimRobot(world, Pose2D(2.0, -1.0, 0.4))
        yield world, robot


def test_reaches_the_floor_in_front(config, scene):
    world, robot = scene
    z = config.gripper.hand_depth + 0.01  # fingertips 1 cm above the floor
    front = config.robot.base_size[0] / 2
    for x, y in itertools.product((front + 0.2, front + 0.4, front + 0.6), (-0.3, 0.0, 0.3)):
        assert _reachable(config, world, robot, (x, y, z), floor_clearance=0.01), (x, y)


def test_reaches_the_whole_basket(config, scene):
    world, robot = scene
    (cx, cy), (length, width, _) = config.robot.basket_xy, config.robot.basket_size
    inset = config.gripper.outer_diameter / 2 + 0.01  # the hand's half-width and a centimetre
    z = config.robot.base_size[2] + config.gripper.hand_depth + 0.01  # fingertips 1 cm above the bottom
    xs = (cx - length / 2 + inset, cx, cx + length / 2 - inset)
    ys = (cy - width / 2 + inset, cy, cy + width / 2 - inset)
    for x, y in itertools.product(xs, ys):
        assert _reachable(config, world, robot, (x, y, z)), (x, y)


@pytest.mark.parametrize("bin_height", [0.8, 1.0])
def test_reaches_over_a_bin_in_front(config, scene, bin_height):
    world, robot = scene
    front = config.robot.base_size[0] / 2
    for x, y in itertools.product((front + 0.4, front + 0.7), (-0.2, 0.2)):
        # The paper's drop point: 0.30 m above the bin's top, gripper pointing down.
        assert _reachable(config, world, robot, (x, y, bin_height + 0.30)), (x, y)
