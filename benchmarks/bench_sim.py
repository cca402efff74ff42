"""Real-time factor of the simulated world: simulated seconds per wall second.

Two scenes, headless (DIRECT):
- driving: the robot alone on the ground with 20 static boxes as walls along its way, driving a
  slalom at 0.5 m/s (the arm holds its stowed pose);
- manipulating: the base still in front of the dock world's pick point, the arm sweeping back and forth
  low over the floor through the 15-item garbage pile (the generated meshes, with wind), and the
  gripper closing and opening.

Each scene runs --repeats times; the table shows the best and the median real-time factor (the best
is the machine's speed, the spread shows how busy it was).

Run: python benchmarks/bench_sim.py [--seconds 30] [--repeats 3]
Writes benchmarks/results/bench_sim.json.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import pybullet as p
import report  # benchmarks/report.py, beside this script
from arm_poses import tool_down

from autotrans.config import Config
from autotrans.interfaces import JointTrajectory, Pose2D
from autotrans.sim.session import open_session
from autotrans.sim.simulated_robot import SimRobot
from autotrans.sim.world import World

TARGETS = {"driving": 20.0, "manipulating": 3.0}


def _walls(world: World, count: int = 20) -> None:
    """Static boxes on both sides of a corridor along +x, 3 m apart."""
    shape = p.createCollisionShape(p.GEOM_BOX, halfExtents=[0.5, 0.1, 0.5], physicsClientId=world.client)
    for i in range(count):
        side = 1 if i % 2 else -1
        p.createMultiBody(
            0.0, shape, basePosition=[1.5 + 1.2 * (i // 2), side * 2.0, 0.5], physicsClientId=world.client
        )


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
        robot = SimRobot(world, Pose2D(0.0, 0.0, 0.0))
        _walls(world)
        world.step_for(0.5)
        control_hz = config.engine.tick_rate_hz

        def command(i: int) -> None:
            robot.base.command_velocity(0.5, 0.3 * np.cos(i / control_hz))  # heading swings +-0.3 rad

        wall = _timed(world, seconds, command)
        return {
            "simulated_s": seconds,
            "wall_s": wall,
            "rtf": seconds / wall,
            "collisions": float(robot.collision_count),
        }


def bench_manipulating(config: Config, seconds: float) -> dict[str, float]:
    """Real-time factor while the arm sweeps through the 15-item garbage pile and the gripper cycles."""
    with open_session(config, seed=0, object_set="garbage", robot_at="pick") as session:
        world, robot = session.world, session.robot
        objects = list(session.scene.objects.values())
        world.step_for(0.5)
        # Hand down, fingertips 2 cm above the floor, sweeping across the pile (1.35 m ahead of the base centre).
        height = config.gripper.hand_depth + 0.02
        reach = height + config.gripper.palm_offset
        poses = [tool_down(config, (1.25, 0.25, reach)), tool_down(config, (1.45, -0.25, reach))]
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
        return {
            "simulated_s": seconds,
            "wall_s": wall,
            "rtf": seconds / wall,
            "arm_moves": float(state["next"]),
            "objects": float(len(objects)),
            "periods_with_robot_object_contact": float(contacts["periods"]),
        }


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
        results[name] = {
            **runs[int(np.argmax(rtfs))],
            "rtf_best": max(rtfs),
            "rtf_median": float(np.median(rtfs)),
            "rtf_all": rtfs,
        }
    print(f"{'scene':<14}{'sim s':>8}{'best wall s':>13}{'RTF best':>10}{'RTF median':>12}{'target':>8}")
    for name, row in results.items():
        print(
            f"{name:<14}{row['simulated_s']:>8.1f}{row['wall_s']:>13.2f}{row['rtf_best']:>10.1f}"
            f"{row['rtf_median']:>12.1f}{TARGETS[name]:>8.1f}"
        )
    report.write(
        "bench_sim",
        {
            "pybullet_api": p.getAPIVersion(),
            "physics_hz": config.sim.physics_hz,
            "control_hz": config.engine.tick_rate_hz,
            "solver_iterations": config.sim.solver_iterations,
            "targets_rtf": TARGETS,
            "results": results,
        },
    )


if __name__ == "__main__":
    main()
