"""Helpers for the simulated-world tests: a bare PyBullet client with a floor and a stand-in robot base.

A uniquely named module rather than conftest.py, so it cannot clash with other test folders' helpers.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

import numpy as np
import pybullet as p

from autotrans.sim.sensors import prepare_renderer


def make_client(renderer: str = "tiny") -> int:
    client = p.connect(p.DIRECT)
    prepare_renderer(client, renderer)
    p.setPhysicsEngineParameter(deterministicOverlappingPairs=1, physicsClientId=client)
    p.setGravity(0, 0, -9.81, physicsClientId=client)
    return client


def add_box(client: int, half_extents, position, mass: float = 0.0) -> int:
    col = p.createCollisionShape(p.GEOM_BOX, halfExtents=list(half_extents), physicsClientId=client)
    vis = p.createVisualShape(p.GEOM_BOX, halfExtents=list(half_extents), physicsClientId=client)
    return p.createMultiBody(mass, col, vis, basePosition=list(position), physicsClientId=client)


def add_floor(client: int) -> int:
    """A floor like the worlds' asphalt (lateral friction 1.0)."""
    floor = add_box(client, (20.0, 20.0, 0.05), (0.0, 0.0, -0.05))
    p.changeDynamics(floor, -1, lateralFriction=1.0, physicsClientId=client)
    return floor


def add_robot_box(client: int) -> int:
    """A box the size of the Warthog standing in for the robot base at the origin."""
    return add_box(client, (0.76, 0.69, 0.415), (0.0, 0.0, 0.415))


@contextmanager
def bare_client(renderer: str = "tiny") -> Iterator[int]:
    c = make_client(renderer)
    try:
        yield c
    finally:
        p.disconnect(c)


def pose(position, rotation=None) -> np.ndarray:
    m = np.eye(4)
    m[:3, 3] = position
    if rotation is not None:
        m[:3, :3] = rotation
    return m
