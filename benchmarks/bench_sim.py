"""Real-time factor of the simulated world: simulated seconds per wall second.

Two scenes, headless (DIRECT):
- driving: the robot alone on the ground with 20 static boxes as walls along its way, driving a
  slalom at 0.5 m/s (the arm holds its stowed pose);
- manipulating: the base still in front of the dock world's pick point, the arm sweeping back and forth
  low over the floor through the 15-item garbage pile (the generated meshes, with wind), and the
  gripper closing and opening;
- resting: the robot still at the dock world's start, the 15-item garbage pile lying at the pick point in
  the realistic profile's gusting wind (timed after 30 s untimed), as it lies while the robot drives or works
  at the drop point; once
  with resting objects put to sleep (config ``rest``, the default) and once without (``resting_awake``).

Each scene runs --repeats times; the table shows the best and the median real-time factor (the best
is the machine's speed, the spread shows how busy it was) and the real-time factor in CPU time (simulated
seconds per CPU second of this process), which a machine shared with other work changes less.

Run: python benchmarks/bench_sim.py [--seconds 30] [--repeats 3] [--scenes driving,manipulating,resting,resting_awake]
[--set KEY=VALUE ...] [--label NAME]. Writes benchmarks/results/bench_sim.json (bench_sim_NAME.json with --label);
--set overrides the config (``sim.physics_hz=120``, say) to compare a variant with the default.
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import numpy as np
import pybullet as p
import report  # benchmarks/report.py, beside this script
from arm_poses import tool_down

from autotrans import config_loading
from autotrans.config import Config
from autotrans.interfaces import JointTrajectory, Pose2D
from autotrans.sim.session import open_session
from autotrans.sim.simulated_robot import SimRobot
from autotrans.sim.world import World

# Resting, ours: the main job's 475 simulated s in 90 s wall need 5.3 overall, and the pile lies untouched most
# of the run.
# Simulated seconds the resting pile lies before the timing starts (untimed).
RESTING_WARM_UP_S = 30.0
TARGETS = {"driving": 20.0, "manipulating": 3.0, "resting": 10.0, "resting_awake": 10.0}


def _walls(world: World, count: int = 20) -> None:
    """Static boxes on both sides of a corridor along +x, 3 m apart."""
    shape = p.createCollisionShape(p.GEOM_BOX, halfExtents=[0.5, 0.1, 0.5], physicsClientId=world.client)
    for i in range(count):
        side = 1 if i % 2 else -1
        p.createMultiBody(
            0.0, shape, basePosition=[1.5 + 1.2 * (i // 2), side * 2.0, 0.5], physicsClientId=world.client
        )


def _timed(world: World, seconds: float, before, after=lambda i: None) -> tuple[float, float]:
    """Wall and CPU time of the world's steps (with the commands sent before each); ``after`` runs untimed."""
    periods = int(round(seconds * world.config.engine.tick_rate_hz))
    total = 0.0
    cpu = 0.0
    for i in range(periods):
        start, start_cpu = time.perf_counter(), time.process_time()
        before(i)
        world.step()
        total += time.perf_counter() - start
        cpu += time.process_time() - start_cpu
        after(i)
    return total, cpu


def bench_driving(config: Config, seconds: float) -> dict[str, float]:
    """Real-time factor while the base drives a slalom between walls."""
    with World(config, seed=0) as world:
        robot = SimRobot(world, Pose2D(0.0, 0.0, 0.0))
        _walls(world)
        world.step_for(0.5)
        control_hz = config.engine.tick_rate_hz

        def command(i: int) -> None:
            robot.base.command_velocity(0.5, 0.3 * np.cos(i / control_hz))  # heading swings +-0.3 rad

        wall, cpu = _timed(world, seconds, command)
        return {
            "simulated_s": seconds,
            "wall_s": wall,
            "rtf": seconds / wall,
            "rtf_cpu": seconds / cpu,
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

        wall, cpu = _timed(world, seconds, command, count)
        return {
            "simulated_s": seconds,
            "wall_s": wall,
            "rtf": seconds / wall,
            "rtf_cpu": seconds / cpu,
            "arm_moves": float(state["next"]),
            "objects": float(len(objects)),
            "periods_with_robot_object_contact": float(contacts["periods"]),
        }


def bench_resting(config: Config, seconds: float) -> dict[str, float]:
    """Real-time factor while the garbage pile lies in the wind at the pick point and the robot stands at the start."""
    with open_session(config, seed=0, object_set="garbage", robot_at="start") as session:
        world = session.world
        objects = list(session.scene.objects.values())
        world.step_for(RESTING_WARM_UP_S)  # the pile has lain a while when the robot is away: the first wakes are past
        started = {body: p.getBasePositionAndOrientation(body, physicsClientId=world.client)[0] for body in objects}
        asleep = {"samples": 0, "asleep": 0}

        def sample(i: int) -> None:
            for body in objects:
                still = p.getBaseVelocity(body, physicsClientId=world.client) == ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
                asleep["samples"] += 1
                asleep["asleep"] += int(still)

        wall, cpu = _timed(world, seconds, lambda i: None, sample)
        moved = [
            float(np.linalg.norm(np.subtract(p.getBasePositionAndOrientation(b, physicsClientId=world.client)[0], s)))
            for b, s in started.items()
        ]
        return {
            "simulated_s": seconds,
            "wall_s": wall,
            "rtf": seconds / wall,
            "rtf_cpu": seconds / cpu,
            "objects": float(len(objects)),
            "asleep_share": asleep["asleep"] / max(asleep["samples"], 1),
            "largest_move_m": max(moved),
        }


def bench_resting_awake(config: Config, seconds: float) -> dict[str, float]:
    """The resting scene with sleeping off (config ``rest.sleeping``): every object simulated every step."""
    return bench_resting(dataclasses.replace(config, rest=dataclasses.replace(config.rest, sleeping=False)), seconds)


def main() -> None:
    """Run both scenes, print the table and write the JSON."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=30.0, help="simulated seconds per scene")
    parser.add_argument("--repeats", type=int, default=3, help="runs per scene")
    parser.add_argument("--scenes", default="driving,manipulating,resting,resting_awake", help="comma-separated")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="config override")
    parser.add_argument("--label", help="write bench_sim_LABEL.json (a variant beside the default)")
    args = parser.parse_args()
    config: Config = config_loading.load(overrides=args.set)
    results = {}
    scenes = (
        ("driving", bench_driving),
        ("manipulating", bench_manipulating),
        ("resting", bench_resting),
        ("resting_awake", bench_resting_awake),
    )
    chosen = args.scenes.split(",")
    for name, bench in (scene for scene in scenes if scene[0] in chosen):
        runs = [bench(config, args.seconds) for _ in range(max(args.repeats, 1))]
        rtfs = [run["rtf"] for run in runs]
        results[name] = {
            **runs[int(np.argmax(rtfs))],
            "rtf_best": max(rtfs),
            "rtf_median": float(np.median(rtfs)),
            "rtf_all": rtfs,
        }
    print(f"{'scene':<14}{'sim s':>8}{'best wall s':>13}{'RTF best':>10}{'RTF median':>12}{'RTF cpu':>9}{'target':>8}")
    for name, row in results.items():
        print(
            f"{name:<14}{row['simulated_s']:>8.1f}{row['wall_s']:>13.2f}{row['rtf_best']:>10.1f}"
            f"{row['rtf_median']:>12.1f}{row['rtf_cpu']:>9.1f}{TARGETS[name]:>8.1f}"
        )
    for name in ("resting", "resting_awake"):
        if name in results:
            row = results[name]
            print(
                f"{name}: objects asleep {100 * row['asleep_share']:.0f} % of the time, largest move "
                f"{1000 * row['largest_move_m']:.1f} mm"
            )
    report.write(
        f"bench_sim_{args.label}" if args.label else "bench_sim",
        {
            "overrides": args.set,
            "pybullet_api": p.getAPIVersion(),
            "physics_hz": config.sim.physics_hz,
            "control_hz": config.engine.tick_rate_hz,
            "solver_iterations": config.sim.solver_iterations,
            "rest": dataclasses.asdict(config.rest),
            "targets_rtf": TARGETS,
            "results": results,
        },
    )


if __name__ == "__main__":
    main()
