"""``--log run.rrd``: a 3-D log of a run for the rerun viewer (``rerun-sdk``, the optional extra ``viewer``).

On the timeline ``sim_time`` (the run's simulated seconds), ``log_rate_hz`` times per simulated second
and at the first and last tick, the log holds:

- ``world/robot``: the robot's true pose (the simulator's), a box of the base's size; ``world/driven_path``
  the path it drove;
- ``world/estimate``: the navigation stack's pose estimate (AMCL's correction on odometry) and
  ``world/estimated_path``, when the tree navigates;
- ``world/lidar``: each new lidar scan the navigation stack took, as points in the world;
- ``world/planned_path``: move_base's global plan, each time it changes;
- ``world/clouds/<entry>``: each point cloud a node writes to the blackboard (registered clouds), and
  ``world/grasps/<entry>``: grasp candidates as arrows along their approach, the chosen grasp in its own
  colour;
- ``tree/active``: the running nodes and the tree with its statuses, as text.

Nothing here calls a sensor: scans and clouds are those the run took, so a logged run is the same run
as an unlogged one. rerun is imported only when a log is asked for; the file is written under a
temporary name and renamed when complete.
"""

from __future__ import annotations

import importlib.util
import json
import math
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import py_trees
from py_trees.common import Status

from autotrans import files
from autotrans.config import Config
from autotrans.errors import InputError
from autotrans.interfaces import Grasp, PointCloud, Pose2D

#: Entities of the log (``autotrans view`` and the README name them).
ENTITIES = (
    "world/robot",
    "world/driven_path",
    "world/estimate",
    "world/estimated_path",
    "world/lidar",
    "world/planned_path",
    "world/clouds",
    "world/grasps",
    "tree/active",
)
#: A new point of a drawn path only this far (m) from the last one, so long runs stay small.
_PATH_SPACING = 0.05
_CHOSEN = (230, 40, 40)
_CANDIDATE = (60, 120, 230)


def rerun_missing() -> str | None:
    """The line to print when rerun-sdk is not installed, else None."""
    if importlib.util.find_spec("rerun") is None:
        return "rerun-sdk is not installed; pip install 'autotrans[viewer]'"
    return None


def check_rerun_log(path: Path) -> None:
    """Refuse, before any work, a log that cannot be written: its suffix, rerun missing, its folder.

    Raises:
        InputError: one line naming the fix.
    """
    if path.suffix.lower() != ".rrd":
        raise InputError(f"rerun log (--log) {path}: name the file *.rrd (rerun's recording format)")
    missing = rerun_missing()
    if missing is not None:
        raise InputError(f"rerun log (--log) {path}: {missing}")
    files.check_output_file(path, "rerun log (--log)")


def _pose_xyz(pose: Pose2D, z: float) -> list[float]:
    return [pose.x, pose.y, z]


class _Trail:
    """A drawn path: points at least ``_PATH_SPACING`` apart."""

    def __init__(self) -> None:
        self.points: list[list[float]] = []

    def add(self, xyz: list[float]) -> bool:
        if self.points and math.dist(self.points[-1], xyz) < _PATH_SPACING:
            return False
        self.points.append(xyz)
        return True


class RerunLog:
    """The rerun log of one run in a world, fed after every tick.

    Args:
        path: the ``.rrd`` file (checked by :func:`check_rerun_log`).
        session: the trial's :class:`~autotrans.sim.session.SimSession` (the true pose).
        runner: the run's runner (clock, blackboard, tree, navigation stack).
        config: ``recording.log_rate_hz`` and the robot's base size.
    """

    def __init__(self, path: Path, session: Any, runner: Any, config: Config) -> None:
        import rerun as rr

        self.rr = rr
        self.path = path
        self.temporary = path.with_name(f".{path.stem}.{os.getpid()}.part.rrd")
        path.parent.mkdir(parents=True, exist_ok=True)
        self.session = session
        self.runner = runner
        self.period = 1.0 / config.recording.log_rate_hz
        self._next_due = 0.0
        self.stream = rr.RecordingStream("autotrans", recording_id=f"{runner.loaded.tree_id}")
        self.stream.save(str(self.temporary))
        self._driven = _Trail()
        self._estimated = _Trail()
        self._seen: dict[str, int] = {}
        self._plan: Any = None
        self._scan: Any = None
        self._active = ""
        self.lidar_height = config.robot.lidar_position[2]
        half = [size / 2.0 for size in config.robot.base_size]
        for entity, colour in (("world/robot", (90, 90, 90)), ("world/estimate", (240, 170, 30))):
            self.stream.log(
                f"{entity}/base",
                rr.Boxes3D(half_sizes=[half], centers=[[0.0, 0.0, half[2]]], colors=[colour]),
                static=True,
            )
        self.logged = 0

    def on_tick(self, runner: Any) -> None:
        """Log the run's state when ``log_rate_hz`` says it is due (called after every tick)."""
        now = runner.clock.now()
        if now + 1e-9 < self._next_due:
            return
        self._next_due = (math.floor(now / self.period + 1e-9) + 1) * self.period
        self._log(now)

    def _log(self, now: float) -> None:
        rr = self.rr
        stream = self.stream
        stream.set_time("sim_time", duration=now)
        base = self.session.robot.base_matrix()
        stream.log("world/robot", rr.Transform3D(translation=base[:3, 3], mat3x3=base[:3, :3]))
        if self._driven.add([float(v) for v in base[:3, 3]]):
            stream.log("world/driven_path", rr.LineStrips3D([self._driven.points], colors=[(60, 60, 60)]))
        navigation = self.runner.resources.navigation
        if navigation is not None:
            self._log_navigation(navigation, base)
        self._log_blackboard(base)
        self._log_tree()
        self.logged += 1

    def _log_navigation(self, navigation: Any, base: np.ndarray) -> None:
        rr = self.rr
        estimate: Pose2D = navigation.pose()
        c, s = math.cos(estimate.yaw), math.sin(estimate.yaw)
        rotation = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        self.stream.log("world/estimate", rr.Transform3D(translation=_pose_xyz(estimate, 0.0), mat3x3=rotation))
        if self._estimated.add(_pose_xyz(estimate, 0.02)):
            self.stream.log("world/estimated_path", rr.LineStrips3D([self._estimated.points], colors=[(240, 170, 30)]))
        move_base = getattr(navigation, "move_base", None)
        plan = getattr(move_base, "path", None)
        if plan is not None and plan is not self._plan:
            points = np.asarray(plan.points, dtype=float).reshape(-1, 2)
            strip = np.column_stack([points, np.full(len(points), 0.05)])
            self.stream.log("world/planned_path", rr.LineStrips3D([strip], colors=[(40, 170, 60)]))
        self._plan = plan
        # The stack's last scan (it keeps it for its costmap): read, never taken anew.
        scan = navigation.last_scan
        if scan is not None and scan is not self._scan:
            self._log_scan(scan, navigation, base)
        self._scan = scan

    def _log_scan(self, scan: Any, navigation: Any, base: np.ndarray) -> None:
        ranges = np.asarray(scan.ranges, dtype=float)
        hit = np.isfinite(ranges)
        angles = scan.angles[hit]
        mount: Pose2D = getattr(navigation, "lidar_in_base", Pose2D(0.0, 0.0, 0.0))
        local = np.column_stack(
            [mount.x + ranges[hit] * np.cos(angles + mount.yaw), mount.y + ranges[hit] * np.sin(angles + mount.yaw)]
        )
        height = self.lidar_height
        points = np.column_stack([local, np.full(len(local), height)]) @ base[:3, :3].T + base[:3, 3]
        self.stream.log("world/lidar", self.rr.Points3D(points, colors=[(220, 60, 200)], radii=0.03))

    def _log_blackboard(self, base: np.ndarray) -> None:
        storage = py_trees.blackboard.Blackboard.storage
        for key, value in sorted(storage.items()):
            if self._seen.get(key) == id(value):
                continue
            name = self.runner.loaded.user_key(key).replace(":", "/")
            if isinstance(value, PointCloud):
                self._seen[key] = id(value)
                self._log_cloud(name, value, base)
            elif isinstance(value, (list, tuple)) and value and all(_grasp_of(item) for item in value):
                self._seen[key] = id(value)
                self._log_grasps(name, [_grasp_of(item) for item in value], base, _CANDIDATE)
            elif _grasp_of(value) is not None:
                self._seen[key] = id(value)
                self._log_grasps(name, [_grasp_of(value)], base, _CHOSEN)

    def _log_cloud(self, name: str, cloud: PointCloud, base: np.ndarray) -> None:
        points = _in_world(cloud.points, cloud.frame, base)
        if points is not None:
            self.stream.log(f"world/clouds/{name}", self.rr.Points3D(points, colors=[(120, 140, 160)], radii=0.004))

    def _log_grasps(self, name: str, grasps: list[Any], base: np.ndarray, colour: tuple[int, int, int]) -> None:
        frame = grasps[0].frame
        origins = _in_world(np.array([g.position for g in grasps]), frame, base)
        if origins is None:
            return
        approach = np.array([g.approach for g in grasps]) * 0.1
        if frame == "base":
            approach = approach @ base[:3, :3].T
        self.stream.log(f"world/grasps/{name}", self.rr.Arrows3D(origins=origins, vectors=approach, colors=[colour]))

    def _log_tree(self) -> None:
        from autotrans.engine.render import to_text

        root = self.runner.root
        running = [node.name for node in root.iterate() if node.status == Status.RUNNING and not node.children]
        picture = to_text(root, unicode=True, show_status=True)
        active = f"running: {', '.join(running) or '-'}\n\n{picture}"
        if active != self._active:
            self.stream.log("tree/active", self.rr.TextDocument(active))
            self._active = active

    def finish(self) -> Path:
        """The last state, then the file complete; returns its path."""
        self._log(self.runner.clock.now())
        self.stream.flush()
        self.stream.disconnect()
        os.replace(self.temporary, self.path)
        return self.path

    def abort(self) -> None:
        """Stop logging and leave no file."""
        try:
            self.stream.disconnect()
        finally:
            self.temporary.unlink(missing_ok=True)


def _grasp_of(value: Any) -> Any:
    """A Grasp, or the Grasp a record holds (a feasible grasp), else None."""
    if isinstance(value, Grasp):
        return value
    inner = getattr(value, "grasp", None)
    return inner if isinstance(inner, Grasp) else None


def _in_world(points: np.ndarray, frame: str, base: np.ndarray) -> np.ndarray | None:
    points = np.asarray(points, dtype=float).reshape(-1, 3)
    if frame == "base":
        return points @ base[:3, :3].T + base[:3, 3]
    if frame in ("world", "map"):
        return points
    return None


def find_rerun_log(run: Path) -> Path:
    """The ``.rrd`` of a run folder (the one ``result.json`` names, else the folder's only one), or ``run`` itself.

    Raises:
        InputError: no such file or folder, or no single log in the folder (saying how to write one).
    """
    if run.is_file():
        if run.suffix.lower() != ".rrd":
            raise InputError(f"{run}: not a rerun log (*.rrd); give a run folder or an .rrd file")
        return run
    if not run.is_dir():
        raise InputError(f"{run}: no such run folder or file")
    result = run / "result.json"
    if result.is_file():
        try:
            named = json.loads(result.read_text(encoding="utf-8")).get("log")
        except (OSError, ValueError, AttributeError):
            named = None
        if named and Path(named).is_file():
            return Path(named)
    found = sorted(run.glob("*.rrd"))
    if len(found) == 1:
        return found[0]
    if found:
        raise InputError(f"{run}: holds {len(found)} rerun logs; name one: {', '.join(str(f) for f in found)}")
    raise InputError(
        f"{run}: no rerun log; write one with `autotrans run TREE --log {run / 'run.rrd'}` (needs autotrans[viewer])"
    )


def has_display() -> bool:
    """Whether a window can open here (an X or Wayland display, or a desktop OS)."""
    if sys.platform in ("darwin", "win32"):
        return True
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def open_viewer(log: Path) -> int:
    """Open ``log`` in the rerun viewer and return its exit status; without a display, print how to and return 0.

    Raises:
        InputError: rerun-sdk is not installed.
    """
    missing = rerun_missing()
    if missing is not None:
        raise InputError(f"autotrans view {log}: {missing}")
    if not has_display():
        print(
            f"no display here: copy {log} to a machine with one and run `rerun {log.name}` there "
            f"(pip install 'autotrans[viewer]'), or serve it to a browser with `rerun --serve-web {log}`"
        )
        return 0
    return subprocess.call([sys.executable, "-m", "rerun", str(log)])
