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
