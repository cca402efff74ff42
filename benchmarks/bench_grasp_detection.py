"""Per-stage wall time of grasp detection on table_mug.pcd and on a 100 000-point synthetic camera cloud.

Run: python benchmarks/bench_grasp_detection.py [--repeats N]
Prints a table (median seconds per stage over the repeats) and writes
benchmarks/results/bench_grasp_detection.json with the machine it ran on. The
``detection_and_scoring`` column is frames + hand search + scoring + NMS (everything after the cloud
is thinned and its normals are estimated); ``total`` is the whole call.
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
from pathlib import Path

import numpy as np
import report  # benchmarks/report.py, beside this script
import scipy

from autotrans.config import Config
from autotrans.interfaces import PointCloud
from autotrans.skills.grasping.detector import STAGES, detect_grasps
from autotrans.skills.perception import synthetic as grasp_scenes
from autotrans.skills.perception.cloud_io import read_cloud

REPO = Path(__file__).resolve().parents[1]
DATA = REPO / ".." / "shared" / "data" / "table_mug.pcd"


def synthetic_d415_cloud() -> PointCloud:
    """The robot's left fixed camera (config positions), 424 x 240 depth at 65 degrees: 101 760 points
    of floor with a few box- and can-sized objects around the camera target."""
    robot = Config().robot
    shapes = [
        grasp_scenes.Box((1.30, -0.05, 0.0), (1.36, 0.02, 0.08)),
        grasp_scenes.Box((1.20, 0.20, 0.0), (1.30, 0.24, 0.05)),
        grasp_scenes.Cylinder((1.45, 0.12), 0.033, 0.12),
        grasp_scenes.Cylinder((1.15, -0.15), 0.04, 0.07),
    ]
    return grasp_scenes.render(
        robot.left_camera_position,
        robot.camera_target,
        shapes,
        width=424,
        height=240,
        fov_deg=65.0,
        noise=0.001,
        rng=np.random.default_rng(0),
    )


def run(cloud: PointCloud, config: Config, repeats: int) -> dict:
    runs = [detect_grasps(cloud, config.grasping, config.gripper, np.random.default_rng(i)) for i in range(repeats)]
    stages = {s: statistics.median(r.timings[s] for r in runs) for s in (*STAGES, "total")}
    stages["detection_and_scoring"] = statistics.median(
        r.timings["frames"] + r.timings["hand_search"] + r.timings["scoring"] + r.timings["nms"] for r in runs
    )
    counts = runs[0].counts
    return {
        "points": len(cloud),
        "processed_points": counts["processed_points"],
        "median_s": stages,
        "candidates_total": [r.candidates_total for r in runs],
        "returned": counts["returned"],
        "full_antipodal": counts["full_antipodal"],
        "half_antipodal": counts["half_antipodal"],
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    exact = Config()
    grouped = dataclasses.replace(exact, grasping=dataclasses.replace(exact.grasping, normals_support_voxel=0.01))
    clouds = {"synthetic_d415_101760": synthetic_d415_cloud()}
    if DATA.exists():
        clouds = {"table_mug.pcd": read_cloud(DATA), **clouds}
    else:
        print(f"note: {DATA} not present; table_mug.pcd skipped")
    detect_grasps(clouds[next(iter(clouds))], exact.grasping, exact.gripper, np.random.default_rng(0))  # warm up
    results = {}
    for name, cloud in clouds.items():
        for label, config in (("exact normals", exact), ("normals in 1 cm cells", grouped)):
            results[f"{name} / {label}"] = run(cloud, config, args.repeats)

    columns = (*STAGES, "total", "detection_and_scoring")
    print(
        f"{'cloud / normals':46s} {'pts':>7s} {'voxels':>7s} "
        + " ".join(f"{c[:11]:>11s}" for c in columns)
        + f" {'cands':>6s}"
    )
    for name, r in results.items():
        print(
            f"{name:46s} {r['points']:7d} {r['processed_points']:7d} "
            + " ".join(f"{r['median_s'][c]:11.3f}" for c in columns)
            + f" {int(np.median(r['candidates_total'])):6d}"
        )
    report.write(
        "bench_grasp_detection",
        {
            "numpy": np.__version__,
            "scipy": scipy.__version__,
            "repeats": args.repeats,
            "seconds": "median wall time per stage",
            "results": results,
        },
    )


if __name__ == "__main__":
    main()
