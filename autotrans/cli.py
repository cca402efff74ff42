"""The ``autotrans`` command: list, check, render and run trees; list nodes; show the configuration.

Exit status: 0 when the command did what was asked (a run: the tree returned SUCCESS), 1 when a
run failed (FAILURE, or its time budget ran out), 2 on bad input (a broken tree file, an unknown
node, a bad config value, an output path that cannot be written...), reported as one line per
problem on stderr, without a traceback, and 130 when interrupted (Ctrl-C), at any moment.

Start-up is kept short: this module imports only the standard library and the small
``autotrans.config``/``files``/``errors``; every command imports what it needs when it runs, so
``autotrans --version`` and ``autotrans list`` never load scipy, trimesh or PyBullet.
"""

from __future__ import annotations

import argparse
import difflib
import json
import math
import re
import sys
import textwrap
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from autotrans import __version__, config_loading
from autotrans.errors import InputError
from autotrans.files import check_output_dir, check_output_file, image_format, write_atomic, write_json_atomic
from autotrans.interrupts import INTERRUPTS

if TYPE_CHECKING:
    from autotrans.config import Config

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT, EXIT_INTERRUPTED = 0, 1, 2, 130

# What `render -o FILE` writes for each suffix, and the formats that suffix allows.
RENDER_SUFFIXES = {
    ".txt": ("text", "unicode"),
    ".dot": ("dot",),
    ".gv": ("dot",),
    ".svg": ("svg",),
    ".png": ("png",),
}


# --------------------------------------------------------------------------------------------------
# Commands
# --------------------------------------------------------------------------------------------------


def cmd_list(args: argparse.Namespace, config: Config) -> int:
    """Print the named trees with their files, where they come from, and their descriptions."""
    from autotrans.engine.catalog import named_trees

    folders = args.tree_search_path
    trees, problems = named_trees(config=config.engine, folders=folders)
    if not trees and not problems:
        print("no named trees on the tree search path")
    id_width = max((len(t.tree_id) for t in trees), default=0)
    file_width = max((len(t.file.name) for t in trees), default=0)
    origin_width = max((len(t.origin) for t in trees), default=0) + 2
    for tree in trees:
        marker = "*" if tree.main else " "
        origin = f"[{tree.origin}]"
        print(
            f"{marker} {tree.tree_id:<{id_width}}  {tree.file.name:<{file_width}}  {origin:<{origin_width}}  "
            f"{tree.description}"
        )
    if trees:
        print("\n* = the file's main tree; `autotrans run NAME` takes a tree ID or a file name")
    print("tree search path (first match wins):")
    for folder in folders:
        print(f"  [{folder.origin}] {folder.path}")
    for problem in problems:
        print(f"warning: {problem}", file=sys.stderr)
    return EXIT_OK


def cmd_check(args: argparse.Namespace, config: Config) -> int:
    """Check tree files as the loader does."""
    from autotrans.engine.catalog import tree_files
    from autotrans.engine.loader import build, choose_main, read_document

    paths = [Path(p) for p in args.paths] or tree_files(args.tree_search_path)
    problems: list[str] = []
    for path in paths:
        if path.is_dir():
            found = sorted(path.glob("*.xml"))
            if not found:
                problems.append(f"{path}: no tree files (*.xml) in this folder; give tree files or their folders")
            paths.extend(found)
            continue
        try:
            document = read_document(path, config=config.engine)
            main = choose_main(document)
            build(document, main)
            print(f"{path}: ok ({len(document.trees)} tree{'s' if len(document.trees) != 1 else ''}, main {main})")
        except InputError as error:
            problems.extend(error.problems)
    if problems:
        raise InputError(problems)
    return EXIT_OK


def render_format(out: str | None, given: str | None) -> str:
    """The format ``render`` writes: ``--format``, else the suffix of ``-o FILE``, else text.

    Raises:
        InputError: for an unknown suffix, or a suffix that contradicts ``--format``.
    """
    if out is None:
        return given or "text"
    suffix = Path(out).suffix.lower()
    allowed = RENDER_SUFFIXES.get(suffix)
    if allowed is None:
        shown = f"unknown suffix {suffix!r}" if suffix else "no suffix"
        raise InputError(f"-o {out}: {shown}; `render` writes {', '.join(RENDER_SUFFIXES)} files: name it so")
    if given is not None and given not in allowed:
        raise InputError(f"-o {out} holds {' or '.join(allowed)}, not --format {given}; change the suffix or --format")
    return given or allowed[0]


def cmd_render(args: argparse.Namespace, config: Config) -> int:
    """Render a tree as text, unicode, dot, svg or png."""
    if args.out:
        check_output_file(args.out, "-o")
    fmt = render_format(args.out, args.format)
    from autotrans.engine.render import render

    loaded = _load(args.name, args.tree, config)
    output = render(loaded.root, fmt, name=loaded.tree_id)
    if args.out:
        write_atomic(Path(args.out), output)
        print(f"wrote {args.out}")
    elif isinstance(output, bytes):
        raise InputError(f"--format {fmt} is binary; give -o FILE")
    else:
        sys.stdout.write(output if output.endswith("\n") else output + "\n")
    return EXIT_OK


def cmd_run(args: argparse.Namespace, config: Config) -> int:
    """Run a tree as one trial (``autotrans.experiments``) and print how it ended and what it found.

    In a world the run prints a progress line while it goes on (stderr) and, at the end, the summary of its
    ``metrics.json``: objects moved, grasp attempts and their classes, plans per goal, time per stage.
    """
    from autotrans.experiments import TrialInterrupted, TrialSpec, run_trial

    if args.profile is not None:
        config = config_loading.set_value(config, "disturbances.profile", args.profile, "--profile")
    spec = TrialSpec(
        tree=args.name,
        tree_id=args.tree,
        config=config,
        seed=args.seed,
        world=args.world,
        objects=args.objects,
        pick=_work_point(args.pick, "--pick", "34,17.5") if args.pick else None,
        drop=_work_point(args.drop, "--drop", "50,5.5,0") if args.drop else None,
        start=_start(args.start),
        gui=args.gui,
        blackboard=_parse_bb(args.bb),
        time_budget_s=args.budget,
        out=Path(args.out) if args.out else None,
        force=args.force,
        record=Path(args.record) if args.record else None,
        record_view=args.view,
        log=Path(args.log) if args.log else None,
    )
    hook: Any = None
    if args.watch:
        from autotrans.experiments.watch import Watch

        hook = Watch(args.speed, config.recording.watch_redraw_hz)
    elif not args.quiet:
        from autotrans.experiments.progress import Progress

        hook = Progress(sys.stderr, config.task.progress_redraw_hz)
    try:
        result = run_trial(spec, on_tick=hook)
    except TrialInterrupted as interrupted:
        _close_progress(hook)
        _print_trial(interrupted.result)
        return EXIT_INTERRUPTED
    _close_progress(hook)
    _print_trial(result)
    return EXIT_OK if result.succeeded else EXIT_FAILED


def _close_progress(hook: Any) -> None:
    close = getattr(hook, "close", None)
    if close is not None:
        close()


def _work_point(text: str, option: str, example: str) -> tuple[float, ...]:
    """``X,Y`` or ``X,Y,YAW`` of --pick / --drop (finite numbers; metres and radians)."""
    values = _numbers(text, 2) or _numbers(text, 3)
    if values is None:
        raise InputError(
            f"{option} {text!r}: expected X,Y or X,Y,YAW (finite numbers, world metres and radians), "
            f"e.g. {option} {example}"
        )
    return values


def _start(text: str) -> Any:
    """--start: a place (auto, start, pick, drop) or a pose X,Y,YAW."""
    from autotrans.interfaces import Pose2D

    if text in ("auto", "start", "pick", "drop"):
        return text
    values = _numbers(text, 3)
    if values is None:
        raise InputError(
            f"--start {text!r}: expected auto, start, pick, drop or a pose X,Y,YAW (finite numbers), e.g. --start 6,8,0"
        )
    return Pose2D(*values)


def _print_trial(result: Any) -> None:
    """The status line, each node's one-line summary, the error codes of failed nodes, and the folder."""
    run = result.run
    print(
        f"{result.tree_id}: {run.status} after {run.sim_time:.3f} s simulated ({run.ticks} ticks, "
        f"{run.wall_time:.3f} s wall): {run.reason}"
    )
    for node, line in run.summaries:
        print(f"  {node}: {line}")
    for error in run.errors:
        print(f"  {error['node']}: {error['error_name']} ({error['error_code']}): {error['error_msg']}")
    metrics_file = result.folder / "metrics.json"
    if metrics_file.is_file():
        from autotrans.experiments.progress import summary_lines

        for line in summary_lines(json.loads(metrics_file.read_text(encoding="utf-8")), run.reason):
            print(line)
    print(f"run folder: {result.folder}")
    if result.recording is not None:
        print(f"recording: {result.recording}")
    if result.log is not None:
        print(f"rerun log: {result.log} (autotrans view {result.folder})")


def cmd_view(args: argparse.Namespace, config: Config) -> int:
    """Open a run's rerun log in the viewer, or say how to when there is no display."""
    from autotrans.experiments.rerun_log import find_rerun_log, open_viewer

    return open_viewer(find_rerun_log(Path(args.run)))


def cmd_nodes(args: argparse.Namespace, config: Config) -> int:
    """List the registered nodes, or write them as a Groot2 palette."""
    if args.groot:
        check_output_file(args.groot, "--groot")
    from autotrans.engine.groot import treenodes_model
    from autotrans.engine.registry import default_registry

    registry = default_registry()
    if args.groot:
        write_atomic(Path(args.groot), treenodes_model(registry, include_builtins=args.with_builtins))
        print(f"wrote {args.groot} (import it in Groot2 as the node palette)")
        return EXIT_OK
    for spec in registry:
        origin = "built-in" if spec.builtin else spec.factory.__module__
        print(f"{spec.node_id}  [{spec.kind.value}, {origin}]")
        if spec.description:
            print(f"    {spec.description}")
        for port in spec.ports:
            flag = (
                "required" if port.required else (f"default {port.default}" if port.default is not None else "optional")
            )
            about = f": {port.description}" if port.description else ""
            print(f"    {port.direction.value:<6} {port.name} ({port.type_name}, {flag}){about}")
    return EXIT_OK


def cmd_grasps(args: argparse.Namespace, config: Config) -> int:
    """Detect grasps in a point-cloud file and print them with the time of each stage."""
    if args.json:
        check_output_file(args.json, "--json")
    if args.out:
        check_output_file(args.out, "-o")
        image_format(args.out, "-o")
    cloud_path = Path(args.cloud)
    if not cloud_path.is_file():
        what = "is a folder" if cloud_path.is_dir() else "does not exist"
        raise InputError(f"{args.cloud}: {what}; give a .pcd or .ply file")
    import numpy as np

    from autotrans.interfaces import PointCloud
    from autotrans.randomness import RandomStreams
    from autotrans.skills.grasping.detector import STAGES, check_config, detect_grasps
    from autotrans.skills.grasping.scoring import PART_NAMES
    from autotrans.skills.perception.cloud_io import read_cloud

    check_config(config.grasping, config.gripper)
    cloud = read_cloud(args.cloud)
    if args.viewpoint is not None:
        viewpoint = np.array(args.viewpoint, dtype=float)
        cloud = PointCloud(cloud.points, cloud.frame, viewpoint[None, :], normals=cloud.normals, stamp=cloud.stamp)
    if len(cloud) == 0:
        raise InputError(f"{args.cloud}: the cloud holds no finite point")
    result = detect_grasps(cloud, config.grasping, config.gripper, RandomStreams(args.seed)("grasp_detection"))
    counts = result.counts
    print(
        f"{args.cloud}: {len(cloud)} points, viewpoint {np.round(cloud.viewpoints[0], 3).tolist()}; "
        f"{result.candidates_total} valid candidates, {len(result.grasps)} after NMS"
    )
    names = [name[:5] for name in PART_NAMES]
    print(
        f"{'#':>3} {'score':>6} " + " ".join(f"{n:>5}" for n in names) + f" {'width':>6}  {'position (m)':<24} approach"
    )
    for index, grasp in enumerate(result.grasps[: args.top]):
        parts = " ".join(f"{grasp.parts.get(name, 0.0):5.2f}" for name in PART_NAMES)
        position = ", ".join(f"{v:+.3f}" for v in grasp.position)
        approach = ", ".join(f"{v:+.2f}" for v in grasp.approach)
        print(f"{index + 1:>3} {grasp.score:6.3f} {parts} {grasp.width * 1000:4.0f}mm  ({position})  ({approach})")
    stages = ", ".join(f"{stage} {result.timings.get(stage, 0.0):.3f}" for stage in STAGES)
    print(f"time (s): {stages}; total {result.timings.get('total', 0.0):.3f}")
    if counts:
        print("counts: " + ", ".join(f"{key} {value}" for key, value in counts.items()))
    if args.json:
        write_json_atomic(
            Path(args.json),
            {
                "cloud": str(args.cloud),
                "points": len(cloud),
                "candidates": result.candidates_total,
                "timings_s": result.timings,
                "counts": counts,
                "grasps": [
                    {
                        "score": g.score,
                        "parts": dict(g.parts),
                        "width": g.width,
                        "position": g.position.tolist(),
                        "rotation": g.rotation.tolist(),
                        "frame": g.frame,
                    }
                    for g in result.grasps
                ],
            },
        )
        print(f"wrote {args.json}")
    if args.out:
        from autotrans.pictures import grasp_picture

        grasp_picture(cloud, result.grasps, config.gripper, args.out, highlight=args.top)
        print(f"wrote {args.out}")
    return EXIT_OK if result.grasps else EXIT_FAILED


def cmd_sim_show(args: argparse.Namespace, config: Config) -> int:
    """Build a scene and save a picture of it."""
    output = check_output_file(args.out, "-o")
    image_format(args.out, "-o")
    if args.clouds:
        check_output_dir(args.clouds, "--clouds")
    with _open_session(args, config, robot_at=args.at) as session:
        INTERRUPTS.check()  # native code may have swallowed a Ctrl-C while the world was built
        # Let the robot settle on its wheels and the arm reach its home pose before the picture.
        session.world.step_for(config.scene.show_settle_s)
        session.snapshot(output)
        scene = session.scene
        print(
            f"world {session.spec.name}: {len(scene.objects)} objects piled at "
            f"({scene.pick[0]:g}, {scene.pick[1]:g}), bin at ({scene.drop[0]:g}, {scene.drop[1]:g}), "
            f"robot at {session.robot.base_pose()} ({session.world.renderer} renderer)"
        )
        print(f"wrote {output}")
        if args.clouds:
            _save_clouds(session, Path(args.clouds))
        if args.gui:
            input("PyBullet's window is open; press Enter to close it. ")
    return EXIT_OK


def _save_clouds(session: Any, folder: Path) -> None:
    """Write what the robot's cameras see now as PCD files, robot base frame, with their viewpoints."""
    from autotrans.skills.perception.cloud_io import write_pcd
    from autotrans.skills.perception.pointcloud import merge

    cameras = session.robot.cameras
    clouds = {
        "fixed_cameras.pcd": merge([cameras["left"].capture("base"), cameras["right"].capture("base")]),
        "hand_camera.pcd": cameras["hand"].capture("base"),
    }
    for name, cloud in clouds.items():
        if len(cloud) == 0:
            print(f"{name}: the camera sees nothing but the robot itself (masked out); not written")
            continue
        write_pcd(folder / name, cloud, encoding="binary_compressed")
        print(f"wrote {folder / name} ({len(cloud)} points, robot base frame); try `autotrans grasps {folder / name}`")


# --- map show / map plan (the global costmap and planner on a map_server map) ---------------------


def _plan_on_map(map_file: str, start: tuple[float, float], goal: tuple[float, float], config: Config) -> Any:
    """Load a map, build its global costmap and plan on it: (grid, costmap, path); bad ends are InputError."""
    from autotrans.interfaces import Pose2D
    from autotrans.skills.navigation.costmap import footprint_polygon, global_costmap, inscribed_radius
    from autotrans.skills.navigation.global_planner import PlanningError, PlanningErrorCode, plan_path
    from autotrans.skills.navigation.map_io import load_map

    grid = load_map(map_file)
    length, width = config.robot.base_size[0], config.robot.base_size[1]
    costmap = global_costmap(grid, config.global_costmap, inscribed_radius(footprint_polygon(length, width)))
    try:
        path = plan_path(costmap, Pose2D(*start, 0.0), Pose2D(*goal, 0.0), config.global_planner)
    except PlanningError as error:
        if error.code == PlanningErrorCode.NO_PATH:
            print(f"autotrans: {map_file}: {error.message}", file=sys.stderr)
            return grid, costmap, None
        raise InputError(f"{map_file}: {error.message}; give a start and a goal on free cells of the map") from None
    return grid, costmap, path


def _path_json(path: Any, start: tuple[float, float], goal: tuple[float, float]) -> dict[str, Any]:
    return {
        "path": [[float(x), float(y)] for x, y in path.points],
        "length_m": path.length,
        "cost": path.cost,
        "planning_time_s": path.planning_time_s,
        "start": list(start),
        "goal": list(goal),
    }


def _print_path(path: Any) -> None:
    print(
        f"path: {path.length:.2f} m, cost {path.cost:.0f}, {len(path.points)} points, "
        f"planned in {path.planning_time_s * 1000:.1f} ms"
    )


def cmd_map_plan(args: argparse.Namespace, config: Config) -> int:
    """Plan a global path on a map and print its length, cost and planning time (or all of it as JSON)."""
    if args.out:
        check_output_file(args.out, "-o")
    _grid, _costmap, path = _plan_on_map(args.map, args.start, args.goal, config)
    if path is None:
        return EXIT_FAILED
    report = _path_json(path, args.start, args.goal)
    if args.json:
        print(json.dumps(report))
    else:
        _print_path(path)
    if args.out:
        write_json_atomic(Path(args.out), report)
        if not args.json:
            print(f"wrote {args.out}")
    return EXIT_OK


def cmd_map_show(args: argparse.Namespace, config: Config) -> int:
    """Draw a map, optionally with its global costmap and a planned path."""
    check_output_file(args.out, "-o")
    image_format(args.out, "-o")
    from autotrans.pictures import map_picture

    if args.plan:
        start, goal = args.plan
        grid, costmap, path = _plan_on_map(args.map, start, goal, config)
    else:
        from autotrans.skills.navigation.costmap import footprint_polygon, global_costmap, inscribed_radius
        from autotrans.skills.navigation.map_io import load_map

        grid, costmap, path = load_map(args.map), None, None
        if args.costmap == "global":
            length, width = config.robot.base_size[0], config.robot.base_size[1]
            radius = inscribed_radius(footprint_polygon(length, width))
            costmap = global_costmap(grid, config.global_costmap, radius)
    geometry = grid.geometry
    known = grid.data >= 0
    print(
        f"{args.map}: {geometry.width} x {geometry.height} cells of {geometry.resolution:g} m, corner at "
        f"({geometry.origin.x:g}, {geometry.origin.y:g}, yaw {geometry.origin.yaw:g}); "
        f"{(known & ~grid.occupied()).mean():.0%} free, {grid.occupied().mean():.0%} occupied, "
        f"{(~known).mean():.0%} unknown"
    )
    if path is not None:
        _print_path(path)
    map_picture(
        grid,
        args.out,
        costs=costmap.costs if (costmap is not None and args.costmap == "global") else None,
        route=None if path is None else path.points,
        points=args.plan or (),
        labels=("start", "goal") if args.plan else (),
    )
    print(f"wrote {args.out}")
    return EXIT_OK if (path is not None or not args.plan) else EXIT_FAILED


# --- end of map show / map plan -------------------------------------------------------------------


def cmd_config(args: argparse.Namespace, config: Config) -> int:
    """Print the effective configuration as TOML."""
    sys.stdout.write(config_loading.to_toml(config))
    return EXIT_OK


# --------------------------------------------------------------------------------------------------
# map: the prior maps of navigation (`map build` here)
# --------------------------------------------------------------------------------------------------


def cmd_map_build(args: argparse.Namespace, config: Config) -> int:
    """Drive a world's exploration route, build its map from odometry and lidar, and write it."""
    output = check_output_file(args.out, "-o")
    if output.suffix.lower() not in (".yaml", ".yml"):
        raise InputError(f"-o {args.out}: a map is written as YAML + PGM (map_server's format); name the file *.yaml")
    image = check_output_file(output.with_suffix(".pgm"), "-o")
    from autotrans.experiments.mapping import MapBuildSpec, build_map, map_quality
    from autotrans.skills.navigation.map_io import save_map

    result = build_map(MapBuildSpec(world=args.world or config.scene.world, seed=args.seed, config=config))
    geometry = result.grid.geometry
    data = result.grid.data
    print(
        f"world {result.world.name}, seed {args.seed}: drove {result.distance:.1f} m through "
        f"{len(result.route) - 1} waypoints in {result.sim_time:.1f} s simulated, {result.wall_time:.1f} s wall "
        f"(mapping {result.mapping_time:.1f} s: {result.updates} scans, {result.matches_accepted} of "
        f"{result.matches_tried} scan matches accepted; {result.collisions} collisions)"
    )
    print(
        f"map: {geometry.width} x {geometry.height} cells of {geometry.resolution:g} m "
        f"({geometry.width * geometry.resolution:.2f} x {geometry.height * geometry.resolution:.2f} m), origin "
        f"({geometry.origin.x:g}, {geometry.origin.y:g}); {(data == 100).mean():.1%} occupied, "
        f"{(data == 0).mean():.1%} free, {(data == -1).mean():.1%} unknown"
    )
    print(
        f"final odometry drift: {result.odometry_drift} from odometry alone, {result.matched_drift} after scan matching"
    )
    print(f"against the world's truth: {map_quality(result.grid, result.world, result.route, config).summary()}")
    if not result.completed:
        print(
            f"the robot did not reach the route's end within map_survey.survey_time_limit "
            f"({config.map_survey.survey_time_limit:g} s simulated); no map written",
            file=sys.stderr,
        )
        return EXIT_FAILED
    save_map(result.grid, output)
    print(f"wrote {output} and {image}")
    return EXIT_OK


# --------------------------------------------------------------------------------------------------
# Helpers
# --------------------------------------------------------------------------------------------------


def cmd_experiment(args: argparse.Namespace, config: Config) -> int:
    """Run (or resume) an experiment campaign and write its report."""
    from autotrans.experiments.campaign import CampaignInterrupted, CampaignSpec, run_campaign, with_profile

    sets = tuple(name.strip() for name in args.sets.split(",")) if args.sets is not None else ()
    out = Path(args.out) if args.out else Path(config.run.runs_dir) / f"experiment-seed{args.seed}"
    spec = CampaignSpec(
        out=out,
        config=with_profile(config, args.profile),
        sets=sets,
        trials=args.trials,
        seed=args.seed,
        workers=args.workers,
        backend=args.backend,
        address=args.address,
        progress=not args.no_progress,
    )
    try:
        summary = run_campaign(spec)
    except CampaignInterrupted as stop:
        print(f"{stop}; run the same command to resume")  # stderr gets main's one line
        return EXIT_INTERRUPTED
    counts = ", ".join(f"{count} {status}" for status, count in sorted(summary.statuses.items()))
    print(f"campaign {summary.out}: {summary.total} trials ({summary.skipped} already recorded, {summary.ran} run now)")
    print(f"  {counts}")
    if summary.report is not None:
        print(f"report: {summary.report / 'report.md'}")
    return EXIT_OK


def cmd_report(args: argparse.Namespace, config: Config) -> int:
    """Write a campaign's report (Table I, Table II, failures, plots) and print its tables."""
    from autotrans.experiments.report import write_report

    folder = write_report(Path(args.folder))
    print((folder / "report.md").read_text(encoding="utf-8"))
    print(f"report: {folder}")
    return EXIT_OK


def _load(name: str, tree_id: str | None, config: Config) -> Any:
    from autotrans.engine.catalog import resolve
    from autotrans.engine.loader import load

    path, named_id = resolve(name, config=config.engine)
    return load(path, tree_id or named_id, config=config.engine)


def _resolve_tree_name(args: argparse.Namespace, config: Config) -> None:
    """Turn a command's tree name into its file (and tree ID) on the tree search path, once, for every command."""
    from autotrans.engine.catalog import resolve

    path, named_id = resolve(args.name, config=config.engine, folders=args.tree_search_path)
    args.name = str(path)
    args.tree = args.tree or named_id


def _parse_bb(entries: Sequence[str]) -> tuple[tuple[str, str], ...]:
    """``--bb key=value`` entries as (key, value) pairs; the trial checks keys and values against the tree."""
    values: dict[str, str] = {}
    for entry in entries:
        key, sep, value = entry.partition("=")
        if not sep or not key.strip():
            raise InputError(f'--bb {entry!r}: expected key=value, e.g. --bb goal="1.5;2;0"')
        values[key.strip()] = value
    return tuple(values.items())


def _open_session(args: argparse.Namespace, config: Config, robot_at: str = "start") -> Any:
    from autotrans.sim.session import open_session

    where = "two numbers X,Y in world metres"
    pick = _parse_numbers(args.pick, "--pick", where, "34,17.5") if args.pick else None
    drop = _parse_numbers(args.drop, "--drop", where, "50,5.5") if args.drop else None
    return open_session(
        config,
        args.seed,
        args.world or config.scene.world,
        args.objects or config.scene.object_set,
        pick,
        drop,
        gui=args.gui or config.sim.gui,
        robot_at=robot_at,
    )


def _numbers(text: str, count: int) -> tuple[float, ...] | None:
    """``count`` comma-separated finite numbers, or None when ``text`` is not that."""
    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError:
        return None
    if len(values) != count or not all(math.isfinite(v) for v in values):
        return None
    return values


def _parse_numbers(text: str, option: str, what: str, example: str) -> tuple[float, ...]:
    """Comma-separated finite numbers of an option; ``what`` names how many and which (e.g. "two numbers X,Y")."""
    values = _numbers(text, what.count(",") + 1)
    if values is None:
        raise InputError(f"{option} {text!r}: expected {what} (finite), e.g. {option} {example}")
    return values


# --------------------------------------------------------------------------------------------------
# Argument types: one per kind of number, each refusing what is not one (nan and inf included)
# --------------------------------------------------------------------------------------------------


def finite_float(text: str) -> float:
    """A finite number (``nan``, ``inf`` refused): the argparse type of every real-valued option."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"{text!r} is not a finite number")
    return value


def positive_float(text: str) -> float:
    """A finite number > 0 (a duration, a budget)."""
    value = finite_float(text)
    if value <= 0.0:
        raise argparse.ArgumentTypeError(f"{text!r} must be greater than 0")
    return value


def non_negative_float(text: str) -> float:
    """A finite number >= 0 (a speed factor where 0 means as fast as possible)."""
    value = finite_float(text)
    if value < 0.0:
        raise argparse.ArgumentTypeError(f"{text!r} must be 0 or more")
    return value


def _whole(text: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None


def positive_int(text: str) -> int:
    """A whole number >= 1 (a count such as ``--top``)."""
    value = _whole(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"{text!r} must be 1 or more")
    return value


def non_negative_int(text: str) -> int:
    """A whole number >= 0 (a seed)."""
    value = _whole(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"{text!r} must be 0 or more")
    return value


def xyz(text: str) -> tuple[float, float, float]:
    """Three finite numbers X,Y,Z (a point)."""
    values = _numbers(text, 3)
    if values is None:
        raise argparse.ArgumentTypeError(f"{text!r}: expected three numbers X,Y,Z (finite), e.g. 0,0,0")
    return values[0], values[1], values[2]


def xy(text: str) -> tuple[float, float]:
    """Two finite numbers X,Y (a point on a map)."""
    values = _numbers(text, 2)
    if values is None:
        raise argparse.ArgumentTypeError(f"{text!r}: expected two numbers X,Y (finite), e.g. 1.5,-2")
    return values[0], values[1]


# --------------------------------------------------------------------------------------------------
# The parser
# --------------------------------------------------------------------------------------------------


class UsageError(Exception):
    """A command line argparse refuses; main() prints it as one line (exit status 2)."""


class _Parser(argparse.ArgumentParser):
    """argparse, with its errors as one line (usage is one ``--help`` away) and "did you mean" for commands."""

    def error(self, message: str) -> Any:  # noqa: D102 (argparse's hook)
        choice = re.search(r"invalid choice: '([^']*)' \(choose from (.*)\)", message)
        if choice:
            known = re.findall(r"'([^']*)'", choice.group(2))
            close = difflib.get_close_matches(choice.group(1), known, n=1, cutoff=0.5)
            hint = f"; did you mean `{self.prog} {close[0]}`?" if close else f"; the commands are {', '.join(known)}"
            raise UsageError(f"{self.prog}: unknown command '{choice.group(1)}'{hint}")
        unknown = re.fullmatch(r"unrecognized arguments: (-\S+)(.*)", message)
        if unknown:
            close = difflib.get_close_matches(unknown.group(1).split("=")[0], _option_strings(self), n=1, cutoff=0.75)
            if close:
                raise UsageError(f"{self.prog}: unknown option {unknown.group(1)}; did you mean {close[0]}?")
        raise UsageError(f"{self.prog}: {message} (see `{self.prog} --help`)")


def _option_strings(parser: argparse.ArgumentParser) -> list[str]:
    """Every option of ``parser`` and of its subcommands (the top parser reports a subcommand's unknown options)."""
    found: list[str] = []
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in action.choices.values():
                found.extend(_option_strings(sub))
        found.extend(option for option in action.option_strings if option.startswith("--"))
    return sorted(set(found))


_FORMATTER = argparse.RawDescriptionHelpFormatter


def _add_command(
    commands: Any, name: str, summary: str, description: str, examples: Sequence[str], parents: Sequence[Any] = ()
) -> argparse.ArgumentParser:
    """A subcommand with its one-line summary, its description and examples in ``--help``."""
    epilog = "examples:\n" + "\n".join(f"  {example}" for example in examples)
    # Paragraphs wrapped here: the raw formatter keeps the examples' lines as written.
    paragraphs = "\n".join(textwrap.fill(paragraph, 88) for paragraph in description.split("\n"))
    parser: argparse.ArgumentParser = commands.add_parser(
        name, parents=list(parents), help=summary, description=paragraphs, epilog=epilog, formatter_class=_FORMATTER
    )
    return parser


def _common_options(prefix: str = "") -> argparse.ArgumentParser:
    """--config, --set and --trees; the top-level parser stores them under ``prefix``-ed names."""
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--config", dest=f"{prefix}config", metavar="FILE", help="TOML file of config overrides")
    common.add_argument(
        "--set",
        dest=f"{prefix}set",
        metavar="SECTION.KEY=VALUE",
        action="append",
        default=[],
        help="override one config value (repeatable), e.g. --set engine.tick_rate_hz=20",
    )
    common.add_argument(
        "--trees",
        dest=f"{prefix}trees",
        metavar="DIR",
        action="append",
        default=[],
        help="look for named trees in DIR first (repeatable; then $AUTOTRANS_TREES, ./trees, the installed trees)",
    )
    return common


def _world_options(with_yaw: bool) -> argparse.ArgumentParser:
    """--world, --objects, --seed, --pick, --drop and --gui; ``with_yaw``: the points take a heading (``run``)."""
    world = argparse.ArgumentParser(add_help=False)
    world.add_argument(
        "--world",
        help="a world of assets/worlds, or a world file (default: scene.world, dock; "
        "`run` uses a world when any of these options is given, or when the tree needs the robot)",
    )
    world.add_argument(
        "--objects",
        choices=("bags", "garbage", "tools", "fruits"),
        help="the object set piled at the pick point (default: scene.object_set, fruits)",
    )
    world.add_argument(
        "--seed", type=non_negative_int, default=0, help="fixes the pile, sensor noise, wind, odometry (default 0)"
    )
    heading = " (YAW: the heading the robot works facing it along; default from the world's start)"
    point = "X,Y[,YAW]" if with_yaw else "X,Y"
    world.add_argument(
        "--pick", metavar=point, help="pick point (default: the world's)" + (heading if with_yaw else "")
    )
    world.add_argument(
        "--drop",
        metavar=point,
        help="drop point, where the bin stands (default: the world's)" + (heading if with_yaw else ""),
    )
    world.add_argument("--gui", action="store_true", help="open PyBullet's window")
    return world


def build_parser() -> argparse.ArgumentParser:
    """The command-line parser."""
    common = _common_options()
    parser = _Parser(
        prog="autotrans",
        description="Open-world transport for a mobile manipulator in simulation: behaviour trees\n"
        "(BehaviorTree.CPP v4 XML) over grasping and navigation skills.\n\n"
        "--config, --set and --trees may stand before the command (as `git -c`) or after it.",
        epilog="examples:\n  autotrans list\n  autotrans run timing_demo --watch\n"
        "  autotrans --set engine.tick_rate_hz=20 run timing_demo\n  autotrans COMMAND --help",
        formatter_class=_FORMATTER,
        parents=[_common_options(prefix="global_")],
    )
    parser.add_argument("--version", action="version", version=f"autotrans {__version__}")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)

    world = _world_options(with_yaw=False)
    run_world = _world_options(with_yaw=True)

    sub = _add_command(
        commands,
        "list",
        "list the named trees",
        "List every tree of every file on the tree search path: its ID (* marks a file's main tree), its "
        "file, where that file comes from (--trees, AUTOTRANS_TREES, ./trees, installed) and its description.\n"
        "A tree ID or file name found in two folders is reported; the first folder on the path wins.",
        ["autotrans list", "autotrans list --trees my_trees/"],
        [common],
    )
    sub.set_defaults(func=cmd_list)

    sub = _add_command(
        commands,
        "check",
        "check tree files (default: every named tree)",
        "Check tree files as the loader does, before anything runs: every problem at once, each as "
        "file:line:column; exit status 2 when there is any.",
        ["autotrans check", "autotrans check my_tree.xml trees/"],
        [common],
    )
    sub.add_argument("paths", nargs="*", metavar="PATH", help="tree files or folders (default: the tree search path)")
    sub.set_defaults(func=cmd_check)

    sub = _add_command(
        commands,
        "render",
        "draw a tree as text, unicode, dot, svg or png",
        "Draw a tree on the terminal, or into a file whose suffix names the format "
        f"({', '.join(RENDER_SUFFIXES)}); svg and png need Graphviz's `dot`.",
        ["autotrans render timing_demo --format unicode", "autotrans render timing_demo -o tree.dot"],
        [common],
    )
    sub.add_argument("name", metavar="NAME|FILE", help="a tree ID, a file stem on the tree search path, or a path")
    sub.add_argument("--tree", metavar="ID", help="which tree of the file (default: its main tree)")
    sub.add_argument(
        "--format",
        choices=("text", "unicode", "dot", "svg", "png"),
        help="default: from the suffix of -o, else text",
    )
    sub.add_argument("-o", "--out", metavar="FILE", help="write to FILE instead of the terminal")
    sub.set_defaults(func=cmd_render, uses_tree=True)

    sub = _add_command(
        commands,
        "run",
        "run a tree to its end",
        "Run a tree on the simulated clock, with or without a world, and write the run folder "
        "(tree.dot, trace.jsonl, result.json; in a world also metrics.json, and map.png for a tree that "
        "navigates). Exit status 0 on SUCCESS, 1 on FAILURE or when the time budget runs out, 2 on bad input.\n"
        "`autotrans run collect_all` is the main job: the default world, object set, seed, pick and drop "
        "points; the task trees get their goals (pick_goal, drop_goal: where the robot works in front of "
        "each point) from the trial.",
        [
            "autotrans run collect_all",
            "autotrans run collect_one_by_one --objects bags --seed 3",
            "autotrans run collect_all --objects fruits --pick 34,17.5 --drop 44,12,0 --profile ideal",
            "autotrans run plan_grasp --start pick --objects tools --seed 2",
            'autotrans run my_tree.xml --tree Main --bb goal="1.5;-2;0.3" --budget 60 -o runs/mine',
        ],
        [common, run_world],
    )
    sub.add_argument("name", metavar="NAME|FILE", help="a tree ID, a file stem on the tree search path, or a path")
    sub.add_argument("--tree", metavar="ID", help="which tree of the file (default: its main tree)")
    sub.add_argument(
        "--bb",
        metavar="KEY=VALUE",
        action="append",
        default=[],
        help="set a root blackboard entry before the run (repeatable)",
    )
    sub.add_argument("-o", "--out", metavar="DIR", help="run folder (default: runs/<tree>-<time>)")
    sub.add_argument("--force", action="store_true", help="write into --out even when the folder is not empty")
    sub.add_argument(
        "--budget", type=positive_float, metavar="SECONDS", help="simulated-time budget (run.time_budget_s)"
    )
    sub.add_argument("--watch", action="store_true", help="show the live tree with statuses")
    sub.add_argument(
        "--speed",
        type=non_negative_float,
        default=1.0,
        metavar="X",
        help="with --watch: simulated seconds per wall second (0 = as fast as possible)",
    )
    sub.add_argument(
        "--start",
        default="auto",
        metavar="auto|start|pick|drop|X,Y,YAW",
        help="in a world: where the robot starts: the world's start, at work at the pick or drop point, or a "
        "pose (default auto: at the pick point for a tree that uses the robot but does not navigate, else the "
        "world's start)",
    )
    sub.add_argument(
        "--profile",
        choices=("ideal", "realistic"),
        help="disturbance profile: ideal (vendor noise floors, no wind) or realistic (disturbances.profile)",
    )
    sub.add_argument("-q", "--quiet", action="store_true", help="no progress line while the run goes on")
    sub.add_argument(
        "--record", metavar="FILE.gif|FILE.mp4", help="record the run as a GIF or an MP4 (.mp4: the extra video)"
    )
    sub.add_argument("--view", choices=("chase", "top"), default="chase", help="with --record: the camera")
    sub.add_argument("--log", metavar="FILE.rrd", help="write a rerun 3-D log of the run (the extra viewer)")
    sub.set_defaults(func=cmd_run, uses_tree=True)

    sub = _add_command(
        commands,
        "view",
        "open a run's rerun log in the rerun viewer",
        "Open the rerun log (.rrd) of a run folder (the one its result.json names, else the folder's only "
        ".rrd), or an .rrd file, in the rerun viewer; without a display, say how to look at it elsewhere.",
        ["autotrans view runs/GoTo-20260101T120000", "autotrans view run.rrd"],
        [common],
    )
    sub.add_argument("run", metavar="RUN_DIR|FILE.rrd", help="a run folder written with --log, or an .rrd file")
    sub.set_defaults(func=cmd_view)

    sub = _add_command(
        commands,
        "nodes",
        "list the node types trees may use",
        "List every node type (BT.CPP's built-ins and autotrans' own) with its ports, or write them as a "
        "TreeNodesModel that Groot2 imports as its palette.",
        ["autotrans nodes", "autotrans nodes --groot palette.xml --with-builtins"],
        [common],
    )
    sub.add_argument("--groot", metavar="FILE", help="write a TreeNodesModel for Groot2's palette")
    sub.add_argument("--with-builtins", action="store_true", help="with --groot: include BT.CPP's built-ins")
    sub.set_defaults(func=cmd_nodes)

    sub = _add_command(
        commands,
        "grasps",
        "detect grasps in a PCD or PLY point-cloud file",
        "Detect parallel-jaw grasps in a point cloud (PCL's PCD or PLY) the way GPD does, and print the best "
        "ones with the parts of their score and the time of each stage.",
        [
            "autotrans grasps ../shared/data/table_mug.pcd --top 5",
            "autotrans grasps scene.pcd -o grasps.png --json grasps.json --viewpoint 0,0,0",
        ],
        [common],
    )
    sub.add_argument("cloud", metavar="CLOUD", help="a .pcd (ascii, binary, binary_compressed) or .ply file")
    sub.add_argument(
        "--viewpoint",
        type=xyz,
        metavar="X,Y,Z",
        help="camera position in the cloud's frame (default: the file's VIEWPOINT); normals are turned toward it",
    )
    sub.add_argument(
        "--top", type=positive_int, default=10, metavar="N", help="grasps to print and highlight (default 10)"
    )
    sub.add_argument("--seed", type=non_negative_int, default=0, help="seed of the sampling (default 0)")
    sub.add_argument("--json", metavar="FILE", help="write every grasp, the timings and the counts as JSON")
    sub.add_argument(
        "-o", "--out", metavar="PICTURE", help="draw the cloud and the grasps (.png, .jpg, ...: from the suffix)"
    )
    sub.set_defaults(func=cmd_grasps)

    sim = _add_command(
        commands,
        "sim",
        "the simulated world on its own",
        "The simulated world without a tree.",
        ["autotrans sim show --objects tools --seed 3 -o scene.png"],
    )
    sim_commands = sim.add_subparsers(dest="sim_command", metavar="COMMAND", parser_class=_Parser)
    sim.set_defaults(func=None, subcommands=sim)
    sub = _add_command(
        sim_commands,
        "show",
        "build a scene and save a picture of it",
        "Build a world with its object pile and bin, let it settle, and save a picture of it (and, with "
        "--clouds, what the robot's cameras see, as PCD files for `autotrans grasps`).",
        [
            "autotrans sim show --objects tools --seed 3 -o scene.png",
            "autotrans sim show --clouds clouds/ -o scene.jpg",
        ],
        [common, world],
    )
    sub.add_argument(
        "-o",
        "--out",
        default="scene.png",
        metavar="PICTURE",
        help="the picture (default scene.png; .png, .jpg, ...: from the suffix)",
    )
    sub.add_argument(
        "--at",
        default="pick",
        choices=("start", "pick", "drop"),
        help="where the robot stands: the world's start, or at work at the pick or drop point",
    )
    sub.add_argument(
        "--clouds",
        metavar="DIR",
        help="also save the fixed cameras' and the hand camera's clouds as PCD files (robot base frame)",
    )
    sub.set_defaults(func=cmd_sim_show)

    # --- map show / map plan ----------------------------------------------------------------------
    map_group = _add_command(
        commands,
        "map",
        "maps in ROS map_server format: build them by driving, draw them, plan on them",
        "Maps in ROS map_server format (a YAML file and its PGM image), such as `map_saver` writes. The global "
        "costmap inflates obstacles for the robot's footprint, robot.base_size (the Warthog, 1.52 x 1.38 m); "
        'for a small indoor map give a smaller one, e.g. --set "robot.base_size=[0.28, 0.28, 0.2]".',
        [
            "autotrans map build -o dock.yaml",
            "autotrans map show ../shared/data/tb3_sandbox.yaml -o map.png",
            "autotrans map plan my_map.yaml 2,3.5 20,-4 --json",
        ],
    )
    map_commands = map_group.add_subparsers(dest="map_command", metavar="COMMAND", parser_class=_Parser)
    # Map points such as -1.5,-2 are values, not options: argparse takes arguments that look like negative
    # numbers as values, and this widens what it counts as one to X,Y pairs.
    point_like = re.compile(r"^-\d+$|^-\d*\.\d+$|^-?(\d+\.?\d*|\.\d+),-?(\d+\.?\d*|\.\d+)$")
    map_group.set_defaults(func=None, subcommands=map_group)
    sub = _add_command(
        map_commands,
        "show",
        "draw a map, its global costmap and a planned path",
        "Draw a map seen from above (free white, occupied black, unknown grey), optionally tinted with its global "
        "costmap (yellow low cost to red at the inscribed radius) and with a global path from X,Y to X,Y.",
        [
            "autotrans map show ../shared/data/tb3_sandbox.yaml -o map.png",
            "autotrans map show ../shared/data/tb3_sandbox.yaml --plan -1.6,-0.5 1.6,0.5 --costmap global -o plan.jpg "
            '--set "robot.base_size=[0.28, 0.28, 0.2]"',
        ],
        [common],
    )
    sub.add_argument("map", metavar="FILE.yaml", help="the map's YAML file")
    sub.add_argument(
        "--plan", nargs=2, type=xy, metavar=("X,Y", "X,Y"), help="plan from the first point to the second and draw it"
    )
    sub.add_argument("--costmap", choices=("global",), help="tint the map with its global costmap")
    sub.add_argument(
        "-o", "--out", default="map.png", metavar="PICTURE", help="the picture (default map.png; .png, .jpg, ...)"
    )
    sub._negative_number_matcher = point_like
    sub.set_defaults(func=cmd_map_show)
    sub = _add_command(
        map_commands,
        "plan",
        "plan a global path on a map",
        "Plan a global path on a map's global costmap (inflation 2.0 m, navfn's costs, Dijkstra) and print its "
        "length, cost and planning time; --json prints one JSON object with the path as [x, y] points at most "
        "0.5 m apart. A start or goal off the map or in an obstacle is bad input (exit 2); no path is exit 1.",
        [
            "autotrans map plan my_map.yaml 2,3.5 20,-4",
            "autotrans map plan ../shared/data/tb3_sandbox.yaml -1.6,-0.5 1.6,0.5 --json -o path.json "
            '--set "robot.base_size=[0.28, 0.28, 0.2]"',
        ],
        [common],
    )
    sub.add_argument("map", metavar="FILE.yaml", help="the map's YAML file")
    sub.add_argument("start", type=xy, metavar="X,Y", help="where the path starts (world frame, m)")
    sub.add_argument("goal", type=xy, metavar="X,Y", help="where the path ends (world frame, m)")
    sub.add_argument("--json", action="store_true", help="print one JSON object instead of the summary")
    sub.add_argument("-o", "--out", metavar="FILE.json", help="also write the JSON object to FILE.json")
    sub._negative_number_matcher = point_like
    sub.set_defaults(func=cmd_map_plan)
    sub = _add_command(
        map_commands,
        "build",
        "drive a world's exploration route and build its map",
        "Build a world's map as GMapping would: drive the robot along the route in the world file (steered on "
        "the simulator's true pose, as a tele-operator steers by eye), record odometry and lidar, and build a "
        "log-odds occupancy grid from them alone, correcting the odometry's drift by scan matching. Prints "
        "the map's size, the distance driven, the simulated and wall time, the final drift with and without "
        "scan matching, and the map against the world's true occupancy; writes FILE.yaml and FILE.pgm.",
        ["autotrans map build -o dock.yaml", "autotrans map build --world dock --seed 3 -o maps/dock.yaml"],
        [common],
    )
    sub.add_argument("--world", help="a world of assets/worlds, or a world file (default: scene.world, dock)")
    sub.add_argument(
        "--seed", type=non_negative_int, default=0, help="fixes the odometry errors and sensor noise (default 0)"
    )
    sub.add_argument("-o", "--out", required=True, metavar="FILE.yaml", help="the map's YAML; the PGM goes beside it")
    sub.set_defaults(func=cmd_map_build)
    # --- end of map show / map plan ---------------------------------------------------------------

    sub = _add_command(
        commands,
        "config",
        "print the effective configuration as TOML",
        "Print every configuration value after --config and --set, as TOML (a file --config reads back).",
        ["autotrans config", "autotrans config --set engine.tick_rate_hz=20 > my.toml"],
        [common],
    )
    sub.set_defaults(func=cmd_config)
    sub = _add_command(
        commands,
        "experiment",
        "run the paper's experiment campaign (Tables I and II), resumable",
        "Run trials of the paper's protocol for each object set: the pile, the bin and the robot's start at "
        "random free places of the world, bags collected one by one and the other sets all at once (the trees "
        "per set: experiment.tree_<set>). Trials run in parallel worker processes, or as Ray tasks; each "
        "finished trial is appended to OUT/results.jsonl at once, and the same command again resumes where "
        "it stopped. The same seed gives the same results whatever the workers or the backend. At the end "
        "the report is written into OUT/report (see `autotrans report`).",
        [
            "autotrans experiment --trials 5 --workers 2 --out runs/paper",
            "autotrans experiment --sets garbage,fruits --trials 2 --seed 7 --profile ideal",
            "autotrans experiment --backend ray --address ray://head:10001 --out runs/cluster",
        ],
        [common],
    )
    sub.add_argument(
        "--sets", metavar="SET,...", help="object sets, comma-separated (default: experiment.sets, all four)"
    )
    sub.add_argument("--trials", type=_whole, help="trials per set (default: experiment.trials, 5)")
    sub.add_argument("--seed", type=non_negative_int, default=0, help="the campaign seed (default 0)")
    sub.add_argument("--workers", type=_whole, help="trials at once (default 1; with Ray: the cluster's CPUs)")
    sub.add_argument("--backend", choices=("local", "ray"), default="local", help="where trials run (default local)")
    sub.add_argument("--address", metavar="ADDR", help="with --backend ray: the cluster (default: a local Ray)")
    sub.add_argument("--out", metavar="DIR", help="the campaign folder (default: <run.runs_dir>/experiment-seed<SEED>)")
    sub.add_argument(
        "--profile", choices=("ideal", "realistic"), help="disturbance profile (default: disturbances.profile)"
    )
    sub.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    sub.set_defaults(func=cmd_experiment)

    sub = _add_command(
        commands,
        "report",
        "write a campaign's report: Table I, Table II, failures by cause, plots",
        "Read DIR/results.jsonl and write DIR/report: Table I (P-Nav, P-Grasp, D-Nav, D-Grasp, Task) and "
        "Table II (time per stage) in the paper's layout with its figures beside ours, as markdown and CSV; "
        "the failures by cause; and plots of the success per set, the time per stage and the pick and drop "
        "points on the world.",
        ["autotrans report runs/paper"],
        [common],
    )
    sub.add_argument("folder", metavar="DIR", help="a campaign folder (autotrans experiment --out DIR)")
    sub.set_defaults(func=cmd_report)
    return parser


# --------------------------------------------------------------------------------------------------
# main
# --------------------------------------------------------------------------------------------------


def _print_problems(problems: Sequence[str]) -> None:
    for problem in problems:
        print(f"autotrans: {problem}", file=sys.stderr)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status.

    This is the one place where a KeyboardInterrupt (Ctrl-C, at any moment after start-up) becomes
    exit status 130 with one line, where InputError becomes its lines and exit status 2, and where
    argparse's errors become one line and exit status 2.
    """
    try:
        with INTERRUPTS.installed():
            INTERRUPTS.check()  # a Ctrl-C that an import swallowed before main() began
            code = _main(list(sys.argv[1:] if argv is None else argv))
            INTERRUPTS.check()
            return code
    except KeyboardInterrupt:
        print("autotrans: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BaseException:
        if INTERRUPTS.seen:  # e.g. an ImportError that a swallowed Ctrl-C left behind
            print("autotrans: interrupted", file=sys.stderr)
            return EXIT_INTERRUPTED
        raise


def _main(argv: list[str]) -> int:
    parser = build_parser()
    if not argv:
        parser.print_help()
        return EXIT_BAD_INPUT  # as argparse does for a missing argument: no command is a usage error
    try:
        args = parser.parse_args(argv)
    except UsageError as error:
        print(error, file=sys.stderr)
        return EXIT_BAD_INPUT
    except SystemExit as stop:  # --help and --version
        return int(stop.code or 0) if not isinstance(stop.code, str) else EXIT_BAD_INPUT
    if getattr(args, "func", None) is None:
        helped = getattr(args, "subcommands", parser)  # `autotrans sim` alone: the group's help
        helped.print_help()
        return EXIT_BAD_INPUT
    try:
        from autotrans.engine.catalog import tree_search_path

        config_file = args.config if args.config is not None else args.global_config
        config = config_loading.load(config_file, [*args.global_set, *args.set])
        args.tree_search_path = tree_search_path([*args.global_trees, *args.trees])
        if getattr(args, "uses_tree", False):
            _resolve_tree_name(args, config)
        return int(args.func(args, config))
    except InputError as error:
        _print_problems(error.problems)
        return EXIT_BAD_INPUT
    except BrokenPipeError:
        # The reader went away (e.g. `autotrans nodes | head`): not an error of ours.
        sys.stderr.close()
        return EXIT_OK
    except OSError as error:
        # The last net for a file the commands did not check first (a folder made or a file opened
        # by hand): still one line naming it. Errors without a file are bugs, and keep their traceback.
        if error.filename is None:
            raise
        print(f"autotrans: {error.filename}: {error.strerror or error}; check the path", file=sys.stderr)
        return EXIT_BAD_INPUT


if __name__ == "__main__":
    sys.exit(main())
