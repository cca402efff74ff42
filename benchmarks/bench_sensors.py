"""Sensor speed: both fixed depth cameras together, the hand-eye camera, and one lidar scan, on the dock world.

Run: python benchmarks/bench_sensors.py [--repeats N]
Prints a table and writes benchmarks/results/bench_sensors.json. Target on 2 cores: both fixed
cameras <= 60 ms at the default resolution.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import statistics
import time

import numpy as np
import pybullet as p
import report  # benchmarks/report.py, beside this script

from autotrans.config import Config
from autotrans.sim.frames import planar_matrix
from autotrans.sim.scene import build_scene
from autotrans.sim.sensors import SimDepthCamera, SimLidar, look_at, prepare_renderer
from autotrans.sim.session import open_session
from autotrans.sim.worlds import load_world

RESOLUTIONS = [
    ("default", None),
    ("424x240", (424, 240)),
    ("640x360", (640, 360)),
    ("640x480", (640, 480)),
    ("1280x720", (1280, 720)),
]


def timed(fn, repeats: int) -> float:
    """Median wall time in ms; the fastest run goes into `best` so a loaded machine can be told apart."""
    samples = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        samples.append(time.perf_counter() - start)
    timed.best = min(samples) * 1000.0
    return statistics.median(samples) * 1000.0


def make_client(renderer: str) -> tuple[int, str, object, np.ndarray]:
    config = Config()
    client = p.connect(p.DIRECT)
    got = prepare_renderer(client, renderer)
    p.setGravity(0, 0, -9.81, physicsClientId=client)
    world = load_world("dock")
    scene = build_scene(client, world, "garbage", 0)
    # A box standing in for the robot, 1.35 m behind the pile, facing it.
    base = planar_matrix(scene.pick[0] - 1.35, scene.pick[1], 0.0)
    half = [s / 2 for s in config.robot.base_size]
    col = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=client)
    vis = p.createVisualShape(p.GEOM_BOX, halfExtents=half, physicsClientId=client)
    robot = p.createMultiBody(0, col, vis, basePosition=[base[0, 3], base[1, 3], half[2]], physicsClientId=client)
    return client, got, robot, base


def cameras(client, robot, base, config: Config, size):
    camera = config.camera if size is None else dataclasses.replace(config.camera, width=size[0], height=size[1])
    target = base[:3, :3] @ np.array(config.robot.camera_target) + base[:3, 3]
    fixed = []
    for name, position in (("left", config.robot.left_camera_position), ("right", config.robot.right_camera_position)):
        world_pos = base[:3, :3] @ np.array(position) + base[:3, 3]
        pose = look_at(world_pos, target)
        fixed.append(
            SimDepthCamera(name, client, lambda pose=pose: pose, lambda: base, camera, np.random.default_rng(0))
        )
    hand_pose = look_at(
        base[:3, 3] + np.array([1.3, 0.0, 0.7]), base[:3, 3] + np.array([1.35, 0.0, 0.0]), up=np.array([1.0, 0.0, 0.0])
    )
    hand = SimDepthCamera("hand", client, lambda: hand_pose, lambda: base, camera, np.random.default_rng(0))
    return fixed, hand, camera


def session_row(config: Config, repeats: int) -> dict:
    """The cameras as a trial uses them: the World's renderer choice, the real robot in the dock world."""
    with open_session(config, seed=0, object_set="garbage", robot_at="pick") as session:
        cameras = session.robot.cameras
        fixed = [cameras["left"], cameras["right"]]
        for _ in range(3):
            for cam in cameras.values():
                cam.capture("base")
        both = timed(lambda: [cam.capture("base") for cam in fixed], repeats)
        return {
            "renderer": session.world.renderer,
            "fixed_pair_ms": round(both, 1),
            "fixed_pair_best_ms": round(timed.best, 1),
            "hand_ms": round(timed(lambda: cameras["hand"].capture("base"), repeats), 1),
        }


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=15)
    args = parser.parse_args()
    config = Config()
    load_before = os.getloadavg()
    rows = []
    for renderer in ("egl", "tiny"):
        try:
            client, got, robot, base = make_client(renderer)
        except Exception as error:  # noqa: BLE001 - report a renderer that does not load and go on
            print(f"{renderer}: not available ({error})")
            continue
        for label, size in RESOLUTIONS:
            fixed, hand, camera = cameras(client, robot, base, config, size)
            for _ in range(3):  # EGL's first frames at a new size are slow (context and buffer set-up)
                for cam in (*fixed, hand):
                    cam.capture("base")
            both = timed(lambda fixed=fixed: [cam.capture("base") for cam in fixed], args.repeats)
            both_best = timed.best
            render_only = timed(lambda fixed=fixed: [cam.render() for cam in fixed], args.repeats)
            hand_ms = timed(lambda hand=hand: hand.capture("base"), args.repeats)
            points = sum(len(cam.capture("base")) for cam in fixed)
            rows.append(
                {
                    "renderer": got,
                    "resolution": f"{camera.width}x{camera.height}",
                    "label": label,
                    "fixed_pair_ms": round(both, 1),
                    "fixed_pair_best_ms": round(both_best, 1),
                    "fixed_pair_render_only_ms": round(render_only, 1),
                    "hand_ms": round(hand_ms, 1),
                    "fixed_pair_points": points,
                }
            )
        if got == "egl" or renderer == "tiny":
            lidar_rows = []
            for threads in (1, 2):
                lidar_config = dataclasses.replace(config.lidar, threads=threads)
                lidar_pose = base @ planar_matrix(*config.robot.lidar_position[:2], 0.0, config.robot.lidar_position[2])
                lidar = SimLidar(
                    client, lambda pose=lidar_pose: pose, lidar_config, np.random.default_rng(0), ignore_body=robot
                )
                lidar_rows.append(
                    {
                        "threads": threads,
                        "beams": lidar_config.beams,
                        "scan_ms": round(timed(lidar.scan, 50), 3),
                        "hits": int(np.isfinite(lidar.scan().ranges).sum()),
                    }
                )
        p.disconnect(client)
    session = session_row(config, args.repeats)
    result = {
        "load_average_before": load_before,
        "default_resolution": f"{config.camera.width}x{config.camera.height}",
        "target_fixed_pair_ms": 60.0,
        "cameras": rows,
        "lidar": lidar_rows,
        "session": session,
    }
    print(f"load average before: {load_before}, after: {os.getloadavg()}")
    print(
        f"{'renderer':8} {'resolution':10} {'2 fixed (ms)':>12} {'best':>8} {'render only':>12} {'hand (ms)':>10} "
        f"{'points':>8}"
    )
    for r in rows:
        print(
            f"{r['renderer']:8} {r['resolution']:10} {r['fixed_pair_ms']:12.1f} {r['fixed_pair_best_ms']:8.1f} "
            f"{r['fixed_pair_render_only_ms']:12.1f} {r['hand_ms']:10.1f} {r['fixed_pair_points']:8d}"
        )
    print(
        f"full session (dock world, garbage pile, the robot; default config, {session['renderer']} renderer): "
        f"both fixed cameras {session['fixed_pair_ms']:.1f} ms (best {session['fixed_pair_best_ms']:.1f}), "
        f"hand camera {session['hand_ms']:.1f} ms"
    )
    for r in lidar_rows:
        print(f"lidar {r['beams']} beams, {r['threads']} thread(s): {r['scan_ms']:.3f} ms ({r['hits']} hits)")
    report.write("bench_sensors", result)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
