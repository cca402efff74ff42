"""Objects at rest sleep, and the wind wakes them when it blows harder than they withstood (config ``rest``)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pybullet as p
from bare_client import add_floor, bare_client

from autotrans.config import DisturbanceConfig, RestConfig
from autotrans.sim.disturbances import Wind, let_rest
from autotrans.sim.frames import planar_matrix
from autotrans.sim.objects import OBJECT_SETS, load_object

DT = 1.0 / 240.0


def steady(speed: float) -> DisturbanceConfig:
    """The realistic profile with a steady wind of ``speed`` along +x at every height."""
    config = DisturbanceConfig()
    return dataclasses.replace(
        config,
        wind_profile="uniform",
        realistic=dataclasses.replace(
            config.realistic, wind_mean_speed=speed, wind_gust_speed=0.0, wind_direction_spread_deg=0.0
        ),
    )


def asleep(client: int, body: int) -> bool:
    return p.getBaseVelocity(body, physicsClientId=client) == ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))


def run(client: int, wind: Wind, seconds: float) -> None:
    for _ in range(int(round(seconds / DT))):
        wind(DT)
        p.stepSimulation(physicsClientId=client)


def lying(client: int, name: str, height: float, rest: RestConfig, breeze: float) -> tuple[int, Wind]:
    """A garbage object dropped from ``height`` on the floor, allowed to sleep, and a steady ``breeze`` (m/s)."""
    add_floor(client)
    spec = next(spec for spec in OBJECT_SETS["garbage"] if spec.name == name)
    body = load_object(client, spec, planar_matrix(0.0, 0.0, 0.0, height))
    let_rest(client, [body], rest)
    return body, Wind(client, {body: spec}, steady(breeze), np.random.default_rng(0), rest)


def test_a_cup_sleeps_in_a_breeze_it_stands_and_a_gale_wakes_it_and_blows_it_away():
    with bare_client() as client:
        body, wind = lying(client, "cup_1", 0.06, RestConfig(), breeze=1.5)
        run(client, wind, 4.0)
        assert asleep(client, body)
        start = np.array(p.getBasePositionAndOrientation(body, physicsClientId=client)[0])
        run(client, wind, 2.0)  # the same breeze: it stays asleep where it is
        assert asleep(client, body)
        assert np.array_equal(p.getBasePositionAndOrientation(body, physicsClientId=client)[0], start)
        # A gale: Bullet alone would leave the sleeping cup where it is; the wind wakes it.
        wind.profile = dataclasses.replace(wind.profile, wind_mean_speed=8.0)
        wind.speed = 8.0
        run(client, wind, 2.0)
        moved = np.array(p.getBasePositionAndOrientation(body, physicsClientId=client)[0]) - start
        assert moved[0] > 0.2


def test_with_sleeping_off_nothing_sleeps():
    with bare_client() as client:
        body, wind = lying(client, "can_1", 0.07, RestConfig(sleeping=False), breeze=1.0)
        run(client, wind, 4.0)
        assert not asleep(client, body)
