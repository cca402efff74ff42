"""Grasp detection on simulated clouds: per-stage times, and AP@50 against the generated object meshes.

For each object set and seed: the dock world's pile at the pick point, the robot in front of it;
the two fixed cameras' clouds merged in the base frame (the paper's floor-pick registration) and the
hand-eye camera's cloud from above the pile. Grasps are detected on each, and the top 50 (in the
detector's order) are scored against the true meshes at their true poses with the graspnet-style
force-closure test (autotrans.skills.grasping.quality); AP is the mean precision over k = 1..50 and
mu = 0.2..1.2. The baseline in the same run is the same 50 grasps in random order (mean of 20
shuffles): the gap between the two is what the score's ranking adds.

Run: python benchmarks/bench_grasp_quality.py [--sets garbage fruits tools bags] [--seeds 0 1]
Writes benchmarks/results/bench_grasp_quality.json.
"""

from __future__ import annotations

import argparse
import statistics

import numpy as np
import report  # benchmarks/report.py, beside this script
import trimesh
from arm_poses import tool_down

from autotrans.config import Config
from autotrans.interfaces import JointTrajectory
from autotrans.sim.objects import OBJECT_SETS
from autotrans.sim.session import SimSession, open_session
from autotrans.skills.grasping.detector import STAGES, detect_grasps
from autotrans.skills.grasping.quality import MeshScene, average_precision, evaluate_grasps
from autotrans.skills.perception.pointcloud import crop_box, merge

# The picking area in the base frame: the floor in front of the robot around the pile.
AREA_LO, AREA_HI = (0.8, -0.8, -0.05), (2.2, 0.8, 1.0)


def meshes_in_base(session: SimSession) -> list[trimesh.Trimesh]:
    """Every pile object's mesh at its true pose, in the robot base frame."""
    to_base = np.linalg.inv(session.robot.base_matrix())
    meshes = []
    for name, spec in session.scene.specs.items():
        mesh = trimesh.load(spec.mesh, force="mesh", process=False)
        mesh.apply_transform(to_base @ session.scene.object_pose(name))
        meshes.append(mesh)
    return meshes


def evaluate(cloud, config: Config, meshes: MeshScene, seed: int) -> dict:
    result = detect_grasps(cloud, config.grasping, config.gripper, np.random.default_rng(seed))
    top = result.grasps[: config.quality.top_k]
    qualities = evaluate_grasps(top, meshes, config.gripper, floor_z=0.0, config=config.quality)
    ap = average_precision(qualities, top_k=config.quality.top_k)
    rng = np.random.default_rng(1000 + seed)
    shuffled = (
        [
            average_precision([qualities[i] for i in rng.permutation(len(qualities))], top_k=config.quality.top_k).ap
            for _ in range(20)
        ]
        if qualities
        else [0.0]
    )
    return {
        "points": len(cloud),
        "candidates": result.candidates_total,
        "grasps": len(top),
        "timings_s": {stage: result.timings.get(stage, 0.0) for stage in (*STAGES, "total")},
        "ap": ap.ap,
        "ap04": ap.ap04,
        "ap08": ap.ap08,
        "ap_random_order": float(np.mean(shuffled)),
        "force_closure_at_0.8": sum(q.positive(0.8) for q in qualities),
    }


def bench(object_set: str, seed: int, config: Config) -> dict[str, dict]:
    with open_session(config, seed, object_set=object_set, robot_at="pick") as session:
        session.world.step_for(1.0)
        meshes = MeshScene(meshes_in_base(session))
        cameras = session.robot.cameras
        fixed = crop_box(merge([cameras["left"].capture("base"), cameras["right"].capture("base")]), AREA_LO, AREA_HI)
        rows = {"fixed cameras": evaluate(fixed, config, meshes, seed)}
        # The hand 0.75 m above the pile's centre, the tool axis (and the hand camera) down.
        target = tool_down(config, (config.robot.camera_target[0], 0.0, 0.75))
        session.robot.arm.follow(JointTrajectory([4.0], [target]))
        session.world.step_for(4.5)
        # The hand-eye view is taken with the objects where they are now (the arm may have nudged none).
        meshes = MeshScene(meshes_in_base(session))
        hand = crop_box(cameras["hand"].capture("base"), AREA_LO, AREA_HI)
        rows["hand-eye camera"] = evaluate(hand, config, meshes, seed)
        return rows


def main() -> None:
    """Run every set and seed, print the table and write the JSON."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sets", nargs="+", default=list(OBJECT_SETS), choices=list(OBJECT_SETS))
    parser.add_argument("--seeds", nargs="+", type=int, default=[0, 1])
    args = parser.parse_args()
    config = Config()
    results = []
    header = (
        f"{'set':<8}{'seed':>5} {'view':<16}{'points':>8}{'cands':>7}{'normals':>8}{'search':>8}"
        f"{'score':>7}{'total s':>8}{'AP':>7}{'AP0.4':>7}{'AP0.8':>7}{'AP rnd':>7}"
    )
    print(header)
    for object_set in args.sets:
        for seed in args.seeds:
            for view, row in bench(object_set, seed, config).items():
                results.append({"set": object_set, "seed": seed, "view": view, **row})
                t = row["timings_s"]
                print(
                    f"{object_set:<8}{seed:>5} {view:<16}{row['points']:>8}{row['candidates']:>7}"
                    f"{t['normals']:>8.3f}{t['hand_search']:>8.3f}{t['scoring']:>7.3f}{t['total']:>8.3f}"
                    f"{row['ap']:>7.3f}{row['ap04']:>7.3f}{row['ap08']:>7.3f}{row['ap_random_order']:>7.3f}"
                )
    for view in ("fixed cameras", "hand-eye camera"):
        rows = [r for r in results if r["view"] == view]
        if rows:
            print(
                f"mean over {len(rows)} scenes, {view}: AP {statistics.mean(r['ap'] for r in rows):.3f} "
                f"(random order {statistics.mean(r['ap_random_order'] for r in rows):.3f}), "
                f"total time {statistics.mean(r['timings_s']['total'] for r in rows):.3f} s"
            )
    report.write("bench_grasp_quality", {"camera": [config.camera.width, config.camera.height], "results": results})


if __name__ == "__main__":
    main()
