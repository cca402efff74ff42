import numpy as np
import pytest

from autotrans.interfaces import JointTrajectory, Pose2D
from autotrans.sim.simulated_robot import SimRobot
from autotrans.sim.world import World


def test_arm_follows_a_trajectory_within_limits(config):
    vmax = np.array(config.arm.max_velocity)
    with World(config, seed=0) as world:
        robot = SimRobot(world, Pose2D(0.0, 0.0, 0.0))
        home = np.array(config.arm.home)
        goal = np.array([0.0, -1.2, 1.5, -1.9, -1.57, 0.4])
        middle = np.array([1.6, -1.8, 2.0, -1.8, -1.57, 0.2])
        # Asked faster than the limits allow (1.5 rad of shoulder pan in 0.2 s): the arm must stretch it.
        robot.arm.follow(JointTrajectory([0.2, 1.5], [middle, goal]))
        assert not robot.arm.is_done()
        peak = 0.0
        while not robot.arm.is_done() and world.clock.now() < 10.0:
            world.physics_step()
            peak = max(peak, float(np.max(np.abs(robot.arm.joint_state().velocities) / vmax)))
        assert robot.arm.is_done()
        assert peak <= 1.001  # the velocity motors hit their targets to solver precision
        assert robot.arm.end_time == pytest.approx(abs(middle[0] - home[0]) / vmax[0] + 1.3, abs=1e-6)
        assert np.max(np.abs(robot.arm.joint_state().positions - goal)) < 0.01
        world.step_for(1.0)  # holds there
        assert np.max(np.abs(robot.arm.joint_state().positions - goal)) < 0.01


def test_arm_cancel_stops_and_holds(config):
    with World(config, seed=0) as world:
        robot = SimRobot(world, Pose2D(0.0, 0.0, 0.0))
        robot.arm.follow(JointTrajectory([3.0], [[0.0, -1.2, 1.5, -1.9, -1.57, 0.4]]))
        world.step_for(1.0)
        robot.arm.cancel()
        assert robot.arm.is_done()
        world.step_for(0.2)
        stopped = robot.arm.joint_state().positions
        world.step_for(1.0)
        state = robot.arm.joint_state()
        assert np.max(np.abs(state.positions - stopped)) < 0.01
        assert np.max(np.abs(state.velocities)) < 0.01
        assert np.max(np.abs(stopped - np.array(config.arm.home))) > 0.3  # it had moved, and stopped midway


def test_arm_is_done_only_once_settled_at_the_end_of_the_reference(config):
    with World(config, seed=0) as world:
        robot = SimRobot(world, Pose2D(0.0, 0.0, 0.0))
        goal = np.array([2.6, -1.9, 2.1, -1.7, -1.57, 0.3])
        robot.arm.follow(JointTrajectory([0.3], [goal]))
        seen = None  # the state the arm judged itself settled on (read before the step that ended it)
        while not robot.arm.is_done() and world.clock.now() < 10.0:
            seen = (world.clock.now(), robot.arm.joint_state())
            world.physics_step()
        assert robot.arm.is_done() and seen is not None
        when, state = seen
        assert when >= robot.arm.end_time
        assert when < robot.arm.end_time + config.sim.arm_settle_time  # settled, not given up on
        assert np.max(np.abs(state.positions - goal)) < config.sim.arm_goal_tolerance
        assert np.max(np.abs(state.velocities)) < config.sim.arm_settle_velocity
