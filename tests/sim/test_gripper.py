import numpy as np
import pybullet as p
import pytest
from dh_reference import FRONT_SEED, grasp_flange, run_until, solve_near

from autotrans.interfaces import JointTrajectory, Pose2D
from autotrans.sim.simulated_robot import SimRobot
from autotrans.sim.world import World

DOWN = np.array([0.0, 0.0, -1.0])
ACROSS = np.array([0.0, 1.0, 0.0])


def _move_to(world, robot, q, seconds=2.0):
    robot.arm.follow(JointTrajectory([seconds], [q]))
    run_until(world, robot.arm.is_done, seconds + 3.0)
    assert robot.arm.is_done()


def _pick(config, world, robot, hand_base, force, lift=0.3):
    """Pre-grasp above, descend, close with ``force``, lift straight up; the solver works in the base frame."""
    above = hand_base + [0.0, 0.0, 0.15]
    q_above = solve_near(config, grasp_flange(config, above, DOWN, ACROSS), FRONT_SEED)
    q_grasp = solve_near(config, grasp_flange(config, hand_base, DOWN, ACROSS), q_above)
    q_lift = solve_near(config, grasp_flange(config, hand_base + [0.0, 0.0, lift], DOWN, ACROSS), q_grasp)
    ready = np.array(config.arm.home)
    ready[0] = 0.0  # turn the stowed arm round to the front first: a straight joint move from home would
    _move_to(world, robot, ready, 2.0)  # drag the hand through the basket
    _move_to(world, robot, q_above, 2.0)
    assert world.contacts(robot.body_id, robot.body_id) == []
    _move_to(world, robot, q_grasp, 1.5)
    robot.gripper.close(force)
    run_until(world, robot.gripper.is_done, 3.0)
    assert robot.gripper.is_done()
    held_width = robot.gripper.width()
    _move_to(world, robot, q_lift, 2.0)
    world.step_for(1.0)
    return held_width


def _can(world, position, mass, friction=0.5):
    shape = p.createCollisionShape(p.GEOM_CYLINDER, radius=0.033, height=0.12, physicsClientId=world.client)
    body = p.createMultiBody(mass, shape, basePosition=position, physicsClientId=world.client)
    p.changeDynamics(body, -1, lateralFriction=friction, physicsClientId=world.client)
    return body


def test_close_is_clamped_centred_and_reports_width(config):
    with World(config, seed=0) as world:
        robot = SimRobot(world, Pose2D(0.0, 0.0, 0.0))
        assert robot.gripper.width() == pytest.approx(config.gripper.max_width, abs=1e-3)
        robot.gripper.close(1000.0)
        assert robot.gripper.force == config.gripper.max_force
        robot.gripper.close(1.0)
        assert robot.gripper.force == config.gripper.min_force
        assert not robot.gripper.is_done()
        run_until(world, robot.gripper.is_done, 2.0)
        # 85 mm at 150 mm/s: done a little after 0.57 s, fully closed.
        assert 0.55 < world.clock.now() < 0.8
        assert robot.gripper.width() < 1e-3
        robot.gripper.open()
        run_until(world, robot.gripper.is_done, 2.0)
        assert robot.gripper.width() == pytest.approx(config.gripper.max_width, abs=1e-3)
        left, right = (s[0] for s in p.getJointStates(robot.body_id, robot.finger_joints, physicsClientId=world.client))
        assert left == pytest.approx(right, abs=5e-4)


def test_open_to_a_width_moves_the_fingers_in_or_out_and_holds_them_there(config):
    with World(config, seed=0) as world:
        robot = SimRobot(world, Pose2D(0.0, 0.0, 0.0))
        robot.gripper.open(0.04)  # from fully open: in
        run_until(world, robot.gripper.is_done, 2.0)
        assert robot.gripper.is_done() and robot.gripper.width() == pytest.approx(0.04, abs=2e-3)
        world.step_for(0.5)
        assert robot.gripper.width() == pytest.approx(0.04, abs=2e-3)  # held
        robot.gripper.close(100.0)
        run_until(world, robot.gripper.is_done, 2.0)
        robot.gripper.open(0.06)  # from closed: out
        run_until(world, robot.gripper.is_done, 2.0)
        assert robot.gripper.is_done() and robot.gripper.width() == pytest.approx(0.06, abs=2e-3)


@pytest.mark.slow
def test_gripper_lifts_a_can_and_loses_a_heavy_tool_at_low_force(config):
    with World(config, seed=0) as world:
        robot = SimRobot(world, Pose2D(0.0, 0.0, 0.0))
        can = _can(world, [1.15, 0.0, 0.06], mass=0.35)
        world.step_for(0.5)
        width = _pick(config, world, robot, np.array([1.15, 0.0, 0.13]), force=60.0)
        assert width == pytest.approx(0.066, abs=0.004)  # stopped on the can, partly open
        assert world.body_pose(can)[2, 3] > 0.06 + 0.25
        assert world.contacts(can, world.ground_id) == []

    # A heavy thin handle (2 kg steel bar, 0.5 m, friction 0.4) gripped at its middle: at 20 N friction cannot
    # carry it (2 x 20 N x 0.4 = 16 N < 19.6 N), at 235 N it can; the same motion in both cases.
    outcomes = {}
    for force in (20.0, 235.0):
        with World(config, seed=0) as world:
            robot = SimRobot(world, Pose2D(0.0, 0.0, 0.0))
            shape = p.createCollisionShape(p.GEOM_BOX, halfExtents=[0.25, 0.015, 0.015], physicsClientId=world.client)
            handle = p.createMultiBody(2.0, shape, basePosition=[1.15, 0.0, 0.015], physicsClientId=world.client)
            p.changeDynamics(handle, -1, lateralFriction=0.4, physicsClientId=world.client)
            world.step_for(0.5)
            closed_on = _pick(config, world, robot, np.array([1.15, 0.0, 0.07]), force=force)
            assert closed_on == pytest.approx(0.03, abs=0.003)  # both times the pads closed on the bar
            outcomes[force] = (world.body_pose(handle)[2, 3], robot.gripper.width())
    dropped_z, dropped_width = outcomes[20.0]
    held_z, held_width = outcomes[235.0]
    assert dropped_z < 0.05 and dropped_width < 0.005  # back on the floor, fingers closed on nothing
    assert held_z > 0.015 + 0.25 and held_width > 0.025


def test_the_solver_runs_the_grip_iterations_from_a_close_until_the_next_open(config):
    with World(config, seed=0) as world:
        robot = SimRobot(world, Pose2D(0.0, 0.0, 0.0))

        def iterations() -> int:
            return p.getPhysicsEngineParameters(physicsClientId=world.client)["numSolverIterations"]

        assert iterations() == config.sim.solver_iterations
        robot.gripper.close(config.gripper.grasp_force)
        assert iterations() == config.sim.grip_solver_iterations > config.sim.solver_iterations
        run_until(world, robot.gripper.is_done, 2.0)
        assert iterations() == config.sim.grip_solver_iterations  # squeezing
        robot.gripper.open()
        assert iterations() == config.sim.solver_iterations
