from __future__ import annotations

import json

import numpy as np
import pybullet as p
import pytest
from bare_client import bare_client

from autotrans.config import DisturbanceConfig, LidarConfig
from autotrans.errors import InputError
from autotrans.sim.frames import planar_matrix
from autotrans.sim.sensors import SimLidar
from autotrans.sim.worlds import available, load_world, worlds_dir


def dock_data():
    return json.loads((worlds_dir() / "dock.json").read_text())


def write(tmp_path, data, name="w.json"):
    path = tmp_path / name
    path.write_text(json.dumps(data))
    return path


def test_dock_is_available_and_shaped_like_the_test_area():
    assert "dock" in available()
    world = load_world("dock")
    x0, y0, x1, y1 = world.bounds
    assert (x1 - x0, y1 - y0) == (60.0, 40.0)
    names = {b.name for b in world.obstacles}
    assert {"loading_dock", "warehouse", "building_west", "parked_van"} <= names
    assert any(b.kind == "kerb" for b in world.obstacles)
    # Default points are in free space with room for the robot (inscribed radius 0.69 m) nearby.
    assert world.is_free(*world.start[:2], radius=1.0)
    assert world.is_free(*world.pick, radius=1.0) and world.is_free(*world.drop, radius=1.0)
    # The narrow street: free down its middle, at most 4 m wide.
    assert world.is_free(21.75, 33.0, radius=1.0)
    assert not world.is_free(21.75, 33.0, radius=2.0)


def test_is_free_and_occupancy_agree():
    world = load_world("dock")
    assert not world.is_free(10.0, 27.0)  # inside building_west
    assert not world.is_free(-1.0, 5.0)  # outside the block
    assert not world.is_free(12.0, 5.0, radius=0.7)  # brushing the parked van (y 2.4 .. 4.4)
    assert world.is_free(12.0, 5.0, radius=0.5)
    grid, (ox, oy) = world.occupancy(0.5)
    assert grid.shape == (80, 120)
    rng = np.random.default_rng(1)
    for _ in range(300):
        i, j = rng.integers(0, 80), rng.integers(0, 120)
        x, y = ox + (j + 0.5) * 0.5, oy + (i + 0.5) * 0.5
        assert grid[i, j] == (not world.is_free(x, y)), (x, y)


def test_lidar_sees_the_built_world():
    world = load_world("dock")
    with bare_client() as client:
        bodies = world.build(client)
        assert set(bodies) == {"ground"} | {b.name for b in world.obstacles}
        # At (10, 8) facing north, the building_west facade (y = 14) is 6 m ahead; the kerb is too low to see.
        lidar = SimLidar(
            client,
            lambda: planar_matrix(10.0, 8.0, np.pi / 2, 0.4),
            LidarConfig(),
            np.random.default_rng(0),
            profile=DisturbanceConfig().ideal,
        )
        scan = lidar.scan()
        ahead = np.abs(scan.angles) < np.radians(2)
        assert np.all(np.abs(scan.ranges[ahead] - 6.0) < 0.03)
        friction = p.getDynamicsInfo(bodies["ground"], -1, physicsClientId=client)[1]
        assert friction == pytest.approx(world.ground_friction)


def test_unknown_world_names_the_known_ones():
    with pytest.raises(InputError, match="no such world; known: .*dock"):
        load_world("atlantis")


def test_bad_json_names_file_and_line(tmp_path):
    path = tmp_path / "bad.json"
    path.write_text('{\n  "name": "x",\n  "bounds": [0, 0, 1 1]\n}')
    with pytest.raises(InputError, match=r"bad\.json:3:\d+: not valid JSON"):
        load_world(path)


@pytest.mark.parametrize(
    "edit, message",
    [
        (lambda d: d["walls"][1].__setitem__("height", -2), r"walls\[1\]\.height: must be positive"),
        (lambda d: d["boxes"][0].pop("size"), r"boxes\[0\]\.size: missing"),
        (lambda d: d["boxes"][2].__setitem__("center", [1, "a"]), r"boxes\[2\]\.center: must be a list of 2 numbers"),
        (lambda d: d.__setitem__("colour", "red"), r"colour: unknown key"),
        (lambda d: d["kerbs"][0].__setitem__("hieght", 1), r"kerbs\[0\]\.hieght: unknown key"),
        (lambda d: d.__setitem__("pick", [10.0, 27.0]), r"pick: \(10, 27\) lies inside an obstacle"),
        (lambda d: d.__setitem__("start", [100.0, 8.0, 0.0]), r"start: .* outside the bounds"),
        (lambda d: d["walls"].append(dict(d["walls"][0])), r"'south_facade' is used twice"),
        (lambda d: d.__setitem__("bounds", [0, 0, -5, 40]), r"bounds: must be \[x_min"),
    ],
)
def test_validation_names_file_and_key(tmp_path, edit, message):
    data = dock_data()
    edit(data)
    path = write(tmp_path, data)
    with pytest.raises(InputError, match=message) as info:
        load_world(path)
    assert all(line.startswith(f"{path}: ") for line in info.value.problems)


def test_all_problems_reported_at_once(tmp_path):
    data = dock_data()
    data["walls"][0]["height"] = "tall"
    data["boxes"][1]["size"] = [1, 2]
    with pytest.raises(InputError) as info:
        load_world(write(tmp_path, data))
    assert len(info.value.problems) == 2
