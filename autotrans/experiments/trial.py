"""One trial: a typed spec in, a typed result out, the run folder written on the way.

:func:`run_trial` is the trial protocol that the command line (``autotrans run``) and campaigns share:
check every input and output path, load the tree, decide whether it needs the world, build the world
(or a plain clock) and, for a tree that navigates, the navigation stack on the prior map
(``navigation.map_file``, localised at the robot's start pose and updated every control period),
run the tree (the grasp attempts classified from the world's ground truth when the tree's nodes use it),
and write the run folder (``tree.dot``, ``trace.jsonl``,
``result.json``, and the recording when asked). A :class:`TrialSpec` is a frozen, picklable value and
the result is a pure function of it: the same spec gives the same ``result.json`` apart from the
wall-clock fields (``wall_time_s``).

In a world, the trial also gives the task trees their goals: the root entries ``pick_goal`` and
``drop_goal`` are the poses where the robot works at the pick and the drop point
(:func:`autotrans.sim.session.approach_pose`, facing the point from the world's start or along the
given yaw), unless ``--bb`` sets them. A pick or drop point off the prior map or without room in the
world is refused before the world is built. A run in a world also writes ``metrics.json``
(:func:`autotrans.experiments.metrics.run_metrics`) and, for a tree that navigates, ``map.png``
(the prior map with the driven path, the points and where each object ended).
"""

from __future__ import annotations

import dataclasses
import math
import re
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

import py_trees

from autotrans.behaviours.base import PortedNode
from autotrans.behaviours.ports import ROOT_SCOPE, PortError, Ref
from autotrans.config import Config
from autotrans.engine.loader import LoadedTree
from autotrans.engine.runner import (
    INTERRUPTED,
    PlainClock,
    RunInterrupted,
    Runner,
    RunResult,
    Trace,
    unmet_requirements,
)
from autotrans.errors import InputError
from autotrans.experiments.outputs import (
    check_run_folder,
    make_unique_run_folder,
    write_failure,
)
from autotrans.files import check_output_dir, write_atomic, write_json_atomic
from autotrans.interfaces import Pose2D
from autotrans.randomness import RandomStreams

#: A blackboard name as a tree file writes it inside {...}: identifiers separated by '/', '@' for the root scope.
BLACKBOARD_NAME = re.compile(r"^@?/?[A-Za-z_][A-Za-z0-9_]*(/[A-Za-z_][A-Za-z0-9_]*)*$")

#: What a run without a world provides to the nodes.
PLAIN_RESOURCES = frozenset({"clock", "config", "random"})


@dataclass(frozen=True)
class TrialSpec:
    """Everything that fixes a trial (frozen and picklable, so a campaign can make one per trial).

    Attributes:
        tree: a tree ID, a file stem in ``trees/``, or a path to a tree file.
        tree_id: which tree of the file (default: its main tree).
        config: the configuration.
        seed: fixes the pile, the sensor noise, the wind, the odometry and the nodes' random streams.
        world: a world name or file; None = ``scene.world`` when the trial uses a world.
        objects: the object set piled at the pick point; None = ``scene.object_set``.
        pick: the pick point (x, y) or (x, y, yaw) in world metres (yaw: the heading the robot works facing the
            point along; default the heading from the world's start toward it); None = the world's.
        drop: the drop point (x, y) or (x, y, yaw), where the bin stands; None = the world's.
        start: where the robot starts: the world's ``start``, at work at the ``pick`` or ``drop`` point, at an
            explicit world pose (checked to leave room for the base at any heading), or ``auto``: at the
            pick point for a tree that uses the robot but does not navigate (it cannot get there itself),
            else at the world's start.
        gui: open PyBullet's window.
        blackboard: root blackboard entries set before the run, as (key, text) pairs.
        time_budget_s: the simulated-time budget; None = ``run.time_budget_s``.
        out: the run folder; None = a new folder ``<run.runs_dir>/<tree>-<UTC time>``.
        force: write into ``out`` even when it is not empty.
        record: write a recording of the run here, ``.gif`` or ``.mp4`` (the trial then uses a world).
        record_view: the recording's camera: ``chase`` (behind the robot) or ``top`` (from above).
        log: write a rerun log (``.rrd``) of the run here (the trial then uses a world).
    """

    tree: str
    tree_id: str | None = None
    config: Config = field(default_factory=Config)
    seed: int = 0
    world: str | None = None
    objects: str | None = None
    pick: tuple[float, ...] | None = None
    drop: tuple[float, ...] | None = None
    start: str | Pose2D = "auto"
    gui: bool = False
    blackboard: tuple[tuple[str, str], ...] = ()
    time_budget_s: float | None = None
    out: Path | None = None
    force: bool = False
    record: Path | None = None
    record_view: str = "chase"
    log: Path | None = None

    def world_asked(self) -> bool:
        """Whether an option asks for the world (any world option, the window, a recording, or a start pose)."""
        options = (self.world, self.objects, self.pick, self.drop, self.record, self.log)
        return any(option is not None for option in options) or self.gui or isinstance(self.start, Pose2D)


@dataclass(frozen=True)
class TrialResult:
    """How a trial ended, and where its folder is.

    Attributes:
        spec: the trial's spec.
        tree_id: the tree that ran.
        file: its file.
        folder: the run folder.
        run: the runner's result (status, reason, ticks, times, node summaries and error codes).
        blackboard: every blackboard entry at the end, JSON-ready.
        world: the world's name and ground truth at the end (objects in the bin, basket, on the floor;
            the robot's pose and collisions); None without a world.
        recording: the recording written, if any.
        log: the rerun log written, if any.
        attempts: each grasp attempt (index, class, object, source, destination, stage times), as
            :meth:`~autotrans.skills.manipulation.attempts.AttemptRecord.as_dict`; None when the run
            classified none (no world, or no node that uses the ground truth).
        goals: each navigation goal Navigate was given (plans, reasons, reached, times), as
            :meth:`~autotrans.behaviours.resources.GoalRecord.as_dict`; None in a run without a world.
        work_poses: the goals the trial gave the tree, ``pick_goal`` and ``drop_goal`` as [x, y, yaw]; None
            without a world.
        path: the driven path, sampled every ``task.path_period_s``: ``t`` (simulated s), ``true`` and
            ``estimated`` ([x, y, yaw] each); None for a tree that does not navigate.
    """

    spec: TrialSpec
    tree_id: str
    file: str
    folder: Path
    run: RunResult
    blackboard: dict[str, Any]
    world: dict[str, Any] | None
    recording: Path | None
    attempts: list[dict[str, Any]] | None = None
    log: Path | None = None
    goals: list[dict[str, Any]] | None = None
    work_poses: dict[str, list[float]] | None = None
    path: dict[str, list[Any]] | None = None

    @property
    def status(self) -> str:
        """SUCCESS, FAILURE, BUDGET or INTERRUPTED."""
        return self.run.status

    @property
    def succeeded(self) -> bool:
        """Whether the tree returned SUCCESS."""
        return self.run.succeeded

    def as_dict(self) -> dict[str, Any]:
        """The content of ``result.json``."""
        spec = self.spec
        summary: dict[str, Any] = {
            "tree": self.tree_id,
            "file": self.file,
            "seed": spec.seed,
            **self.run.as_dict(),
            "trial": {
                "world": spec.world,
                "objects": spec.objects,
                "pick": list(spec.pick) if spec.pick else None,
                "drop": list(spec.drop) if spec.drop else None,
                "start": spec.start if isinstance(spec.start, str) else [spec.start.x, spec.start.y, spec.start.yaw],
                **(self.work_poses or {}),
                "time_budget_s": _budget(spec),
                "blackboard": dict(spec.blackboard),
            },
            "blackboard": self.blackboard,
        }
        if self.world is not None:
            summary["world"] = self.world
        if self.attempts is not None:
            summary["attempts"] = self.attempts
        if self.goals is not None:
            summary["navigation"] = self.goals
        if self.path is not None:
            summary["path"] = self.path
        if self.recording is not None:
            summary["recording"] = str(self.recording)
        if self.log is not None:
            summary["log"] = str(self.log)
        return summary


class TrialInterrupted(KeyboardInterrupt):
    """Ctrl-C during a trial: ``result.json`` says INTERRUPTED and the trace is closed; ``result`` is the trial's."""

    def __init__(self, result: TrialResult) -> None:
        super().__init__(result.run.reason)
        self.result = result


def _budget(spec: TrialSpec) -> float:
    return spec.config.run.time_budget_s if spec.time_budget_s is None else spec.time_budget_s


def _checked_config(spec: TrialSpec) -> Config:
    budget = _budget(spec)
    if not math.isfinite(budget) or budget <= 0:
        raise InputError(f"time budget {budget}: give a finite number of simulated seconds above 0, e.g. --budget 60")
    if spec.time_budget_s is None:
        return spec.config
    return dataclasses.replace(spec.config, run=dataclasses.replace(spec.config.run, time_budget_s=budget))


def _root_key(key: str) -> str:
    return ROOT_SCOPE.resolve(key.removeprefix("@")).key


def check_blackboard(spec: TrialSpec, loaded: LoadedTree) -> dict[str, str]:
    """The spec's blackboard entries by absolute key, each checked against the ports that read it.

    Raises:
        InputError: for a key that is no blackboard name, or a value a reading port cannot convert
            (naming the node and its file:line).
    """
    values: dict[str, str] = {}
    problems: list[str] = []
    for key, text in spec.blackboard:
        if not BLACKBOARD_NAME.match(key):
            problems.append(
                f"--bb {key}={text}: {key!r} is not a blackboard name; use letters, digits and _ "
                "(not starting with a digit), e.g. --bb goal=1;2;0"
            )
            continue
        values[_root_key(key)] = text
    for node in loaded.root.iterate():
        if not isinstance(node, PortedNode):
            continue
        for port in node.PORTS:
            binding = node.bindings.get(port.name)
            if not (port.direction.reads and isinstance(binding, Ref) and binding.key in values):
                continue
            if port.type is str or port.port_type is None:
                continue
            text = values[binding.key]
            try:
                port.convert(text)
            except PortError as error:
                place = f"{node.source}: " if node.source else ""
                problems.append(
                    f"--bb {binding.user_key}={text}: {place}{node.NODE_ID} '{node.name}' reads it "
                    f"as {port.name}, and {error}"
                )
    if problems:
        raise InputError(problems)
    return values


def model_defaults(loaded: LoadedTree) -> dict[str, str]:
    """The main tree's TreeNodesModel defaults, by root key, for the entries its ports name.

    A SubTree instance gets its model's defaults for the ports it leaves unmapped (the loader); a tree run
    as the main tree gets them here, so that ``autotrans run ClearArea`` needs no ``--bb`` for ports
    with defaults. ``--bb`` overrides them. Defaults that are references (``{key}``) are not entries.
    """
    model = loaded.document.subtree_models.get(loaded.tree_id)
    if model is None:
        return {}
    return {
        _root_key(name): default
        for name, (direction, default) in model.ports.items()
        if direction.reads and default is not None and not default.strip().startswith("{")
    }


def _load(spec: TrialSpec, config: Config) -> LoadedTree:
    from autotrans.engine.catalog import resolve
    from autotrans.engine.loader import load

    path, named_id = resolve(spec.tree, config=config.engine)
    return load(path, spec.tree_id or named_id, config=config.engine)


def check_outputs(spec: TrialSpec, config: Config) -> None:
    """Check every path the trial would write, before any work.

    Raises:
        InputError: naming the path and the fix.
    """
    if spec.out is not None:
        check_run_folder(spec.out, "run folder (--out)", spec.force)
    else:
        check_output_dir(Path(config.run.runs_dir), "runs folder (run.runs_dir)")
    if spec.record is not None:
        from autotrans.experiments.recording import check_recording

        check_recording(spec.record, spec.record_view)
    if spec.log is not None:
        from autotrans.experiments.rerun_log import check_rerun_log

        check_rerun_log(spec.log)


class _Folder:
    """The run folder being written: what was made, so a refused trial can take it back."""

    def __init__(self, spec: TrialSpec, config: Config, tree_id: str) -> None:
        if spec.out is not None:
            self.created = not spec.out.exists()
            self.path = spec.out
            self.path.mkdir(parents=True, exist_ok=True)
        else:
            self.path = make_unique_run_folder(Path(config.run.runs_dir), tree_id)
            self.created = True
        self.written: list[Path] = []

    def write(self, name: str, content: str) -> None:
        write_atomic(self.path / name, content)
        self.written.append(self.path / name)

    def write_json(self, name: str, data: Any) -> None:
        write_json_atomic(self.path / name, data)
        self.written.append(self.path / name)

    def open_trace(self) -> IO[str]:
        path = self.path / "trace.jsonl"
        stream = open(path, "w", encoding="utf-8")  # noqa: SIM115 - closed by run_trial
        self.written.append(path)
        return stream

    def open_btlog(self) -> IO[bytes]:
        path = self.path / "trace.btlog"
        stream = open(path, "wb")  # noqa: SIM115 - closed by run_trial
        self.written.append(path)
        return stream

    def take_back(self) -> None:
        """Remove what this trial wrote (the trial was refused: nothing half-written stays)."""
        for path in self.written:
            path.unlink(missing_ok=True)
        if self.created:
            try:
                self.path.rmdir()
            except OSError:
                pass  # someone else put files there meanwhile; leave them


@contextmanager
def _writing(path: Path) -> Iterator[None]:
    """Turn a write error under ``path`` into one line for the user."""
    try:
        yield
    except OSError as error:
        raise write_failure(Path(error.filename) if error.filename else path, error) from None


def run_trial(spec: TrialSpec, on_tick: Callable[[Runner], None] | None = None) -> TrialResult:
    """Run one trial and write its run folder.

    Args:
        spec: the trial.
        on_tick: called after every tick with the runner (``--watch`` draws the tree); not part of the
            result.

    Returns:
        How the trial ended; ``result.json`` in ``result.folder`` holds :meth:`TrialResult.as_dict`.

    Raises:
        InputError: for bad input (tree, blackboard values, world options, output paths) before the run
            starts, with nothing left written; or when a file cannot be written.
        TrialInterrupted: on Ctrl-C, from the moment the run folder exists (world construction included),
            after ``result.json`` (status INTERRUPTED) and the trace's closing record were written.
    """
    config = _checked_config(spec)
    check_outputs(spec, config)
    # py_trees' blackboard is process-global: a trial starts from an empty one, so earlier trials
    # in the same process cannot leak into its result.
    py_trees.blackboard.Blackboard.clear()
    loaded = _load(spec, config)
    seeds = {**model_defaults(loaded), **check_blackboard(spec, loaded)}
    prior_map = _navigation_map(config) if "navigation" in loaded.requires else None
    in_world = spec.world_asked() or bool({"robot", "navigation", "ground_truth"} & loaded.requires)
    if in_world:
        check_points(spec, config, prior_map)
    if not in_world:
        problems = unmet_requirements(loaded.root, PLAIN_RESOURCES, "a run without a world")
        if problems:
            raise InputError(problems)
    with _writing(spec.out or Path(config.run.runs_dir)):
        folder = _Folder(spec, config, loaded.tree_id)
    try:
        return _run_in_folder(spec, config, loaded, seeds, in_world, folder, on_tick, prior_map)
    except InputError:
        folder.take_back()
        raise


def check_points(spec: TrialSpec, config: Config, prior_map: Any = None) -> None:
    """Refuse, before the world is built, a pick or drop point off the prior map or without room in the world.

    Raises:
        InputError: one line per bad point, naming it, the world or map and the fix.
    """
    from autotrans.sim.worlds import load_world

    problems: list[str] = []
    world = None
    for name, point in (("pick", spec.pick), ("drop", spec.drop)):
        if point is None:
            continue
        if len(point) not in (2, 3) or not all(math.isfinite(value) for value in point):
            problems.append(f"--{name} {point}: give two or three finite numbers X,Y[,YAW] (m, rad)")
            continue
        x, y = point[0], point[1]
        if prior_map is not None and not prior_map.geometry.contains_point(x, y):
            problems.append(
                f"--{name} {x:g},{y:g}: off the prior map ({config.navigation.map_file}); give a point on it"
            )
            continue
        world = world or load_world(spec.world or config.scene.world)
        scene = config.scene
        radius = scene.pile_radius if name == "pick" else math.hypot(*scene.bin_size[:2]) / 2
        if not world.is_free(x, y, radius=radius):
            what = "the pile" if name == "pick" else "the bin"
            problems.append(
                f"--{name} {x:g},{y:g}: inside an obstacle or too near one in world {world.name!r} (no room for "
                f"{what}, radius {radius:.2f} m); move it into free street space"
            )
    if problems:
        raise InputError(problems)


def work_poses(session: Any, spec: TrialSpec, config: Config) -> dict[str, Pose2D]:
    """Where the robot works at the pick and the drop point: ``pick_goal`` and ``drop_goal`` (map = world frame).

    Each faces its point along the spec's yaw when given, else from the world's start
    (:func:`autotrans.sim.session.approach_pose`, which keeps the base clear of the objects as they lie).
    """
    from autotrans.sim.session import approach_pose

    poses = {}
    for name, point in (("pick", spec.pick), ("drop", spec.drop)):
        scene = session.scene
        if point is not None and len(point) == 3:
            target = scene.pick if name == "pick" else scene.drop
            yaw = point[2]
            # approach_pose faces the point from the scene's start: put a start behind it along yaw.
            behind = Pose2D(target[0] - math.cos(yaw), target[1] - math.sin(yaw), yaw)
            scene = dataclasses.replace(scene, start=behind)
        poses[f"{name}_goal"] = approach_pose(scene, config, name)
    return poses


def _pose_text(pose: Pose2D) -> str:
    return f"{pose.x:.6f};{pose.y:.6f};{pose.yaw:.6f}"


class _PathRecorder:
    """The driven path, true (the world) and estimated (the localisation), every ``period`` simulated seconds."""

    def __init__(self, session: Any, period: float) -> None:
        self.session, self.period = session, period
        self.next_at = 0.0
        self.path: dict[str, list[Any]] = {"t": [], "true": [], "estimated": []}

    def on_tick(self, runner: Runner) -> None:
        now = runner.clock.now()
        navigation = runner.resources.navigation
        if now + 1e-9 < self.next_at or navigation is None:
            return
        self.next_at = now + self.period
        true, estimated = self.session.robot.base_pose(), navigation.pose()
        self.path["t"].append(round(now, 3))
        self.path["true"].append([round(true.x, 4), round(true.y, 4), round(true.yaw, 4)])
        self.path["estimated"].append([round(estimated.x, 4), round(estimated.y, 4), round(estimated.yaw, 4)])


def _run_in_folder(
    spec: TrialSpec,
    config: Config,
    loaded: LoadedTree,
    seeds: dict[str, str],
    in_world: bool,
    folder: _Folder,
    on_tick: Callable[[Runner], None] | None,
    prior_map: Any = None,
) -> TrialResult:
    from autotrans.engine.btlog import BtLogTrace
    from autotrans.engine.groot import treenodes_model
    from autotrans.engine.registry import default_registry
    from autotrans.engine.render import to_dot

    with _writing(folder.path):
        folder.write("tree.dot", to_dot(loaded.root, loaded.tree_id))
        stream = folder.open_trace()
        btlog = folder.open_btlog()
    trace = BtLogTrace(stream, loaded, btlog, treenodes_model(default_registry(), include_builtins=True))
    hooks: list[Callable[[Runner], None]] = [] if on_tick is None else [on_tick]
    session: Any = None
    recorder: Any = None
    rerun_log: Any = None
    runner: Runner | None = None
    path_recorder: _PathRecorder | None = None
    work: dict[str, list[float]] | None = None
    try:
        try:
            if in_world:
                session = _open_session(dataclasses.replace(spec, start=start_place(spec, loaded)), config)
            if session is not None and prior_map is not None:
                work = {name: [pose.x, pose.y, pose.yaw] for name, pose in work_poses(session, spec, config).items()}
                seeds = {**{_root_key(name): _pose_text(Pose2D(*pose)) for name, pose in work.items()}, **seeds}
            runner, recorder = _make_runner(spec, config, loaded, session, trace, _run_hooks(hooks), prior_map)
            if session is not None and prior_map is not None:
                path_recorder = _PathRecorder(session, config.task.path_period_s)
                hooks.append(path_recorder.on_tick)
            if spec.log is not None:
                from autotrans.experiments.rerun_log import RerunLog

                rerun_log = RerunLog(spec.log, session, runner, config)
                hooks.append(rerun_log.on_tick)
            hooks.append(lambda runner: trace.after_tick(runner.clock.now()))
            runner.seed_blackboard(seeds)
            run = runner.run()
        except RunInterrupted as interrupted:
            run = interrupted.result
        except KeyboardInterrupt:
            # Before the runner started (building the world): close the trace here.
            when = "while building the world" if in_world and session is None else "before the first tick"
            run = RunResult(INTERRUPTED, f"interrupted (Ctrl-C) {when}", 0, 0.0, 0.0)
            opened = {"tick": 0, "t_sim": 0.0, "tree": loaded.tree_id, "file": str(loaded.document.path)}
            trace.write({"type": "start", **opened})
            closing = run.as_dict()
            del closing["summaries"], closing["errors"]
            trace.write({"type": "end", **opened, **closing})
        world = None if session is None else _world_at_end(session, spec, config)
        recording = None
        if recorder is not None and run.status != INTERRUPTED:
            with _writing(recorder.path):
                recording = recorder.finish(run.status)  # the last frame, also for trees that take no simulated time
        elif recorder is not None:
            recorder.abort()
        recorder = None
        log = None
        if rerun_log is not None:
            with _writing(rerun_log.path):
                log = rerun_log.finish()
            rerun_log = None
        result = TrialResult(
            spec,
            loaded.tree_id,
            str(loaded.document.path),
            folder.path,
            run,
            {} if runner is None else runner.blackboard_snapshot(),
            world,
            recording,
            _attempts(runner, session),
            log,
            _goals(runner, session),
            work,
            None if path_recorder is None else path_recorder.path,
        )
        with _writing(folder.path):
            folder.write_json("result.json", result.as_dict())
            if session is not None:
                _write_task_outputs(folder, result, prior_map)
    finally:
        if recorder is not None:
            recorder.abort()  # the run broke off: no half-written recording
        if rerun_log is not None:
            rerun_log.abort()
        stream.close()
        btlog.close()
        if session is not None:
            session.close()
    if run.status == INTERRUPTED:
        raise TrialInterrupted(result)
    return result


@dataclass(frozen=True)
class SessionRun:
    """A tree run in a world built by the caller (:func:`run_in_session`).

    Attributes:
        run: the runner's result.
        attempts: the grasp attempts, classified (the log's records).
        blackboard: every blackboard entry at the end, JSON-ready.
    """

    run: RunResult
    attempts: list[Any]
    blackboard: dict[str, Any]


def run_in_session(session: Any, spec: TrialSpec, trace: IO[str] | None = None) -> SessionRun:
    """Run ``spec``'s tree in ``session``, a world the caller built and arranged (objects placed by hand).

    The spec's tree, tree ID, config, seed, blackboard and time budget are used; its world options are
    not (the session is the world), and no run folder is written. Attempts are classified against the
    session's ground truth when the tree's nodes use it.

    Raises:
        InputError: for a bad tree or blackboard value.
    """
    config = _checked_config(spec)
    py_trees.blackboard.Blackboard.clear()
    loaded = _load(spec, config)
    seeds = {**model_defaults(loaded), **check_blackboard(spec, loaded)}
    prior_map = _navigation_map(config) if "navigation" in loaded.requires else None
    runner, _ = _make_runner(spec, config, loaded, session, Trace(trace), None, prior_map)
    runner.seed_blackboard(seeds)
    run = runner.run()
    log = runner.resources.attempts
    if log.recording:
        log.finish(session.world.clock.now(), "the run ended")
    return SessionRun(run, list(log.records), runner.blackboard_snapshot())


def start_place(spec: TrialSpec, loaded: LoadedTree) -> str | Pose2D:
    """Where the robot starts: the spec's place, with ``auto`` resolved for the tree (see :class:`TrialSpec`)."""
    if spec.start != "auto":
        return spec.start
    return "pick" if "robot" in loaded.requires and "navigation" not in loaded.requires else "start"


def _open_session(spec: TrialSpec, config: Config) -> Any:
    from autotrans.sim.session import open_session

    return open_session(
        config,
        spec.seed,
        spec.world or config.scene.world,
        spec.objects or config.scene.object_set,
        spec.pick,
        spec.drop,
        gui=spec.gui or config.sim.gui,
        robot_at=spec.start,
    )


def _make_runner(
    spec: TrialSpec,
    config: Config,
    loaded: LoadedTree,
    session: Any,
    trace: Trace,
    on_tick: Callable[[Runner], None] | None,
    prior_map: Any = None,
) -> tuple[Runner, Any]:
    random = RandomStreams(spec.seed)
    if session is None:
        clock = PlainClock(config.engine.tick_rate_hz)
        return Runner(loaded, config, clock, clock.step, random=random, trace=trace, on_tick=on_tick), None
    step: Callable[[], None] = session.world.step
    recorder = None
    if spec.record is not None:
        from autotrans.experiments.recording import RunRecording

        recorder = RunRecording(session, spec.record, spec.record_view, config)
        recorder.start()  # the first frame, before the first tick
        step = recorder.wrap(step)
    navigation = None
    if prior_map is not None:
        navigation, step = _with_navigation(session, config, prior_map, random, step)
    runner = Runner(
        loaded,
        config,
        session.world.clock,
        step,
        robot=session.robot,
        navigation=navigation,
        ground_truth=_ground_truth(session, loaded),
        random=random,
        trace=trace,
        on_tick=on_tick,
    )
    truth = runner.resources.ground_truth
    if truth is not None:
        runner.resources.attempts.attach(truth, session.robot.base_matrix, config.attempts)
    return runner, recorder


def _world_at_end(session: Any, spec: TrialSpec, config: Config) -> dict[str, Any]:
    """The world's name, object set and ground truth at the end; where each object is; those left at the pick point."""
    truth: dict[str, Any] = {
        "name": session.spec.name,
        "object_set": spec.objects or config.scene.object_set,
        **session.ground_truth(),
    }
    scene = session.scene
    positions = {name: [round(float(v), 4) for v in scene.object_pose(name)[:3, 3]] for name in sorted(scene.objects)}
    radius = config.task.left_at_pick_radius
    truth["object_positions"] = positions
    truth["pick"], truth["drop"] = list(scene.pick), list(scene.drop)
    truth["left_at_pick"] = [
        name
        for name in truth["on_floor"]
        if math.hypot(positions[name][0] - scene.pick[0], positions[name][1] - scene.pick[1]) <= radius
    ]
    return truth


def _goals(runner: Runner | None, session: Any) -> list[dict[str, Any]] | None:
    """The run's navigation goals (an open one ended unreached); None without a world."""
    if runner is None or session is None:
        return None
    log = runner.resources.goals
    log.finish(session.world.clock.now())
    return [record.as_dict() for record in log.records]


def _write_task_outputs(folder: _Folder, result: TrialResult, prior_map: Any) -> None:
    """``metrics.json`` for a run in a world, and ``map.png`` when the tree navigated on a prior map."""
    from autotrans.experiments.metrics import run_metrics

    data = result.as_dict()
    folder.write_json("metrics.json", run_metrics(data, folder.path / "trace.jsonl"))
    if prior_map is not None:
        from autotrans.experiments.task_map import draw_task_map

        draw_task_map(prior_map, data, folder.path / "map.png")
        folder.written.append(folder.path / "map.png")


def _attempts(runner: Runner | None, session: Any) -> list[dict[str, Any]] | None:
    """The run's grasp attempts (an open one classified with the world at the end); None when none were recorded."""
    if runner is None or session is None or not runner.resources.attempts.recording:
        return None
    log = runner.resources.attempts
    log.finish(session.world.clock.now(), "the run ended")
    return [record.as_dict() for record in log.records]


def _ground_truth(session: Any, loaded: LoadedTree) -> Any:
    """The session's ground truth when a node of the tree declares it (REQUIRES or USES), else None."""
    wanted = any(
        "ground_truth" in (*node.REQUIRES, *node.USES) for node in loaded.root.iterate() if isinstance(node, PortedNode)
    )
    if not wanted:
        return None
    from autotrans.sim.ground_truth import SimGroundTruth

    return SimGroundTruth(session)


def _navigation_map(config: Config) -> Any:
    """The prior map of ``navigation.map_file`` (as given, else in the package's assets), checked before any work.

    Raises:
        InputError: the file is missing (saying how to build it) or broken.
    """
    from autotrans.package_data import assets_dir
    from autotrans.skills.navigation.map_io import load_map

    given = Path(config.navigation.map_file)
    path = given if given.is_absolute() or given.exists() else assets_dir() / given
    if not path.is_file():
        raise InputError(
            f"navigation map {config.navigation.map_file}: no such file (nor {path}); build it with "
            f"`autotrans map build -o {path}`, or give one with --set navigation.map_file=FILE.yaml"
        )
    return load_map(path)


def _with_navigation(
    session: Any, config: Config, prior_map: Any, random: RandomStreams, step: Callable[[], None]
) -> tuple[Any, Callable[[], None]]:
    """The navigation stack on the robot, localised at its start pose, and ``step`` updating it every period first.

    The start pose is the one the trial put the robot at: what an operator gives amcl as its initial pose.
    """
    from autotrans.skills.navigation.assembly import build_navigation_stack

    stack = build_navigation_stack(session.robot, prior_map, config, random("localisation"))
    stack.initialise(session.robot.base_pose())
    clock = session.world.clock

    def step_with_navigation() -> None:
        stack.update(clock.now())
        step()

    return stack, step_with_navigation


def _run_hooks(hooks: list[Callable[[Runner], None]]) -> Callable[[Runner], None]:
    """One ``on_tick`` calling each of ``hooks`` (a list that may grow once the runner exists)."""

    def run_all(runner: Runner) -> None:
        for hook in hooks:
            hook(runner)

    return run_all
