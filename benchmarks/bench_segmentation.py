"""Perception before grasping: self filter, support plane and object clusters on the default world's registered clouds.

Run: python benchmarks/bench_segmentation.py [--seeds N] [--sets bags,garbage,...] [--profile realistic|ideal]
Prints a table and writes benchmarks/results/bench_segmentation.json.

For each object set and seed the robot stands at the pick point (the default world, ``dock``) and the
two fixed cameras' cloud is registered on the picking area, with the arm stowed (``home``) and with
the arm reaching out over the pile (``reaching``, where the cameras see it). Times: the self filter,
and the plane fit with clustering (``segment_objects``), medians over the seeds. Quality, against the
world's ground truth (each point's body, found by casting a ray from its camera through it; allowed in
a benchmark, never in the robot's perception): the share of the objects' points kept as objects, of
the ground's points removed, of the robot's points removed by the self filter, and how many points of
anything else (the bin, the street's walls) were kept as objects.
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import time

import numpy as np
import pybullet as p
import report  # benchmarks/report.py, beside this script

from autotrans.config import Config
from autotrans.interfaces import JointTrajectory, PointCloud
from autotrans.sim.objects import SET_NAMES
from autotrans.sim.session import SimSession, open_session
from autotrans.skills.perception.registration import register_fixed_cameras
from autotrans.skills.perception.segmentation import segment_objects
from autotrans.skills.perception.self_filter import SelfFilter

# The arm stowed, and reaching out with the flange 0.45 m over the pile, tool down (in the fixed cameras' view).
ARM_POSES = {"home": None, "reaching": (0.107, -0.244, 1.635, -2.961, -1.571, -1.463)}
_MAX_RAYS = 16_000


def bodies_seen(session: SimSession, cloud: PointCloud) -> np.ndarray:
    """Ground truth: the body each point lies on (a ray along its camera's line of sight, 5 cm before it to 3 cm
    beyond; from the camera itself a ray grazing the deck's front edge would name the robot); -1 none."""
    base = session.robot.base_matrix()
    points = cloud.points @ base[:3, :3].T + base[:3, 3]
    origins = (cloud.viewpoints @ base[:3, :3].T + base[:3, 3])[cloud.view_index]
    rays = points - origins
    rays /= np.linalg.norm(rays, axis=1, keepdims=True)
    origins, ends = points - 0.05 * rays, points + 0.03 * rays
    hits: list[int] = []
    for start in range(0, len(points), _MAX_RAYS):
        chunk = slice(start, start + _MAX_RAYS)
        batch = p.rayTestBatch(origins[chunk].tolist(), ends[chunk].tolist(), physicsClientId=session.world.client)
        hits.extend(hit[0] for hit in batch)
    return np.array(hits, dtype=int)


def share(mask: np.ndarray, of: np.ndarray) -> float | None:
    """The share of the ``of`` points that ``mask`` marks (None when there are none)."""
    return float(mask[of].mean()) if of.any() else None


def measure(config: Config, object_set: str, seed: int) -> list[dict]:
    rows = []
    with open_session(config, seed, object_set=object_set, robot_at="pick") as session:
        robot = session.robot
        self_filter = SelfFilter.from_config(config)
        for pose_name, pose in ARM_POSES.items():
            if pose is not None:  # the arm moves there through its port, as the robot would
                robot.arm.follow(JointTrajectory(np.array([3.0]), np.array([pose])))
                for _ in range(400):
                    if robot.arm.is_done():
                        break
                    session.world.step()
            joints = robot.arm.joint_state().positions
            opening = robot.gripper.width()
            cloud = register_fixed_cameras(dict(robot.cameras), ["left", "right"], config.registration)
            started = time.perf_counter()
            own = self_filter.robot_mask(cloud.points, joints, opening)
            filter_s = time.perf_counter() - started
            filtered = PointCloud(cloud.points[~own], cloud.frame, cloud.viewpoints, cloud.view_index[~own])
            started = time.perf_counter()
            segmentation = segment_objects(filtered, config.segmentation, np.random.default_rng(seed), 0.0)
            segment_s = time.perf_counter() - started
            truth = bodies_seen(session, cloud)
            kept = np.zeros(len(cloud), dtype=bool)
            kept[np.flatnonzero(~own)[segmentation.indices]] = True
            is_object = np.isin(truth, list(session.scene.objects.values()))
            is_ground = truth == session.world.ground_id
            is_robot = truth == robot.body_id
            rows.append(
                {
                    "set": object_set,
                    "seed": seed,
                    "arm": pose_name,
                    "points": len(cloud),
                    "robot_points": int(is_robot.sum()),
                    "self_filter_ms": filter_s * 1000.0,
                    "segment_ms": segment_s * 1000.0,
                    "clusters": segmentation.cluster_count,
                    "objects_in_view": int(len(np.unique(truth[is_object]))),
                    "object_kept": share(kept, is_object),
                    "ground_removed": share(~kept, is_ground),
                    "robot_removed": share(own, is_robot),
                    "robot_removed_by_filter_or_plane": share(~kept, is_robot),
                    "other_kept": int((kept & ~is_object).sum()),
                }
            )
    return rows


def median(rows: list[dict], key: str) -> float | None:
    values = [row[key] for row in rows if row[key] is not None]
    return statistics.median(values) if values else None


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--sets", default=",".join(SET_NAMES))
    parser.add_argument("--profile", default="realistic", choices=("realistic", "ideal"))
    args = parser.parse_args()
    config = Config()
    config = dataclasses.replace(config, disturbances=dataclasses.replace(config.disturbances, profile=args.profile))
    rows = [row for name in args.sets.split(",") for seed in range(args.seeds) for row in measure(config, name, seed)]
    summary = []
    for name in args.sets.split(","):
        for pose_name in ARM_POSES:
            group = [row for row in rows if row["set"] == name and row["arm"] == pose_name]
            summary.append(
                {
                    "set": name,
                    "arm": pose_name,
                    **{
                        key: median(group, key)
                        for key in (
                            "points",
                            "self_filter_ms",
                            "segment_ms",
                            "clusters",
                            "objects_in_view",
                            "object_kept",
                            "ground_removed",
                            "robot_points",
                            "robot_removed",
                            "other_kept",
                        )
                    },
                    "min_object_kept": min(
                        (r["object_kept"] for r in group if r["object_kept"] is not None), default=None
                    ),
                    "min_ground_removed": min(
                        (r["ground_removed"] for r in group if r["ground_removed"] is not None), default=None
                    ),
                }
            )

    def fmt(value: float | None, pattern: str) -> str:
        return "-" if value is None else format(value, pattern)

    print(f"profile {args.profile}, {args.seeds} seeds per set, medians (min over seeds in brackets)")
    print(
        f"{'set':8} {'arm':9} {'points':>7} {'filter ms':>9} {'segment ms':>10} {'clusters':>8} {'in view':>7} "
        f"{'obj kept':>15} {'ground removed':>17} {'robot pts':>9} {'robot removed':>13} {'other kept':>10}"
    )
    for row in summary:
        print(
            f"{row['set']:8} {row['arm']:9} {fmt(row['points'], '7.0f')} {fmt(row['self_filter_ms'], '9.1f')} "
            f"{fmt(row['segment_ms'], '10.1f')} {fmt(row['clusters'], '8.1f')} {fmt(row['objects_in_view'], '7.1f')} "
            f"{fmt(row['object_kept'], '7.3f')} ({fmt(row['min_object_kept'], '.3f')}) "
            f"{fmt(row['ground_removed'], '8.4f')} ({fmt(row['min_ground_removed'], '.4f')}) "
            f"{fmt(row['robot_points'], '9.0f')} {fmt(row['robot_removed'], '13.4f')} {fmt(row['other_kept'], '10.0f')}"
        )
    report.write(
        "bench_segmentation", {"profile": args.profile, "seeds": args.seeds, "summary": summary, "trials": rows}
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
