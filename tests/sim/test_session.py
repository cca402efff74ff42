from __future__ import annotations

import json

import pybullet as p
import pytest

from autotrans.sim.session import open_session
from autotrans.sim.worlds import worlds_dir


def test_the_world_files_ground_friction_is_the_grounds(config, tmp_path):
    data = json.loads((worlds_dir() / "dock.json").read_text(encoding="utf-8"))
    data["ground"] = {"friction": 0.3}
    path = tmp_path / "slippery.json"
    path.write_text(json.dumps(data), encoding="utf-8")
    with open_session(config, 0, world=str(path), object_set="tools") as session:
        world = session.world
        assert "ground" not in session.scene.static_bodies  # one ground: the World's
        assert p.getDynamicsInfo(world.ground_id, -1, physicsClientId=world.client)[1] == pytest.approx(0.3)
        # Nothing else under the pile's objects but that ground: it is what they rest on.
        for body in session.scene.objects.values():
            for contact in world.contacts(body):
                assert contact.body_b in {world.ground_id, *session.scene.objects.values()}


def test_an_object_heaped_above_the_basket_rim_is_in_the_basket(config):
    with open_session(config, 0, world="dock", object_set="fruits") as session:
        world, robot = session.world, session.robot
        floor = session.basket_pose()[:3, 3]
        height = config.robot.basket_size[2]
        # A box filling the basket to its rim, and a fruit resting on it.
        shape = p.createCollisionShape(p.GEOM_BOX, halfExtents=[0.2, 0.25, height / 2], physicsClientId=world.client)
        p.createMultiBody(
            2.0, shape, basePosition=(floor + [0.0, 0.0, height / 2 + 0.002]).tolist(), physicsClientId=world.client
        )
        name = sorted(session.scene.objects)[0]
        p.resetBasePositionAndOrientation(
            session.scene.objects[name],
            (floor + [0.0, 0.0, height + 0.1]).tolist(),
            [0, 0, 0, 1],
            physicsClientId=world.client,
        )
        world.step_for(1.0)
        centre = session.scene.object_pose(name)[:3, 3]
        assert height < centre[2] - floor[2] < height + 0.1  # above the rim, resting on the box
        assert robot.collision_count == 0
        truth = session.ground_truth()
        assert truth["in_basket"] == [name] and name not in truth["on_floor"]
