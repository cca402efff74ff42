from __future__ import annotations

import re

import numpy as np
import pybullet as p
import pytest
import trimesh
from bare_client import add_floor, bare_client

from autotrans.config import SceneConfig
from autotrans.package_data import assets_dir
from autotrans.sim.frames import planar_matrix
from autotrans.sim.objects import OBJECT_SETS, SET_NAMES, generate, load_object


def spec(set_name, name):
    return next(s for s in OBJECT_SETS[set_name] if s.name == name)


def same_numbers_and_words(a: str, b: str) -> bool:
    """Equal token by token; numbers within the files' last printed digit (other LAPACK/CPU builds may differ)."""
    ta, tb = re.split(r'[\s"=,\[\]]+', a), re.split(r'[\s"=,\[\]]+', b)
    if len(ta) != len(tb):
        return False
    for x, y in zip(ta, tb, strict=True):
        if x == y:
            continue
        try:
            if not np.isclose(float(x), float(y), rtol=1e-4, atol=2e-5):
                return False
        except ValueError:
            return False
    return True


def test_generator_reproduces_the_committed_files(tmp_path):
    generate(tmp_path)
    committed = assets_dir() / "objects"
    written = sorted(f.relative_to(tmp_path) for f in tmp_path.rglob("*") if f.is_file())
    assert sorted(f.relative_to(committed) for f in committed.rglob("*") if f.is_file()) == written
    for rel in written:
        assert same_numbers_and_words((tmp_path / rel).read_text(), (committed / rel).read_text()), rel
    total = sum((committed / rel).stat().st_size for rel in written)
    assert total < 3_000_000


def test_sets_have_the_papers_counts():
    assert {name: len(OBJECT_SETS[name]) for name in SET_NAMES} == {"bags": 3, "garbage": 15, "tools": 4, "fruits": 6}
    kinds = [s.kind for s in OBJECT_SETS["garbage"]]
    assert {k: kinds.count(k) for k in set(kinds)} == {"bottle": 5, "can": 5, "cup": 5}
    assert sum(s.rest == "side" for s in OBJECT_SETS["garbage"]) >= 3


@pytest.mark.parametrize(
    "name, size, mass",
    [
        ("bottle_1", (0.065, 0.065, 0.21), 0.025),
        ("can_1", (0.066, 0.066, 0.122), 0.015),
        ("cup_1", (0.08, 0.08, 0.093), 0.010),  # 8 oz: it fits the 85 mm gripper across the rim
    ],
)
def test_garbage_sizes_and_masses(name, size, mass):
    s = spec("garbage", name)
    np.testing.assert_allclose(s.extents, size, atol=2e-3)
    assert s.mass == pytest.approx(mass)


def test_bags_tools_fruits_sizes_and_masses():
    bags = OBJECT_SETS["bags"]
    assert all(0.5 <= b.mass <= 3.0 for b in bags)
    big = max(bags, key=lambda b: b.extents[0] * b.extents[1])
    # The big bag fills the 0.51 x 0.605 basket floor (at least 85 % of each side) and still fits in.
    assert 0.85 * 0.51 < big.extents[0] < 0.51 and 0.85 * 0.605 < big.extents[1] < 0.605
    for tool in OBJECT_SETS["tools"]:
        assert 0.3 <= tool.mass <= 2.0, tool.name
        length = max(tool.extents)
        if tool.kind == "hand_fork":
            assert length == pytest.approx(0.30, abs=0.02)
        else:
            assert 1.2 <= length <= 1.55, tool.name
    for fruit in OBJECT_SETS["fruits"]:
        diameter = max(fruit.extents)
        expected = (0.075, 0.18) if fruit.kind == "apple" else (0.08, 0.20)
        assert diameter == pytest.approx(expected[0], abs=0.004) and fruit.mass == pytest.approx(expected[1])


def test_tool_handles_fit_the_gripper():
    for tool in OBJECT_SETS["tools"]:
        mesh = trimesh.load(tool.collision_mesh, force="mesh", process=False)
        handle_end = mesh.vertices[mesh.vertices[:, 0] > mesh.bounds[1][0] - 0.05]
        across = handle_end[:, 1:].max(axis=0) - handle_end[:, 1:].min(axis=0)
        assert 0.024 <= across.max() <= 0.033, (tool.name, across)


def test_inertia_matches_bullet_and_mesh():
    with bare_client() as client:
        for set_name in SET_NAMES:
            for s in OBJECT_SETS[set_name]:
                body = load_object(client, s, planar_matrix(0.0, 0.0, 0.0, 1.0))
                info = p.getDynamicsInfo(body, -1, physicsClientId=client)
                assert info[0] == pytest.approx(s.mass, rel=1e-4)
                np.testing.assert_allclose(info[2], s.inertia, rtol=1e-3)
                assert info[1] == pytest.approx(s.friction)
                # The object frame is the centre of mass: Bullet's inertial frame sits at the link origin.
                np.testing.assert_allclose(info[3], (0, 0, 0), atol=1e-6)
                p.removeBody(body, physicsClientId=client)
    # An upright can: solid cylinder approximation, Izz = m r^2 / 2 within the chamfers.
    can = spec("garbage", "can_1")
    assert can.inertia[2] == pytest.approx(0.5 * 0.015 * 0.033**2, rel=0.1)


def test_garbage_pile_settles_within_the_settle_time():
    """15 garbage items dropped together come to rest within the scene's settle time (speed is a benchmark's job)."""
    config = SceneConfig()
    with bare_client() as client:
        add_floor(client)
        rng = np.random.default_rng(0)
        bodies = [
            load_object(client, s, planar_matrix(*rng.uniform(-0.2, 0.2, 2), rng.uniform(-3, 3), 0.15 + 0.12 * i))
            for i, s in enumerate(OBJECT_SETS["garbage"])
        ]
        dt = p.getPhysicsEngineParameters(physicsClientId=client)["fixedTimeStep"]
        for _ in range(int(round(config.settle_time_s / dt))):
            p.stepSimulation(physicsClientId=client)
        speeds = [np.linalg.norm(p.getBaseVelocity(b, physicsClientId=client)[0]) for b in bodies]
        heights = [p.getBasePositionAndOrientation(b, physicsClientId=client)[0][2] for b in bodies]
        assert max(speeds) < config.settle_speed
        assert max(heights) < 0.3 and min(heights) > 0.0
