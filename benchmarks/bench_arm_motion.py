"""Planning time of arm motions: home to the pre-grasps of seeded floor grasps, without and with an obstacle.

Run: python benchmarks/bench_arm_motion.py [--seed N] [--motions N]
Prints a table and writes benchmarks/results/bench_arm_motion.json.
Target on 2 cores: median planning time <= 50 ms (issue 9, with OMPL).

The grasps are bench_kinematics' synthetic scene: top-ish grasps on ten can-like objects on a floor
patch in front of the robot (a 50 000-point cloud), kept when grasp feasibility finds a
collision-free pre-grasp for them (as SelectGrasp does); the motions avoid that cloud. Each motion
goes from a start to that pre-grasp with the gripper fully open, as ExecuteGrasp moves. Conditions:
"home" starts at the stowed pose; "front" starts at another grasp's pre-grasp (moving between
grasps in the pile); "obstacle" is "front" with a 0.25 m box put where the straight joint move's
hand passes half way, so the straight move collides and RRT-Connect must go around it.
Planning time is wall time: the collision checks, the planner and the time parametrisation.
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import timeit

import numpy as np
import report  # benchmarks/report.py, beside this script
from bench_kinematics import synthetic_scene  # beside this script too: a floor with cans, and grasps on them

from autotrans.config import Config
from autotrans.skills.grasping.feasibility import feasible_grasps
from autotrans.skills.grasping.rank import RankConstants
from autotrans.skills.manipulation import kinematics
from autotrans.skills.manipulation.collision import CollisionScene
from autotrans.skills.manipulation.motion import MotionOutcome, plan_motion


def percentile(values: list[float], q: float) -> float:
    return float(np.percentile(values, q)) if values else float("nan")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--motions", type=int, default=40, help="motions per condition")
    parser.add_argument("--resolution", type=float, default=None, help="motion.check_resolution (rad) to use")
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed)
    config = Config()
    if args.resolution is not None:
        config = dataclasses.replace(
            config, motion=dataclasses.replace(config.motion, check_resolution=args.resolution)
        )
    arm, motion = config.arm, config.motion
    opening = config.gripper.max_width
    home = np.array(arm.home)

    mount = kinematics.base_to_arm(arm)
    results: dict[str, list[dict[str, object]]] = {"home": [], "front": [], "obstacle": []}
    planner_rng = np.random.default_rng(args.seed + 1)
    motions = clouds = 0
    while motions < args.motions:
        cloud, grasps = synthetic_scene(rng)
        scene = CollisionScene.from_config(config, cloud=cloud)
        clouds += 1
        targets = [
            record.q_pregrasp
            for record in feasible_grasps(grasps, scene, 0.0, RankConstants.from_config(config))
            if not scene.in_collision(record.q_pregrasp, opening)
        ]
        for previous, goal in zip(targets[:-1], targets[1:], strict=True):
            if motions == args.motions:
                break
            motions += 1
            for condition, start in (("home", home), ("front", previous), ("obstacle", previous)):
                scene.set_bin(None)
                if condition == "obstacle":
                    middle = (mount @ kinematics.forward((start + goal) / 2.0, arm))[:3, 3]
                    scene.set_bin((middle, (0.25, 0.25, 0.25)))
                    if scene.in_collision(start, opening) or scene.in_collision(goal, opening):
                        continue  # the box would sit on the start or the goal: no motion to measure
                plan = plan_motion(scene, start, goal, opening, motion, arm, planner_rng)
                results[condition].append(
                    {
                        "outcome": plan.outcome.value,
                        "planner": plan.planner,
                        "planning_time": plan.planning_time,
                        "duration": plan.duration,
                        "waypoints": len(plan.path),
                    }
                )
    scene.set_bin(None)
    # One collision check now, beside the planning times: on a loaded machine both grow together.
    check_ms = 1e3 * min(timeit.repeat(lambda: scene.in_collision(home, opening), number=200, repeat=5)) / 200

    rows = []
    summary: dict[str, dict[str, float]] = {}
    everything: list[float] = []
    for condition, runs in results.items():
        times = [float(r["planning_time"]) for r in runs]  # type: ignore[arg-type]
        everything += times
        planned = [r for r in runs if r["outcome"] == MotionOutcome.PLANNED.value]
        rrt = [r for r in runs if r["planner"] == "rrt_connect"]
        durations = [float(r["duration"]) for r in planned]  # type: ignore[arg-type]
        summary[condition] = {
            "motions": len(runs),
            "median_ms": 1e3 * statistics.median(times),
            "p95_ms": 1e3 * percentile(times, 95),
            "success_rate": len(planned) / len(runs),
            "rrt_share": len(rrt) / len(runs),
            "median_trajectory_s": statistics.median(durations) if durations else float("nan"),
        }
        rows.append((condition, summary[condition]))
    overall = {"median_ms": 1e3 * statistics.median(everything), "p95_ms": 1e3 * percentile(everything, 95)}

    header = ("condition", "motions", "median ms", "p95 ms", "success", "RRT share", "traj s")
    print(f"{header[0]:<10} " + " ".join(f"{h:>{max(7, len(h))}}" for h in header[1:]))
    for condition, s in rows:
        print(
            f"{condition:<10} {s['motions']:>7.0f} {s['median_ms']:>9.1f} {s['p95_ms']:>7.1f} "
            f"{100 * s['success_rate']:>6.0f}% {100 * s['rrt_share']:>8.0f}% {s['median_trajectory_s']:>7.2f}"
        )
    overall_line = f"{'all':<10} {len(everything):>7} {overall['median_ms']:>9.1f} {overall['p95_ms']:>7.1f}"
    print(f"{overall_line}   (target median <= 50 ms)")
    print(f"one collision check: {check_ms:.3f} ms (resolution {motion.check_resolution:g} rad)")
    report.write(
        "bench_arm_motion",
        {
            "seed": args.seed,
            "check_resolution": motion.check_resolution,
            "clouds": clouds,
            "conditions": summary,
            "overall": overall,
            "collision_check_ms": check_ms,
            "target_median_ms": 50.0,
            "runs": results,
        },
    )


if __name__ == "__main__":
    main()
