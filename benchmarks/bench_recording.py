"""Seeing a run: the real-time factor of a drive with and without --record (GIF, MP4, chase, top) and --log.

One trial per row, the same seeded drive each time: the tree drives toward a goal down the dock's main
street with ``Navigate`` for --seconds of simulated time (a ``Timeout`` halts it), the navigation stack
localising and planning as in any run. Rows: nothing recorded; ``--record run.gif`` (chase view, the
default 480 x 270 frames at 10 a simulated second); the same from above; ``--record run.mp4`` (needs
imageio-ffmpeg); ``--log run.rrd`` (needs rerun-sdk); an MP4 and the log together. Per row: the
run's wall time (the runner's own, world construction left out), the real-time factor (simulated over
wall seconds), the whole trial's wall time (world construction and finishing the files included), the
frames written, the file's size and the wall milliseconds each frame added over the unrecorded run. On
Linux headless, frames are rendered and encoded by a forked copy of the world (the loop sends poses), so
the run's wall time shows what the loop pays and the trial's what the renderer still had to catch up; the
rerun log reads what the run measured and never calls a sensor.

First, one frame rendered alone (median of 20, each view) for the cost of rendering itself.

Run: python benchmarks/bench_recording.py [--seconds 20] [--seed 0]
Prints a table and writes benchmarks/results/bench_recording.json.
"""

from __future__ import annotations

import argparse
import importlib.util
import tempfile
import time
from pathlib import Path
from typing import Any

import report  # benchmarks/report.py, beside this script

from autotrans.experiments import TrialSpec, run_trial

TREE = """<root BTCPP_format="4"><BehaviorTree ID="Drive">
  <ForceSuccess><Timeout msec="{msec}"><Navigate goal="30;8;0"/></Timeout></ForceSuccess>
</BehaviorTree></root>"""


def frames_of(path: Path) -> int:
    if path.suffix == ".gif":
        from PIL import Image

        with Image.open(path) as picture:
            return int(picture.n_frames)
    if path.suffix == ".mp4":
        import imageio_ffmpeg

        reader = imageio_ffmpeg.read_frames(str(path))
        next(reader)
        return sum(1 for _ in reader)
    return 0


def render_ms(repeats: int = 20) -> dict[str, float]:
    """Median wall milliseconds of one recording frame rendered alone, per view, at the default frame size."""
    import statistics

    from autotrans.config import Config
    from autotrans.sim.session import open_session
    from autotrans.sim.snapshot import render_rgb

    config = Config()
    times: dict[str, float] = {}
    with open_session(config, 0) as session:
        aim = session.robot.base_matrix()[:3, 3].tolist()
        for view, (distance, heading, elevation) in {"chase": (6.0, 35.0, 45.0), "top": (24.0, 90.0, 89.0)}.items():
            samples = []
            for _ in range(repeats):
                start = time.perf_counter()
                render_rgb(session.world.client, aim, *config.run.record_size, distance, heading, elevation)
                samples.append(1000.0 * (time.perf_counter() - start))
            times[view] = statistics.median(samples)
    return times


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=20.0, help="simulated seconds of driving per trial")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    has_mp4 = importlib.util.find_spec("imageio_ffmpeg") is not None
    has_rerun = importlib.util.find_spec("rerun") is not None
    rendering = render_ms()
    print("one frame rendered alone (median ms): " + ", ".join(f"{view} {ms:.1f}" for view, ms in rendering.items()))
    rows: list[dict[str, Any]] = []
    with tempfile.TemporaryDirectory() as scratch:
        folder = Path(scratch)
        tree = folder / "drive.xml"
        tree.write_text(TREE.format(msec=int(args.seconds * 1000)))
        cases: list[tuple[str, dict[str, Any]]] = [
            ("nothing recorded", {}),
            ("--record run.gif (chase)", {"record": "gif"}),
            ("--record run.gif --view top", {"record": "gif", "record_view": "top"}),
        ]
        if has_mp4:
            cases.append(("--record run.mp4 (chase)", {"record": "mp4"}))
        if has_rerun:
            cases.append(("--log run.rrd", {"log": True}))
        if has_mp4 and has_rerun:
            cases.append(("--record run.mp4 --log run.rrd", {"record": "mp4", "log": True}))
        for index, (label, options) in enumerate(cases):
            record = folder / f"run{index}.{options['record']}" if "record" in options else None
            log = folder / f"run{index}.rrd" if options.get("log") else None
            spec = TrialSpec(
                str(tree),
                seed=args.seed,
                world="dock",
                out=folder / f"r{index}",
                record=record,
                record_view=options.get("record_view", "chase"),
                log=log,
            )
            started = time.perf_counter()
            result = run_trial(spec)
            total = time.perf_counter() - started
            written = [path for path in (record, log) if path is not None]
            rows.append(
                {
                    "case": label,
                    "status": result.status,
                    "sim_time_s": result.run.sim_time,
                    "wall_time_s": result.run.wall_time,
                    "real_time_factor": result.run.sim_time / result.run.wall_time,
                    "trial_wall_time_s": total,
                    "frames": frames_of(record) if record is not None else 0,
                    "bytes": sum(path.stat().st_size for path in written),
                }
            )
    base = rows[0]["wall_time_s"]
    for row in rows:
        row["ms_per_frame_added"] = 1000.0 * (row["wall_time_s"] - base) / row["frames"] if row["frames"] else None
    heads = {"sim s": 6, "wall s": 7, "RTF": 6, "trial s": 7, "frames": 6, "kB": 7, "ms/frame": 8}
    print(f"{'case':34s} {'status':8s} " + " ".join(f"{head:>{width}s}" for head, width in heads.items()))
    for row in rows:
        added = f"{row['ms_per_frame_added']:8.1f}" if row["ms_per_frame_added"] is not None else f"{'-':>8s}"
        print(
            f"{row['case']:34s} {row['status']:8s} {row['sim_time_s']:6.1f} {row['wall_time_s']:7.2f} "
            f"{row['real_time_factor']:6.2f} {row['trial_wall_time_s']:7.2f} {row['frames']:6d} "
            f"{row['bytes'] / 1000:7.0f} {added}"
        )
    skipped = [name for name, present in (("MP4 (imageio-ffmpeg)", has_mp4), ("rerun-sdk", has_rerun)) if not present]
    if skipped:
        print(f"not installed, rows left out: {', '.join(skipped)}")
    results = {"seconds": args.seconds, "seed": args.seed, "render_ms": rendering, "rows": rows, "skipped": skipped}
    report.write("bench_recording", results)


if __name__ == "__main__":
    main()
