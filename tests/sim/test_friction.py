"""Objects get their material's spinning and rolling friction from the configuration."""

from __future__ import annotations

import dataclasses

import pybullet as p
import pytest
from bare_client import add_floor, bare_client

from autotrans.config import ObjectFrictionConfig
from autotrans.sim.frames import planar_matrix
from autotrans.sim.objects import MATERIALS, OBJECT_SETS, load_object
from autotrans.sim.scene import apply_friction, material_friction


def test_every_material_has_its_friction_and_spinning_follows_the_pad_patch():
    friction = ObjectFrictionConfig()
    for name, material in MATERIALS.items():
        spinning, _rolling = material_friction(friction, name)
        # (2/3) mu a with a = 11 mm, half the pad's width (rounded to 0.1 mm).
        assert spinning == pytest.approx(2.0 / 3.0 * material.friction * 0.011, abs=1e-4)
    with pytest.raises(KeyError, match="no material 'glass'"):
        material_friction(friction, "glass")


def _spin_left(friction: ObjectFrictionConfig) -> float:
    """Turn rate (rad/s) of an orange 0.25 s after being spun at 10 rad/s about the vertical on the floor."""
    orange = next(s for s in OBJECT_SETS["fruits"] if s.name == "orange_1")
    with bare_client() as client:
        add_floor(client)
        body = load_object(client, orange, planar_matrix(0.0, 0.0, 0.0, 0.045))
        apply_friction(client, body, orange, friction)
        dynamics = p.getDynamicsInfo(body, -1, physicsClientId=client)
        assert (dynamics[6], dynamics[7]) == (friction.rolling_fruit_skin, friction.spinning_fruit_skin)
        for _ in range(240):
            p.stepSimulation(physicsClientId=client)
        p.resetBaseVelocity(body, [0.0, 0.0, 0.0], [0.0, 0.0, 10.0], physicsClientId=client)
        for _ in range(60):
            p.stepSimulation(physicsClientId=client)
        return float(p.getBaseVelocity(body, physicsClientId=client)[1][2])


def test_spinning_friction_stops_a_spinning_orange():
    # A near-sphere touches the floor at one point, where lateral friction gives no torque about the vertical:
    # without spinning friction only contact noise brakes it (measured 5.5 rad/s left after 0.25 s); with
    # 0.0033 m x 1.96 N against I_z = 1.3e-4 kg m^2 it stops in 0.2 s.
    with_spin = _spin_left(ObjectFrictionConfig())
    without = _spin_left(dataclasses.replace(ObjectFrictionConfig(), spinning_fruit_skin=0.0))
    assert without > 4.0
    assert abs(with_spin) < 0.5
