"""The ``autotrans`` command: list, check, render and run trees; list nodes; show the configuration.

Exit status: 0 when the command did what was asked (a run: the tree returned SUCCESS), 1 when a
run failed (FAILURE, or its time budget ran out), 2 on bad input (a broken tree file, an unknown
node, a bad config value...), reported as one line per problem on stderr, without a traceback.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from autotrans import __version__, config_loading
from autotrans.config import Config
from autotrans.errors import InputError
from autotrans.files import write_atomic, write_json_atomic

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT = 0, 1, 2
EXIT_INTERRUPTED = 130  # 128 + SIGINT, as shells report a run ended by Ctrl-C


# --------------------------------------------------------------------------------------------------
# Commands
# --------------------------------------------------------------------------------------------------


def cmd_list(args: argparse.Namespace, config: Config) -> int:
    """Print the named trees with their files and descriptions."""
    from autotrans.engine.catalog import named_trees
    from autotrans.resources import trees_dir

    trees, problems = named_trees(config=config.engine)
    if not trees and not problems:
        print(f"no named trees in {trees_dir()}")
    width = max((len(t.tree_id) for t in trees), default=0)
    for tree in trees:
        marker = "*" if tree.main else " "
        print(f"{marker} {tree.tree_id:<{width}}  {tree.file.name:<24} {tree.description}")
    if trees:
        print("\n* = the file's main tree; `autotrans run NAME` takes a tree ID or a file name")
    for problem in problems:
        print(f"warning: {problem}", file=sys.stderr)
    return EXIT_OK


def cmd_check(args: argparse.Namespace, config: Config) -> int:
    """Check tree files as the loader does."""
    from autotrans.engine.catalog import tree_files
    from autotrans.engine.loader import build, choose_main, read_document

    paths = [Path(p) for p in args.paths] or tree_files()
    problems: list[str] = []
    for path in paths:
        if path.is_dir():
            paths.extend(sorted(path.glob("*.xml")))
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


def cmd_render(args: argparse.Namespace, config: Config) -> int:
    """Render a tree as text, unicode, dot, svg or png."""
    from autotrans.engine.render import render

    loaded = _load(args.name, args.tree, config)
    output = render(loaded.root, args.format, name=loaded.tree_id)
    if args.output:
        write_atomic(Path(args.output), output)
        print(f"wrote {args.output}")
    elif isinstance(output, bytes):
        raise InputError(f"--format {args.format} is binary; give -o FILE")
    else:
        sys.stdout.write(output if output.endswith("\n") else output + "\n")
    return EXIT_OK


def cmd_run(args: argparse.Namespace, config: Config) -> int:
    """Run a tree as one trial (``autotrans.experiments``) and print how it ended and what it found."""
    from autotrans.experiments import TrialInterrupted, TrialSpec, run_trial

    where = "two numbers X,Y in world metres"
    spec = TrialSpec(
        tree=args.name,
        tree_id=args.tree,
        config=config,
        seed=args.seed,
        world=args.world,
        objects=args.objects,
        pick=_point(_parse_numbers(args.pick, "--pick", where, "34,17.5")) if args.pick else None,
        drop=_point(_parse_numbers(args.drop, "--drop", where, "50,5.5")) if args.drop else None,
        start=args.at,
        gui=args.gui,
        blackboard=_parse_bb(args.bb),
        time_budget_s=args.budget,
        out=Path(args.out) if args.out else None,
        force=args.force,
        record=Path(args.record) if args.record else None,
    )
    try:
        result = run_trial(spec, on_tick=_Watch(args.speed) if args.watch else None)
    except TrialInterrupted as interrupted:
        _print_trial(interrupted.result)
        return EXIT_INTERRUPTED
    _print_trial(result)
    return EXIT_OK if result.succeeded else EXIT_FAILED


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
    print(f"run folder: {result.folder}")
    if result.recording is not None:
        print(f"recording: {result.recording}")


def _point(values: tuple[float, ...]) -> tuple[float, float]:
    return values[0], values[1]


def cmd_nodes(args: argparse.Namespace, config: Config) -> int:
    """List the registered nodes, or write them as a Groot2 palette."""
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
    import numpy as np

    from autotrans.interfaces import PointCloud
    from autotrans.randomness import RandomStreams
    from autotrans.skills.grasping.detector import STAGES, check_config, detect_grasps
    from autotrans.skills.grasping.scoring import PART_NAMES
    from autotrans.skills.perception.cloud_io import read_cloud

    check_config(config.grasping, config.gripper)
    cloud = read_cloud(args.cloud)
    if args.viewpoint is not None:
        viewpoint = np.array(_parse_numbers(args.viewpoint, "--viewpoint", "three numbers X,Y,Z", "0,0,0"))
        cloud = PointCloud(cloud.points, cloud.frame, viewpoint[None, :], None, cloud.normals, cloud.stamp)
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
    if args.output:
        from autotrans.pictures import grasp_picture

        grasp_picture(cloud, result.grasps, config.gripper, args.output, highlight=args.top)
        print(f"wrote {args.output}")
    return EXIT_OK if result.grasps else EXIT_FAILED


def cmd_sim_show(args: argparse.Namespace, config: Config) -> int:
    """Build a scene and save a picture of it."""
    with _open_session(args, config, robot_at=args.at) as session:
        # Let the robot settle on its wheels and the arm reach its home pose before the picture.
        session.world.step_for(config.scene.show_settle_s)
        output = Path(args.output)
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

    folder.mkdir(parents=True, exist_ok=True)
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


def cmd_config(args: argparse.Namespace, config: Config) -> int:
    """Print the effective configuration as TOML."""
    sys.stdout.write(config_loading.to_toml(config))
    return EXIT_OK


# --------------------------------------------------------------------------------------------------
# Helpers
# --------------------------------------------------------------------------------------------------


def _load(name: str, tree_id: str | None, config: Config) -> Any:
    from autotrans.engine.catalog import resolve
    from autotrans.engine.loader import load

    path, named_id = resolve(name, config=config.engine)
    return load(path, tree_id or named_id, config=config.engine)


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


def _parse_numbers(text: str, option: str, what: str, example: str) -> tuple[float, ...]:
    """Comma-separated numbers of an option; ``what`` names how many and which (e.g. "two numbers X,Y")."""
    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError:
        values = ()
    if len(values) != what.count(",") + 1:
        raise InputError(f"{option} {text!r}: expected {what}, e.g. {option} {example}")
    return values


def _unicode_ok() -> bool:
    return (sys.stdout.encoding or "").lower().replace("-", "") == "utf8"


class _Watch:
    """``--watch``: redraw the tree with its statuses after each tick that changed something."""

    def __init__(self, speed: float) -> None:
        self.speed = speed
        self.start = time.perf_counter()
        self.last = ""

    def __call__(self, runner: Any) -> None:
        from autotrans.engine.render import to_text

        picture = to_text(runner.root, unicode=_unicode_ok(), show_status=True)
        if picture != self.last:
            clear = "\x1b[H\x1b[2J" if sys.stdout.isatty() else "\n"
            sys.stdout.write(f"{clear}t = {runner.clock.now():8.3f} s  tick {runner.ticks}\n{picture}")
            sys.stdout.flush()
            self.last = picture
        if self.speed > 0:
            ahead = runner.clock.now() / self.speed - (time.perf_counter() - self.start)
            if ahead > 0:
                time.sleep(ahead)


def build_parser() -> argparse.ArgumentParser:
    """The command-line parser."""
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--config", metavar="FILE", help="TOML file of config overrides")
    common.add_argument(
        "--set",
        metavar="SECTION.KEY=VALUE",
        action="append",
        default=[],
        help="override one config value (repeatable), e.g. --set engine.tick_rate_hz=20",
    )

    parser = argparse.ArgumentParser(
        prog="autotrans",
        description="Open-world transport for a mobile "
        "manipulator in simulation: behaviour trees over grasping and navigation.",
    )
    parser.add_argument("--version", action="version", version=f"autotrans {__version__}")
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    world = argparse.ArgumentParser(add_help=False)
    world.add_argument(
        "--world",
        help="a world of assets/worlds, or a world file (default: scene.world, dock; "
        "`run` uses a world when any of these options is given, or when the tree needs the robot)",
    )
    world.add_argument(
        "--objects",
        choices=("bags", "garbage", "tools", "fruits"),
        help="the object set piled at the pick point (default: scene.object_set, garbage)",
    )
    world.add_argument("--seed", type=int, default=0, help="fixes the pile, sensor noise, wind, odometry")
    world.add_argument("--pick", metavar="X,Y", help="pick point (default: the world's)")
    world.add_argument("--drop", metavar="X,Y", help="drop point, where the bin stands (default: the world's)")
    world.add_argument("--gui", action="store_true", help="open PyBullet's window")

    sub = commands.add_parser("list", parents=[common], help="list the named trees")
    sub.set_defaults(func=cmd_list)

    sub = commands.add_parser("check", parents=[common], help="check tree files (default: all of trees/)")
    sub.add_argument("paths", nargs="*", metavar="PATH", help="tree files or folders")
    sub.set_defaults(func=cmd_check)

    sub = commands.add_parser("render", parents=[common], help="draw a tree as text, unicode, dot, svg or png")
    sub.add_argument("name", metavar="NAME|FILE", help="a tree ID, a file stem in trees/, or a path")
    sub.add_argument("--tree", metavar="ID", help="which tree of the file (default: its main tree)")
    sub.add_argument("--format", default="text", choices=("text", "unicode", "dot", "svg", "png"))
    sub.add_argument("-o", "--output", metavar="FILE", help="write to FILE instead of the terminal")
    sub.set_defaults(func=cmd_render)

    sub = commands.add_parser("run", parents=[common, world], help="run a tree to its end")
    sub.add_argument("name", metavar="NAME|FILE", help="a tree ID, a file stem in trees/, or a path")
    sub.add_argument("--tree", metavar="ID", help="which tree of the file (default: its main tree)")
    sub.add_argument(
        "--bb",
        metavar="KEY=VALUE",
        action="append",
        default=[],
        help="set a root blackboard entry before the run (repeatable)",
    )
    sub.add_argument("--out", metavar="DIR", help="run folder (default: runs/<tree>-<time>)")
    sub.add_argument("--force", action="store_true", help="write into --out even when the folder is not empty")
    sub.add_argument("--budget", type=float, metavar="SECONDS", help="simulated-time budget (run.time_budget_s)")
    sub.add_argument("--watch", action="store_true", help="show the live tree with statuses")
    sub.add_argument(
        "--speed",
        type=float,
        default=1.0,
        metavar="X",
        help="with --watch: simulated seconds per wall second (0 = as fast as possible)",
    )
    sub.add_argument(
        "--at",
        default="start",
        choices=("start", "pick", "drop"),
        help="in a world: where the robot starts (default: the world's start)",
    )
    sub.add_argument("--record", metavar="FILE.gif", help="record a chase-camera GIF of the run (implies a world)")
    sub.set_defaults(func=cmd_run)

    sub = commands.add_parser("nodes", parents=[common], help="list the node types trees may use")
    sub.add_argument("--groot", metavar="FILE", help="write a TreeNodesModel for Groot2's palette")
    sub.add_argument("--with-builtins", action="store_true", help="with --groot: include BT.CPP's built-ins")
    sub.set_defaults(func=cmd_nodes)

    sub = commands.add_parser("grasps", parents=[common], help="detect grasps in a PCD or PLY point-cloud file")
    sub.add_argument("cloud", metavar="CLOUD", help="a .pcd (ascii, binary, binary_compressed) or .ply file")
    sub.add_argument(
        "--viewpoint",
        metavar="X,Y,Z",
        help="camera position in the cloud's frame (default: the file's VIEWPOINT); normals are turned toward it",
    )
    sub.add_argument("--top", type=int, default=10, metavar="N", help="grasps to print and highlight (default 10)")
    sub.add_argument("--seed", type=int, default=0, help="seed of the sampling (default 0)")
    sub.add_argument("--json", metavar="FILE", help="write every grasp, the timings and the counts as JSON")
    sub.add_argument("-o", "--output", metavar="PICTURE.png", help="draw the cloud and the grasps")
    sub.set_defaults(func=cmd_grasps)

    sim = commands.add_parser("sim", help="the simulated world on its own")
    sim_commands = sim.add_subparsers(dest="sim_command", required=True, metavar="COMMAND")
    sub = sim_commands.add_parser("show", parents=[common, world], help="build a scene and save a picture of it")
    sub.add_argument("-o", "--output", default="scene.png", metavar="PICTURE.png", help="default scene.png")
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

    sub = commands.add_parser("config", parents=[common], help="print the effective configuration as TOML")
    sub.set_defaults(func=cmd_config)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        config = config_loading.load(args.config, args.set)
        return int(args.func(args, config))
    except InputError as error:
        for problem in error.problems:
            print(f"autotrans: {problem}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("autotrans: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # The reader went away (e.g. `autotrans nodes | head`): not an error of ours.
        sys.stderr.close()
        return EXIT_OK


if __name__ == "__main__":
    sys.exit(main())
