import numpy as np
import pybullet as p
import pytest

from autotrans.config_loading import load
from autotrans.errors import InputError
from autotrans.interfaces import Arm, Base, Clock, Gripper, Odometry, Pose2D
from autotrans.sim.simulated_robot import SimRobot
from autotrans.sim.world import World


def test_world_clock_and_stepping(config):
    with World(config, seed=1) as world:
        calls = []
        world.add_physics_callback(calls.append)
        world.step()
        assert len(calls) == 6 and calls[0] == pytest.approx(1 / 240)
        assert world.clock.now() == pytest.approx(1 / 40)
        world.step_for(1.0)
        assert world.clock.now() == pytest.approx(1.025)
        assert isinstance(world.clock, Clock)


def test_rng_streams_are_named_and_seeded(config):
    with World(config, seed=7) as a, World(config, seed=7) as b, World(config, seed=8) as c:
        assert a.rng("wind").random() == b.rng("wind").random()
        assert a.rng("odometry").random() != a.rng("wind").random()
        assert a.rng("wind") is a.rng("wind")
        assert c.rng("wind").random() != b.rng("wind").random()


def test_control_rate_must_divide_physics_rate():
    with pytest.raises(InputError, match="tick_rate_hz"):
        World(load(overrides=["engine.tick_rate_hz=70"]), seed=0)


def test_ports_and_ground_truth(config):
    with World(config, seed=0) as world:
        robot = SimRobot(world, Pose2D(1.0, -2.0, 0.3))
        assert isinstance(robot.base, Base) and isinstance(robot.odometry, Odometry)
        assert isinstance(robot.arm, Arm) and isinstance(robot.gripper, Gripper)
        pose = robot.base_pose()
        assert (pose.x, pose.y, pose.yaw) == pytest.approx((1.0, -2.0, 0.3), abs=1e-9)
        base = robot.base_matrix()
        np.testing.assert_allclose(base[:3, 3], [1.0, -2.0, 0.0], atol=1e-9)
        assert base[0, 0] == pytest.approx(np.cos(0.3))
        assert {"base", "tool0", "palm", "left_finger", "lidar", "hand_camera"} <= set(robot.link_names())
        with pytest.raises(KeyError):
            robot.link_matrix("nope")
        with pytest.raises(InputError):
            SimRobot(world, Pose2D(0.0, 0.0))
        shape = p.createCollisionShape(p.GEOM_BOX, halfExtents=[0.05] * 3, physicsClientId=world.client)
        box = p.createMultiBody(0.2, shape, basePosition=[5.0, 0.0, 0.3], physicsClientId=world.client)
        world.step_for(1.0)
        assert world.body_pose(box)[2, 3] == pytest.approx(0.05, abs=2e-3)
        touching = world.contacts(box, world.ground_id)
        assert touching and all(c.normal_force > 0 for c in touching)
        still = robot.odometry.pose()  # standing still: no drift to speak of
        assert abs(still.x) < 1e-4 and abs(still.y) < 1e-4 and abs(still.yaw) < 1e-4


def test_floor_slabs_can_be_treated_as_ground(config):
    with World(config, seed=0) as world:
        robot = SimRobot(world, Pose2D(0.0, 0.0, 0.0))
        shape = p.createCollisionShape(p.GEOM_BOX, halfExtents=[3.0, 2.0, 0.05], physicsClientId=world.client)
        slab = p.createMultiBody(0.0, shape, basePosition=[3.0, 0.0, -0.05], physicsClientId=world.client)
        robot.treat_as_ground(slab)
        robot.base.command_velocity(0.5, 0.0)
        world.step_for(4.0)
        assert world.contacts(robot.body_id, slab) == []
        assert robot.collision_count == 0
        assert robot.measured_velocity()[0] == pytest.approx(0.5, rel=1e-3)


def test_a_failing_world_disconnects_its_client(config, monkeypatch):
    import autotrans.sim.world as world_module

    connected: list[int] = []
    real_connect = p.connect

    def connect(*args, **kwargs):
        connected.append(real_connect(*args, **kwargs))
        return connected[-1]

    def failing_renderer(client, choice, *args):
        raise InputError("camera.renderer = 'egl': PyBullet's EGL plugin did not load")

    monkeypatch.setattr(world_module.p, "connect", connect)
    monkeypatch.setattr(world_module, "prepare_renderer", failing_renderer)
    with pytest.raises(InputError, match="EGL"):
        World(config, seed=0)
    assert len(connected) == 1
    assert not p.isConnected(connected[0])


@pytest.mark.parametrize("link", ["base", "basket"])
def test_static_geometry_touches_the_chassis_and_the_basket(config, link):
    with World(config, seed=0) as world:
        robot = SimRobot(world, Pose2D(0.0, 0.0, 0.0))
        centre = robot.link_matrix(link)[:3, 3]
        if link == "basket":  # on its front wall, clear of the deck (the chassis)
            length, _, height = config.robot.basket_size
            centre = centre + [length / 2, 0.0, height / 2 + 0.05]
        shape = p.createCollisionShape(p.GEOM_BOX, halfExtents=[0.05] * 3, physicsClientId=world.client)
        box = p.createMultiBody(0.0, shape, basePosition=centre.tolist(), physicsClientId=world.client)
        world.physics_step()
        touching = world.contacts(robot.body_id, box)
        assert touching and {c.link_a for c in touching} == {robot.link_index(link)}
