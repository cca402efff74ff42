from __future__ import annotations

import dataclasses

import numpy as np
import pybullet as p
import pytest
from bare_client import add_floor, bare_client
from scipy.spatial.transform import Rotation

from autotrans.config import DisturbanceConfig, ObjectFrictionConfig
from autotrans.errors import InputError
from autotrans.sim.disturbances import Wind, height_factor, projected_area
from autotrans.sim.frames import planar_matrix
from autotrans.sim.objects import OBJECT_SETS, load_object
from autotrans.sim.scene import apply_friction


def spec(set_name, name):
    return next(s for s in OBJECT_SETS[set_name] if s.name == name)


def test_projected_area_of_a_can():
    can = spec("garbage", "can_1")
    # Side on: about diameter x height; from above: about the lid's disc.
    assert projected_area(can, np.array([1.0, 0.0, 0.0])) == pytest.approx(0.066 * 0.122, rel=0.1)
    assert projected_area(can, np.array([0.0, 0.0, 1.0])) == pytest.approx(np.pi * 0.033**2, rel=0.05)


def steady(speed, direction_deg=0.0, profile="uniform"):
    config = DisturbanceConfig()
    return dataclasses.replace(
        config,
        wind_profile=profile,
        realistic=dataclasses.replace(
            config.realistic,
            wind_mean_speed=speed,
            wind_gust_speed=0.0,
            wind_direction_deg=direction_deg,
            wind_direction_spread_deg=0.0,
        ),
    )


def test_drag_force_follows_the_formula():
    with bare_client() as client:
        add_floor(client)
        can = spec("garbage", "can_1")
        body = load_object(client, can, planar_matrix(0.0, 0.0, 0.0, 0.2))
        config = steady(4.0, 90.0)
        wind = Wind(client, {body: can}, config, np.random.default_rng(0))
        force = wind.force_on(body)
        area = projected_area(can, np.array([0.0, 1.0, 0.0]))
        assert force[1] == pytest.approx(0.5 * 1.225 * 1.0 * area * 16.0, rel=1e-6)
        assert abs(force[0]) < 1e-9 and force[2] == 0.0


def test_gusts_blow_a_cup_away_but_not_a_bag():
    with bare_client() as client:
        add_floor(client)
        cup, bag = spec("garbage", "cup_1"), spec("bags", "bag_large")
        cup_body = load_object(client, cup, planar_matrix(0.0, 0.0, 0.0, 0.06))
        bag_body = load_object(client, bag, planar_matrix(0.0, 2.0, 0.0, 0.2))
        config = steady(6.0)
        wind = Wind(client, {cup_body: cup, bag_body: bag}, config, np.random.default_rng(0))
        assert bag_body not in wind.bodies  # heavier than max_wind_mass
        dt = 1.0 / 240.0
        for _ in range(480):
            wind(dt)
            p.stepSimulation(physicsClientId=client)
        cup_x = p.getBasePositionAndOrientation(cup_body, physicsClientId=client)[0][0]
        bag_x = p.getBasePositionAndOrientation(bag_body, physicsClientId=client)[0][0]
        assert cup_x > 0.2 and abs(bag_x) < 0.05  # the bag only settles


def test_ideal_profile_has_no_wind_and_gusts_are_seeded():
    ideal = dataclasses.replace(DisturbanceConfig(), profile="ideal")
    wind = Wind(0, {}, ideal, np.random.default_rng(0))
    wind(0.01)
    assert wind.speed == 0.0
    real = DisturbanceConfig()
    series = []
    for _ in range(2):
        w = Wind(0, {}, real, np.random.default_rng(7))
        speeds = []
        for _ in range(2400):
            w.advance(1.0 / 240.0)
            speeds.append(w.speed)
        series.append(np.array(speeds))
    np.testing.assert_array_equal(series[0], series[1])
    assert 1.0 < series[0].mean() < 4.0 and series[0].std() > 0.2


def test_the_log_profile_against_hand_values():
    config = DisturbanceConfig()
    assert (config.wind_reference_height, config.wind_roughness_length) == (10.0, 0.005)
    # ln(0.033 / 0.005) / ln(10 / 0.005) = 1.88707 / 7.60090: a lying can's centre feels a quarter of the 10 m wind.
    assert height_factor(0.033, config) == pytest.approx(0.248269, rel=1e-5)
    assert height_factor(10.0, config) == pytest.approx(1.0)
    assert height_factor(2.0, config) == pytest.approx(np.log(400.0) / np.log(2000.0))
    # Below the minimum height the speed is that at the minimum height: ln 2 / ln 2000.
    assert height_factor(0.0, config) == height_factor(0.01, config) == pytest.approx(0.091195, rel=1e-4)
    assert height_factor(0.033, dataclasses.replace(config, wind_profile="uniform")) == 1.0
    with pytest.raises(InputError, match="must both exceed wind_roughness_length"):
        height_factor(0.1, dataclasses.replace(config, wind_min_height=0.001))


def _roll_a_lying_can(profile: str, seed: int) -> float:
    """How far (m) a can lying across the realistic profile's gusting wind goes in 5 s."""
    with bare_client() as client:
        add_floor(client)
        can = spec("garbage", "can_1")
        pose = np.eye(4)
        pose[:3, :3] = Rotation.from_euler("x", np.pi / 2).as_matrix()  # axis along y, across the wind
        pose[2, 3] = 0.034
        body = load_object(client, can, pose)
        apply_friction(client, body, can, ObjectFrictionConfig())
        for _ in range(120):
            p.stepSimulation(physicsClientId=client)
        start = np.array(p.getBasePositionAndOrientation(body, physicsClientId=client)[0])
        config = dataclasses.replace(DisturbanceConfig(), wind_profile=profile)
        wind = Wind(client, {body: can}, config, np.random.default_rng(seed))
        for _ in range(5 * 240):
            wind(1.0 / 240.0)
            p.stepSimulation(physicsClientId=client)
        end = np.array(p.getBasePositionAndOrientation(body, physicsClientId=client)[0])
        return float(np.linalg.norm((end - start)[:2]))


def test_a_street_wind_rolls_a_can_metres_only_without_the_ground_profile():
    # The realistic profile's 2.5 m/s (gusting 1.5 m/s) at 10 m: uniform down to the ground it rolled the can
    # 1.2-1.7 m in 5 s (seeds 0-2); under the log law it feels 0.25 of that, a sixteenth of the force, less
    # than its rolling resistance, and stays (measured 0.000 m).
    for seed in (0, 1):
        assert _roll_a_lying_can("uniform", seed) > 1.0
        assert _roll_a_lying_can("log", seed) < 0.3


def test_an_open_container_shelters_what_lies_inside_it_below_the_rim():
    with bare_client() as client:
        add_floor(client)
        can = spec("garbage", "can_1")
        inside = load_object(client, can, planar_matrix(0.0, 0.0, 0.0, 0.2))
        heaped = load_object(client, can, planar_matrix(0.0, 0.0, 0.0, 0.6))  # over the rim, same column
        beside = load_object(client, can, planar_matrix(1.0, 0.0, 0.0, 0.2))
        bodies = {inside: can, heaped: can, beside: can}
        box = (planar_matrix(0.0, 0.0, 0.0, 0.1), (0.5, 0.6, 0.3))  # floor at 0.1 m, rim at 0.4 m
        config = steady(4.0)
        open_air = Wind(client, bodies, config, np.random.default_rng(0))
        wind = Wind(client, bodies, config, np.random.default_rng(0), containers=(lambda: box,))
        assert wind.sheltered((0.2, -0.25, 0.3)) and not wind.sheltered((0.3, 0.0, 0.3))
        assert not wind.sheltered((0.0, 0.0, 0.05)) and not wind.sheltered((0.0, 0.0, 0.45))
        # Drag goes with the speed squared: inside, the shelter's fraction of it squared.
        shelter = config.container_shelter
        assert wind.force_on(inside)[0] == pytest.approx(open_air.force_on(inside)[0] * shelter**2, rel=1e-9)
        for body in (heaped, beside):
            assert wind.force_on(body)[0] == pytest.approx(open_air.force_on(body)[0], rel=1e-9)
            assert wind.force_on(body)[0] > 0.0


def test_the_forces_are_worked_out_at_the_update_rate_and_held_in_between():
    with bare_client() as client:
        add_floor(client)
        cups = [spec("garbage", "cup_1"), spec("garbage", "can_1")]
        bodies = {load_object(client, s, planar_matrix(0.5 * k, 0.0, 0.3 * k, 0.3)): s for k, s in enumerate(cups)}
        config = dataclasses.replace(DisturbanceConfig(), wind_update_hz=40.0)  # every 6 steps of 240 Hz
        wind = Wind(client, bodies, config, np.random.default_rng(3))
        # Together and one by one, the same forces: the one numpy pass mixes no object's hull with another's.
        alone = {b: Wind(client, {b: s}, config, np.random.default_rng(3)).force_on(b) for b, s in bodies.items()}
        for body in bodies:
            np.testing.assert_allclose(wind.force_on(body), alone[body], rtol=1e-12)
        speeds = []
        for _ in range(13):
            wind(1.0 / 240.0)
            speeds.append(wind.speed)
            p.stepSimulation(physicsClientId=client)
        # The gusts advance (by the whole period) only at steps 0, 6 and 12.
        changes = [k for k in range(1, 13) if speeds[k] != speeds[k - 1]]
        assert changes == [6, 12]
        assert len(wind._held) == 2 and all(any(force) for _, force in wind._held)
