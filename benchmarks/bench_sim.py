"""Real-time factor of the simulated world: simulated seconds per wall second.

Two scenes, headless (DIRECT):
- driving: the robot alone on the ground with 20 static boxes as walls along its way, driving a
  slalom at 0.5 m/s (the arm holds its stowed pose);
- manipulating: the base still, the arm sweeping back and forth low over the floor in front, through
  15 small dynamic primitive objects, and the gripper closing and opening.

Each scene runs --repeats times; the table shows the best and the median real-time factor (the best
is the machine's speed, the spread shows how busy it was).

Run: python benchmarks/bench_sim.py [--seconds 30] [--repeats 3]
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


def _objects(world: World, rng: np.random.Generator, count: int = 15) -> list[int]:
    """Small dynamic boxes, cylinders and spheres scattered on the floor in front of the robot."""
    client = world.client
    bodies = []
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
        bodies.append(body)
    return bodies


def _timed(world: World, seconds: float, before, after=lambda i: None) -> float:
    """Wall time of the world's steps (with the commands sent before each); ``after`` runs untimed."""
    periods = int(round(seconds * world.config.engine.tick_rate_hz))
    total = 0.0
    for i in range(periods):
        start = time.perf_counter()
        before(i)
        world.step()
        total += time.perf_counter() - start
        after(i)
    return total


def bench_driving(config: Config, seconds: float) -> dict[str, float]:
    """Real-time factor while the base drives a slalom between walls."""
    with World(config, seed=0) as world:
        robot = world.spawn_robot(Pose2D(0.0, 0.0, 0.0))
        _walls(world)
        world.step_for(0.5)
        control_hz = config.engine.tick_rate_hz

        def command(i: int) -> None:
            robot.base.command_velocity(0.5, 0.3 * np.cos(i / control_hz))  # heading swings +-0.3 rad

        wall = _timed(world, seconds, command)
        return {"simulated_s": seconds, "wall_s": wall, "rtf": seconds / wall,
                "collisions": float(robot.collision_count)}


def bench_manipulating(config: Config, seconds: float) -> dict[str, float]:
    """Real-time factor while the arm moves and the gripper cycles next to 15 dynamic objects."""
    with World(config, seed=0) as world:
        robot = world.spawn_robot(Pose2D(0.0, 0.0, 0.0))
        objects = _objects(world, world.rng("bench"))
        world.step_for(0.5)
        # Hand pointing down, fingertips 6 cm above the floor at (1.1, 0.3) and (1.4, -0.3) in the base frame
        # (solved offline on the DH chain): the sweep between them runs through the objects.
        poses = [np.array([0.224, 0.131, 1.598, -3.3, -1.571, 1.794]),
                 np.array([-0.506, 0.177, 1.042, -2.79, -1.571, 1.065])]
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

        contacts = {"periods": 0}

        def count(i: int) -> None:
            touching = any(p.getContactPoints(robot.body_id, body, physicsClientId=world.client) for body in objects)
            contacts["periods"] += int(touching)

        wall = _timed(world, seconds, command, count)
        return {"simulated_s": seconds, "wall_s": wall, "rtf": seconds / wall, "arm_moves": float(state["next"]),
                "periods_with_robot_object_contact": float(contacts["periods"])}


def main() -> None:
    """Run both scenes, print the table and write the JSON."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=30.0, help="simulated seconds per scene")
    parser.add_argument("--repeats", type=int, default=3, help="runs per scene")
    args = parser.parse_args()
    config = Config()
    results = {}
    for name, bench in (("driving", bench_driving), ("manipulating", bench_manipulating)):
        runs = [bench(config, args.seconds) for _ in range(max(args.repeats, 1))]
        rtfs = [run["rtf"] for run in runs]
        results[name] = {**runs[int(np.argmax(rtfs))], "rtf_best": max(rtfs), "rtf_median": float(np.median(rtfs)),
                         "rtf_all": rtfs}
    print(f"{'scene':<14}{'sim s':>8}{'best wall s':>13}{'RTF best':>10}{'RTF median':>12}{'target':>8}")
    for name, row in results.items():
        print(f"{name:<14}{row['simulated_s']:>8.1f}{row['wall_s']:>13.2f}{row['rtf_best']:>10.1f}"
              f"{row['rtf_median']:>12.1f}{TARGETS[name]:>8.1f}")
    report = {
        "load_average": os.getloadavg(),
        "machine": {"platform": platform.platform(), "python": platform.python_version(), "cpu_count": os.cpu_count(),
                    "pybullet_api": p.getAPIVersion()},
        "physics_hz": config.sim.physics_hz, "control_hz": config.engine.tick_rate_hz,
        "solver_iterations": config.sim.solver_iterations, "targets_rtf": TARGETS, "results": results,
    }
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    temporary = RESULTS.with_suffix(".json.tmp")
    temporary.write_text(json.dumps(report, indent=2) + "\n", encoding="utf-8")
    os.replace(temporary, RESULTS)
    print(f"wrote {RESULTS}")


if __name__ == "__main__":
    main()
