"""Real-time factor of the simulated world: simulated seconds per wall second.

Two scenes, headless (DIRECT):
- driving: the robot alone on the ground with 20 static boxes as walls along its way, driving a
  slalom at 0.5 m/s (the arm holds its stowed pose);
- manipulating: the base still, the arm moving back and forth between two poses over the floor in
  front and the gripper closing and opening, next to 15 small dynamic primitive objects.

Run: python benchmarks/bench_sim.py [--seconds 30]
Writes benchmarks/results/bench_sim.json.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from pathlib import Path

import numpy as np
import pybullet as p

from autotrans.config import Config
from autotrans.robot import JointTrajectory, Pose2D
from autotrans.sim.world import World

RESULTS = Path(__file__).resolve().parent / "results" / "bench_sim.json"
TARGETS = {"driving": 20.0, "manipulating": 3.0}


def _walls(world: World, count: int = 20) -> None:
    """Static boxes on both sides of a corridor along +x, 3 m apart."""
    shape = p.createCollisionShape(p.GEOM_BOX, halfExtents=[0.5, 0.1, 0.5], physicsClientId=world.client)
    for i in range(count):
        side = 1 if i % 2 else -1
        p.createMultiBody(0.0, shape, basePosition=[1.5 + 1.2 * (i // 2), side * 2.0, 0.5],
                          physicsClientId=world.client)


def _objects(world: World, rng: np.random.Generator, count: int = 15) -> None:
    """Small dynamic boxes, cylinders and spheres scattered on the floor in front of the robot."""
    client = world.client
    for i in range(count):
        kind = i % 3
        if kind == 0:
            shape = p.createCollisionShape(p.GEOM_BOX, halfExtents=list(rng.uniform(0.02, 0.05, 3)),
                                           physicsClientId=client)
        elif kind == 1:
            shape = p.createCollisionShape(p.GEOM_CYLINDER, radius=float(rng.uniform(0.02, 0.04)),
                                           height=float(rng.uniform(0.05, 0.15)), physicsClientId=client)
        else:
            shape = p.createCollisionShape(p.GEOM_SPHERE, radius=float(rng.uniform(0.02, 0.04)),
                                           physicsClientId=client)
        x, y = rng.uniform(0.95, 1.6), rng.uniform(-0.5, 0.5)
        body = p.createMultiBody(float(rng.uniform(0.05, 0.4)), shape, basePosition=[x, y, 0.1],
                                 physicsClientId=client)
        p.changeDynamics(body, -1, lateralFriction=0.6, physicsClientId=client)


def _timed(world: World, seconds: float, each_period) -> float:
    periods = int(round(seconds * world.config.sim.control_hz))
    start = time.perf_counter()
    for i in range(periods):
        each_period(i)
        world.step()
    return time.perf_counter() - start


def bench_driving(config: Config, seconds: float) -> dict[str, float]:
    """Real-time factor while the base drives a slalom between walls."""
    with World(config, seed=0) as world:
        robot = world.spawn_robot(Pose2D(0.0, 0.0, 0.0))
        _walls(world)
        world.step_for(0.5)
        control_hz = config.sim.control_hz

        def command(i: int) -> None:
            robot.base.command_velocity(0.5, 0.3 * np.cos(i / control_hz))  # heading swings +-0.3 rad

        wall = _timed(world, seconds, command)
        return {"simulated_s": seconds, "wall_s": wall, "rtf": seconds / wall,
                "collisions": float(robot.collision_count)}


def bench_manipulating(config: Config, seconds: float) -> dict[str, float]:
    """Real-time factor while the arm moves and the gripper cycles next to 15 dynamic objects."""
    with World(config, seed=0) as world:
        robot = world.spawn_robot(Pose2D(0.0, 0.0, 0.0))
        _objects(world, world.rng("bench"))
        world.step_for(0.5)
        poses = [np.array([0.3, -0.6, 1.9, -2.87, -1.5708, 0.0]), np.array([-0.3, -0.3, 1.7, -2.97, -1.5708, 0.5])]
        state = {"next": 0}

        def command(i: int) -> None:
            if robot.arm.is_done():
                robot.arm.follow(JointTrajectory([1.5], [poses[state["next"] % 2]]))
                state["next"] += 1
            if robot.gripper.is_done():
                if robot.gripper.width() > 0.04:
                    robot.gripper.close(60.0)
                else:
                    robot.gripper.open()

        wall = _timed(world, seconds, command)
        return {"simulated_s": seconds, "wall_s": wall, "rtf": seconds / wall, "arm_moves": float(state["next"])}


def main() -> None:
    """Run both scenes, print the table and write the JSON."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=30.0, help="simulated seconds per scene")
    args = parser.parse_args()
    config = Config()
    results = {"driving": bench_driving(config, args.seconds),
               "manipulating": bench_manipulating(config, args.seconds)}
    print(f"{'scene':<14}{'sim s':>8}{'wall s':>9}{'RTF':>8}{'target':>8}")
    for name, row in results.items():
        print(f"{name:<14}{row['simulated_s']:>8.1f}{row['wall_s']:>9.2f}{row['rtf']:>8.1f}{TARGETS[name]:>8.1f}")
    report = {
        "machine": {"platform": platform.platform(), "python": platform.python_version(), "cpu_count": os.cpu_count(),
                    "pybullet_api": p.getAPIVersion()},
        "physics_hz": config.sim.physics_hz, "control_hz": config.sim.control_hz,
        "solver_iterations": config.sim.solver_iterations, "targets_rtf": TARGETS, "results": results,
    }
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    temporary = RESULTS.with_suffix(".json.tmp")
    temporary.write_text(json.dumps(report, indent=2) + "\n", encoding="utf-8")
    os.replace(temporary, RESULTS)
    print(f"wrote {RESULTS}")


if __name__ == "__main__":
    main()
