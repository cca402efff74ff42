import math

import numpy as np
import pybullet as p
import pytest

from autotrans.interfaces import JointTrajectory, Pose2D
from autotrans.sim.simulated_robot import SimRobot
from autotrans.sim.world import World


def _drive(world, robot, commands):
    trace = []
    for linear, angular, seconds in commands:
        robot.base.command_velocity(linear, angular)
        for _ in range(int(round(seconds * world.config.engine.tick_rate_hz))):
            world.step()
            pose, odom = robot.base_pose(), robot.odometry.pose()
            trace.append((pose.x, pose.y, pose.yaw, odom.x, odom.y, odom.yaw))
    return np.array(trace)


COMMANDS = [(0.5, 0.0, 2.0), (0.4, 0.6, 2.0), (-0.2, -0.5, 1.0), (0.8, 0.0, 1.0)]


def test_same_seed_same_motion_and_odometry(config):
    traces = []
    for seed in (5, 5, 6):
        with World(config, seed=seed) as world:
            robot = SimRobot(world, Pose2D(1.0, 1.0, 0.2))
            robot.arm.follow(JointTrajectory([1.0], [[0.0, -1.2, 1.5, -1.9, -1.57, 0.4]]))
            traces.append(_drive(world, robot, COMMANDS))
    np.testing.assert_array_equal(traces[0], traces[1])
    np.testing.assert_array_equal(traces[0][:, :3], traces[2][:, :3])  # the seed changes the odometry only
    assert not np.array_equal(traces[0][:, 3:], traces[2][:, 3:])


def test_odometry_follows_the_motion_and_drifts(config):
    with World(config, seed=2) as world:
        robot = SimRobot(world, Pose2D(0.0, 0.0, 0.0))
        trace = _drive(world, robot, [(0.5, 0.0, 6.0), (0.3, 0.5, 4.0)])
    truth, odom = trace[-1, :3], trace[-1, 3:]
    travelled = 0.5 * 6.0 + 0.3 * 4.0
    error = math.hypot(*(truth[:2] - odom[:2]))
    assert 0.0 < error < 0.1 * travelled


def test_base_drives_at_half_a_metre_per_second(config):
    with World(config, seed=0) as world:
        robot = SimRobot(world, Pose2D(0.0, 0.0, 0.7))
        robot.base.command_velocity(0.5, 0.0)
        world.step_for(2.0)  # acceleration and caster lag
        start, t0 = robot.base_pose(), world.clock.now()
        world.step_for(3.0)
        end, t1 = robot.base_pose(), world.clock.now()
        speed = start.distance_to(end) / (t1 - t0)
        assert speed == pytest.approx(0.5, rel=0.05)
        heading = math.atan2(end.y - start.y, end.x - start.x)
        assert heading == pytest.approx(0.7, abs=1e-3)
        assert robot.odometry.velocity()[0] == pytest.approx(0.5, rel=0.05)


def test_limits_and_lag(config):
    with World(config, seed=0) as world:
        robot = SimRobot(world, Pose2D(0.0, 0.0, 0.0))
        robot.base.command_velocity(10.0, -10.0)
        world.step()
        v, w = robot.base.velocity
        assert 0.0 < v <= config.base.linear_acceleration / 40 + 1e-9  # acceleration limit over one period
        world.step_for(3.0)
        v, w = robot.measured_velocity()
        assert v == pytest.approx(config.base.max_linear, rel=1e-3)
        assert w == pytest.approx(-config.base.max_angular, rel=1e-3)


def _wall(world, x, half_thickness=0.1, height=0.8):
    # 0.8 m: lower than the home pose's upper arm (0.85 m up where it sticks out), so the chassis meets it first.
    shape = p.createCollisionShape(
        p.GEOM_BOX, halfExtents=[half_thickness, 1.5, height / 2], physicsClientId=world.client
    )
    return p.createMultiBody(0.0, shape, basePosition=[x, 0.0, height / 2], physicsClientId=world.client)


def test_base_stops_in_front_of_a_wall_and_reports_it(config):
    with World(config, seed=0) as world:
        robot = SimRobot(world, Pose2D(0.0, 0.0, 0.0))
        wall = _wall(world, 3.0)
        robot.base.command_velocity(0.5, 0.0)
        closest = math.inf
        for _ in range(8 * 40):
            world.step()
            points = p.getClosestPoints(
                robot.body_id, wall, 1.0, linkIndexA=robot.base_link, physicsClientId=world.client
            )
            closest = min([closest, *[pt[8] for pt in points]])
        assert robot.base.in_collision()
        assert robot.collision_count == 1
        assert 0.0 < closest <= 2 * config.sim.base_stop_margin
        front = robot.base_pose().x + config.robot.base_size[0] / 2
        assert 2.9 - 2 * config.sim.base_stop_margin < front < 2.9
        # Turning on the spot would sweep a corner into the wall: refused too; backing off is allowed.
        robot.base.command_velocity(0.0, 1.0)
        world.step_for(1.0)
        assert abs(robot.base_pose().yaw) < 0.01 and robot.base.in_collision()
        robot.base.command_velocity(-0.3, 0.0)
        world.step_for(2.0)
        assert not robot.base.in_collision()
        assert robot.base_pose().x < 1.9
        assert robot.collision_count == 1


def test_base_stops_for_a_loose_body_too_heavy_to_push(config):
    with World(config, seed=0) as world:
        robot = SimRobot(world, Pose2D(0.0, 0.0, 0.0))
        shape = p.createCollisionShape(p.GEOM_CYLINDER, radius=0.2, height=0.5, physicsClientId=world.client)
        mass = 2.0 * config.base_push.max_mass_kg
        drum = p.createMultiBody(mass, shape, basePosition=[2.0, 0.3, 0.25], physicsClientId=world.client)
        world.step_for(0.5)
        before = world.body_pose(drum)[:3, 3]
        robot.base.command_velocity(0.8, 0.0)
        world.step_for(4.0)
        assert robot.base.in_collision() and robot.collision_count == 1
        np.testing.assert_allclose(world.body_pose(drum)[:3, 3], before, atol=1e-4)


def test_base_pushes_a_light_can_aside_and_drives_on(config):
    # The campaign's drop legs from the pile: a 15 g can at the bumper held a 280 kg base for good.
    with World(config, seed=0) as world:
        robot = SimRobot(world, Pose2D(0.0, 0.0, 0.0))
        shape = p.createCollisionShape(p.GEOM_CYLINDER, radius=0.033, height=0.12, physicsClientId=world.client)
        can = p.createMultiBody(0.015, shape, basePosition=[1.2, 0.3, 0.06], physicsClientId=world.client)
        world.step_for(0.5)
        robot.base.command_velocity(0.5, 0.0)
        world.step_for(4.0)
        assert robot.base_pose().x > 1.5  # drove on past where the can stood
        assert robot.collision_count == 0 and not robot.base.in_collision()
        pushed = world.body_pose(can)[:3, 3]
        assert pushed[0] > 1.2 + 0.3  # shoved ahead of the bumper (or aside), not left in place


def test_velocity_follows_the_command_with_the_caster_lag(config):
    tau = config.base.caster_lag
    with World(config, seed=0) as world:
        robot = SimRobot(world, Pose2D(0.0, 0.0, 0.0))
        robot.base.command_velocity(0.3, 0.0)  # slow enough that the acceleration limit never binds
        for _ in range(int(round(tau * 240))):
            world.physics_step()
        assert robot.measured_velocity()[0] == pytest.approx(0.3 * (1 - math.exp(-1)), rel=0.03)
        robot.base.command_velocity(0.3, 0.5)
        world.step_for(2.0)
        robot.base.command_velocity(0.3, -0.5)  # the turn reverses: the old turn rate lingers a moment
        world.step()
        assert robot.measured_velocity()[1] > 0.4


def test_objects_in_the_basket_ride_along_and_do_not_block_the_base(config):
    with World(config, seed=0) as world:
        robot = SimRobot(world, Pose2D(0.0, 0.0, 0.0))
        basket = robot.link_matrix("basket")[:3, 3]
        shape = p.createCollisionShape(p.GEOM_CYLINDER, radius=0.033, height=0.12, physicsClientId=world.client)
        can = p.createMultiBody(0.2, shape, basePosition=basket + [0.1, 0.1, 0.2], physicsClientId=world.client)
        p.changeDynamics(can, -1, lateralFriction=0.5, physicsClientId=world.client)
        world.step_for(1.0)
        _drive(world, robot, [(0.5, 0.0, 3.0), (0.5, 0.8, 3.0), (-0.5, 0.0, 2.0), (0.0, 0.0, 1.0)])
        assert robot.collision_count == 0 and not robot.base.in_collision()
        inside = np.linalg.inv(robot.link_matrix("basket")) @ world.body_pose(can)[:, 3]
        length, width, _ = config.robot.basket_size
        assert abs(inside[0]) < length / 2 and abs(inside[1]) < width / 2 and 0.0 < inside[2] < 0.1


def test_base_stops_before_the_arm_reaches_a_tall_wall(config):
    with World(config, seed=0) as world:
        robot = SimRobot(world, Pose2D(0.0, 0.0, 0.0))
        wall = _wall(world, 3.0, height=3.0)
        home = robot.arm.joint_state().positions
        # At home the arm sticks out past the chassis front: the arm, not the chassis, comes to the wall first.
        arm_front = max(
            p.getAABB(robot.body_id, robot.link_index(name), physicsClientId=world.client)[1][0]
            for name in ("upper_arm", "forearm", "wrist_1", "wrist_2", "wrist_3", "palm")
        )
        assert arm_front > config.robot.base_size[0] / 2
        robot.base.command_velocity(0.5, 0.0)
        world.step_for(8.0)
        assert robot.base.in_collision() and robot.collision_count == 1
        np.testing.assert_allclose(robot.arm.joint_state().positions, home, atol=0.01)
        points = p.getClosestPoints(robot.body_id, wall, 1.0, physicsClientId=world.client)
        assert min(pt[8] for pt in points) > 0.0  # stopped clear of the wall
        front = robot.base_pose().x + config.robot.base_size[0] / 2
        assert front < 2.9 - 0.05  # the chassis itself is still well short of the wall


def test_the_vertical_normal_threshold_comes_from_the_config(config):
    """With the threshold at 1 nothing counts as resting on the base: a can on the deck is then a touch."""
    import dataclasses

    strict = dataclasses.replace(config, sim=dataclasses.replace(config.sim, base_vertical_normal=1.0))
    touched = {}
    for name, cfg in (("default", config), ("strict", strict)):
        with World(cfg, seed=0) as world:
            robot = SimRobot(world, Pose2D(0.0, 0.0, 0.0))
            basket = robot.link_matrix("basket")[:3, 3]
            shape = p.createCollisionShape(p.GEOM_BOX, halfExtents=[0.05] * 3, physicsClientId=world.client)
            heavy = 2.0 * cfg.base_push.max_mass_kg  # a body the chassis would push is not checked at all
            p.createMultiBody(
                heavy, shape, basePosition=(basket + [0.0, 0.0, 0.06]).tolist(), physicsClientId=world.client
            )
            world.step_for(0.5)
            robot.base.command_velocity(0.3, 0.0)
            seen = False
            for _ in range(40):
                world.step()
                seen = seen or robot.base.in_collision()
            touched[name] = seen
    assert touched == {"default": False, "strict": True}


def test_a_base_stopped_beside_a_lying_bottle_backs_away_along_it_but_does_not_turn_into_it(config):
    # The campaign's garbage-000: a bottle lying along the chassis side near its front corner, within the stop
    # margin. Turning toward it sweeps the side into it (refused); backing off runs along it (a graze, allowed).
    # A body too heavy to push, so the stop rule (not the contact solver) decides.
    import dataclasses

    config = dataclasses.replace(config, base_push=dataclasses.replace(config.base_push, max_mass_kg=0.0))
    with World(config, seed=0) as world:
        robot = SimRobot(world, Pose2D(0.0, 0.0, 0.0))
        shape = p.createCollisionShape(p.GEOM_CYLINDER, radius=0.035, height=0.25, physicsClientId=world.client)
        side = config.robot.base_size[1] / 2 + 0.035 + 0.75 * config.sim.base_stop_margin
        bottle = p.createMultiBody(
            0.3,
            shape,
            basePosition=[0.62, side, 0.035],
            baseOrientation=p.getQuaternionFromEuler([0.0, math.pi / 2, 0.0]),
            physicsClientId=world.client,
        )
        world.step_for(0.5)
        robot.base.command_velocity(0.0, 0.2)
        world.step_for(1.0)
        assert abs(robot.base_pose().yaw) < 0.01 and robot.base.in_collision()
        robot.base.command_velocity(-0.05, 0.0)
        nearest = math.inf
        for _ in range(6 * 40):
            world.step()
            points = p.getClosestPoints(
                robot.body_id, bottle, 0.1, linkIndexA=robot.base_link, physicsClientId=world.client
            )
            nearest = min([nearest, *[point[8] for point in points]])
        assert robot.base_pose().x < -0.25  # 0.30 m commanded; before, it crept 5 mm
        assert nearest >= config.base_graze.floor_fraction * config.sim.base_stop_margin  # never into it
        assert robot.collision_count == 1  # the refused turn
