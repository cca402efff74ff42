"""The simulated world: one PyBullet client, its clock, the ground, and stepping.

A World owns its own physics client (so several worlds can live in one process) and a simulated
clock that advances only when the world steps. The runner's loop is: tick the tree, then
``world.step()`` once, which runs one control period (physics_hz / engine.tick_rate_hz physics steps).
Every physics step first calls the registered physics callbacks (the robot's controllers, wind,
...) with the step's length, then steps PyBullet.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pybullet as p

from autotrans.config import Config
from autotrans.errors import InputError
from autotrans.randomness import RandomStreams
from autotrans.sim import quiet_native_output
from autotrans.sim.clock import SimClock
from autotrans.sim.frames import pose_to_matrix
from autotrans.sim.sensors import forget_renderer, prepare_renderer
from autotrans.sim.worlds import make_ground


@dataclass(frozen=True)
class Contact:
    """One ground-truth contact point between two bodies (PyBullet's getContactPoints, named).

    Attributes:
        body_a: first body id.
        body_b: second body id.
        link_a: link index on ``body_a`` (-1 is the base link).
        link_b: link index on ``body_b``.
        position_on_a: (3,) contact point on A, world frame.
        position_on_b: (3,) contact point on B, world frame.
        normal_on_b: (3,) unit normal on B, pointing from B toward A.
        distance: signed separation (negative when penetrating), metres.
        normal_force: normal force applied during the last step, newtons.
    """

    body_a: int
    body_b: int
    link_a: int
    link_b: int
    position_on_a: np.ndarray
    position_on_b: np.ndarray
    normal_on_b: np.ndarray
    distance: float
    normal_force: float


class World:
    """A PyBullet world with its own client, clock and seeded random streams.

    Args:
        config: the run's configuration (the ``sim`` section sets stepping and contact).
        seed: the seed every random stream of this world derives from.
        gui: open PyBullet's window instead of running headless.

    Raises:
        InputError: when the control rate ``engine.tick_rate_hz`` does not divide ``sim.physics_hz``, or
            the renderer asked for cannot be loaded. The physics client is disconnected again when making
            the world fails after connecting.
    """

    def __init__(self, config: Config, seed: int, gui: bool = False) -> None:
        sim = config.sim
        control_hz = config.engine.tick_rate_hz
        ratio = sim.physics_hz / control_hz
        if abs(ratio - round(ratio)) > 1e-9:
            raise InputError(
                f"config: engine.tick_rate_hz = {control_hz:g} (the control rate) does not divide "
                f"sim.physics_hz = {sim.physics_hz:g}; choose a divisor such as 40"
            )
        self.config = config
        self.seed = int(seed)
        self.substeps = int(round(ratio))
        self.dt = 1.0 / sim.physics_hz
        if gui and sys.platform.startswith("linux") and not os.environ.get("DISPLAY"):
            # PyBullet's window would end the whole process on a missing X server; refuse first.
            raise InputError("--gui needs a display, and DISPLAY is not set; run without --gui, or under xvfb-run")
        self.clock = SimClock(sim.physics_hz)
        #: Set by the SimRobot built in this world: one robot per world.
        self.has_robot = False
        self._callbacks: list[Callable[[float], None]] = []
        self._streams = RandomStreams(self.seed)
        self.client: int = p.connect(p.GUI if gui else p.DIRECT)
        if self.client < 0:
            raise InputError("--gui: PyBullet cannot open its window here (no display?); run without --gui")
        try:
            p.resetSimulation(physicsClientId=self.client)
            # The renderer must be chosen before any body exists: EGL only draws bodies made after it loads.
            camera = config.camera
            self.renderer = prepare_renderer(
                self.client, camera.renderer, camera.width * camera.height, camera.egl_min_pixels
            )
            if gui:
                p.configureDebugVisualizer(p.COV_ENABLE_GUI, 0, physicsClientId=self.client)
            self._solver_iterations = sim.solver_iterations
            p.setPhysicsEngineParameter(
                fixedTimeStep=self.dt,
                numSolverIterations=sim.solver_iterations,
                deterministicOverlappingPairs=1,
                physicsClientId=self.client,
            )
            p.setGravity(0.0, 0.0, -sim.gravity, physicsClientId=self.client)
            self.ground_id = make_ground(self.client, sim.ground_friction)
        except BaseException:
            # Whatever fails after connect (an EGL plugin that does not load, say) must not leak the client.
            self.close()
            raise

    def set_solver_iterations(self, iterations: int) -> None:
        """Run the constraint solver ``iterations`` times per step from now on (the gripper's grip needs more)."""
        if iterations != self._solver_iterations:
            p.setPhysicsEngineParameter(numSolverIterations=iterations, physicsClientId=self.client)
            self._solver_iterations = iterations

    def set_ground_friction(self, friction: float) -> None:
        """Give the ground another friction coefficient (a world file's ``ground.friction``, say)."""
        p.changeDynamics(self.ground_id, -1, lateralFriction=friction, physicsClientId=self.client)

    # ------------------------------------------------------------------ randomness

    def rng(self, name: str) -> np.random.Generator:
        """The random stream called ``name``: independent of every other name, and fixed by the seed.

        Asking twice for the same name returns the same generator, which continues its stream.
        """
        return self._streams(name)

    # ------------------------------------------------------------------ stepping

    def add_physics_callback(self, fn: Callable[[float], None]) -> None:
        """Call ``fn(dt)`` before every physics step, after the callbacks registered earlier."""
        self._callbacks.append(fn)

    def physics_step(self) -> None:
        """One physics step: the callbacks, then PyBullet."""
        for fn in self._callbacks:
            fn(self.dt)
        p.stepSimulation(physicsClientId=self.client)
        self.clock._advance()

    def step(self) -> None:
        """One control period: ``physics_hz / engine.tick_rate_hz`` physics steps."""
        for _ in range(self.substeps):
            self.physics_step()

    def step_for(self, seconds: float) -> None:
        """Step whole control periods until at least ``seconds`` of simulated time have passed."""
        periods = int(np.ceil(seconds / (self.substeps * self.dt) - 1e-9))
        for _ in range(max(periods, 0)):
            self.step()

    # ------------------------------------------------------------------ ground truth

    def contacts(self, body_a: int, body_b: int | None = None) -> list[Contact]:
        """Ground-truth contact points of ``body_a`` (with ``body_b`` only, when given) after the last step."""
        if body_b is None:
            raw = p.getContactPoints(bodyA=body_a, physicsClientId=self.client)
        else:
            raw = p.getContactPoints(bodyA=body_a, bodyB=body_b, physicsClientId=self.client)
        return [
            Contact(c[1], c[2], c[3], c[4], np.array(c[5]), np.array(c[6]), np.array(c[7]), c[8], c[9]) for c in raw
        ]

    def body_pose(self, body_id: int) -> np.ndarray:
        """The 4x4 world pose of a body's base frame."""
        position, quaternion = p.getBasePositionAndOrientation(body_id, physicsClientId=self.client)
        return pose_to_matrix(position, quaternion)

    # ------------------------------------------------------------------ lifetime

    def close(self) -> None:
        """Disconnect the physics client; the world is unusable afterwards."""
        if self.client >= 0:
            with quiet_native_output():  # the EGL plugin says goodbye on stdout
                p.disconnect(physicsClientId=self.client)
            forget_renderer(self.client)
            self.client = -1

    def __enter__(self) -> World:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()
