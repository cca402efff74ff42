"""World descriptions: the static street geometry of a trial, read from ``assets/worlds/<name>.json``.

A world file is JSON with these keys (x east, y north, metres, yaw in radians)::

    name, description      strings
    bounds                 [x_min, y_min, x_max, y_max] of the block
    ground                 {"friction": mu} of the asphalt
    walls                  [{"name", "from": [x, y], "to": [x, y], "height", "thickness"}]
    kerbs                  [{"name", "from": [x, y], "to": [x, y], "height", "width"}]
    boxes                  [{"name", "kind", "center": [x, y], "size": [l, w, h], "yaw"?}]
    pick, drop             [x, y]: where the objects lie and where the bin stands
    start                  [x, y, yaw]: the robot's start pose
    route                  optional [[x, y], ...]: an exploration route through free space from the start,
                           which `autotrans map build` drives to map the world

Every static thing is an oriented box standing on the ground, so the world's occupancy is exact
and cheap to query (:meth:`WorldSpec.is_free`), and Bullet's box shapes keep ray casts fast.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pybullet as p

from autotrans.errors import InputError
from autotrans.package_data import assets_dir
from autotrans.sim.frames import matrix_to_pose, planar_matrix

# Display colours by kind; only snapshots see them.
_COLOURS: dict[str, tuple[float, float, float, float]] = {
    "ground": (0.45, 0.45, 0.42, 1.0),
    "wall": (0.72, 0.66, 0.58, 1.0),
    "kerb": (0.6, 0.6, 0.6, 1.0),
    "building": (0.68, 0.55, 0.45, 1.0),
    "dock": (0.55, 0.55, 0.52, 1.0),
    "vehicle": (0.85, 0.85, 0.88, 1.0),
    "container": (0.15, 0.35, 0.6, 1.0),
    "crate": (0.6, 0.45, 0.25, 1.0),
}
GROUND_HALF_EXTENT = 500.0  # half-size of the ground slab (m), far beyond any world
GROUND_THICKNESS = 0.02  # thickness of the ground slab (m); its top is z = 0


@dataclass(frozen=True)
class StaticBox:
    """One static obstacle: an oriented box standing on the ground."""

    name: str
    kind: str
    center: tuple[float, float]
    size: tuple[float, float, float]
    yaw: float = 0.0

    def footprint(self) -> np.ndarray:
        """The four corners (4, 2) of the box's footprint, counter-clockwise."""
        half = np.array(self.size[:2]) / 2.0
        corners = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]]) * half
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return corners @ np.array([[c, s], [-s, c]]) + np.array(self.center)

    def distance(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Distance from points to the footprint (0 inside)."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        dx, dy = np.asarray(x) - self.center[0], np.asarray(y) - self.center[1]
        lx, ly = c * dx + s * dy, -s * dx + c * dy
        ex = np.maximum(np.abs(lx) - self.size[0] / 2.0, 0.0)
        ey = np.maximum(np.abs(ly) - self.size[1] / 2.0, 0.0)
        return np.hypot(ex, ey)


@dataclass(frozen=True)
class WorldSpec:
    """A validated world description."""

    name: str
    description: str
    bounds: tuple[float, float, float, float]
    ground_friction: float
    obstacles: tuple[StaticBox, ...]
    pick: tuple[float, float]
    drop: tuple[float, float]
    start: tuple[float, float, float]
    source: str = ""
    route: tuple[tuple[float, float], ...] = ()

    def clearance(self, x: float | np.ndarray, y: float | np.ndarray) -> np.ndarray:
        """Distance from points to the nearest obstacle or to the edge of the block (0 inside or outside)."""
        x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
        x0, y0, x1, y1 = self.bounds
        edge = np.maximum(np.minimum.reduce([x - x0, x1 - x, y - y0, y1 - y]), 0.0)
        distances = [box.distance(x, y) for box in self.obstacles]
        return np.minimum(edge, np.min(distances, axis=0)) if distances else edge

    def is_free(self, x: float, y: float, radius: float = 0.0) -> bool:
        """Whether a disc of ``radius`` at (x, y) lies inside the block and touches no obstacle."""
        return bool(self.clearance(x, y) > radius)

    def occupancy(self, resolution: float = 0.05) -> tuple[np.ndarray, tuple[float, float]]:
        """A boolean grid (rows = y, columns = x) of occupied cells, and the world position of cell (0, 0)'s corner."""
        x0, y0, x1, y1 = self.bounds
        xs = x0 + (np.arange(int(math.ceil((x1 - x0) / resolution))) + 0.5) * resolution
        ys = y0 + (np.arange(int(math.ceil((y1 - y0) / resolution))) + 0.5) * resolution
        gx, gy = np.meshgrid(xs, ys)
        occupied = np.zeros(gx.shape, dtype=bool)
        for box in self.obstacles:
            occupied |= box.distance(gx, gy) <= 0.0
        return occupied, (x0, y0)

    def build(self, client: int, ground: bool = True) -> dict[str, int]:
        """Create the static geometry in a PyBullet client.

        Args:
            client: PyBullet client id.
            ground: also create the ground (:func:`make_ground` with the world's friction); a World has its
                own, so only bare clients (tests, benchmarks) ask for it.

        Returns:
            Body ids by obstacle name (and "ground").
        """
        bodies: dict[str, int] = {}
        if ground:
            bodies["ground"] = make_ground(client, self.ground_friction)
        for box in self.obstacles:
            bodies[box.name] = _static_box(
                client, (*box.center, box.size[2] / 2), box.yaw, box.size, _COLOURS.get(box.kind, _COLOURS["wall"])
            )
        return bodies


def make_ground(client: int, friction: float) -> int:
    """The ground: a static slab whose top is z = 0, reaching far beyond any world, with ``friction``.

    The one ground builder (a World makes its ground with it too). A thin box, not a GEOM_PLANE: with
    the EGL renderer loaded a plane body crashes PyBullet.
    """
    half = [GROUND_HALF_EXTENT, GROUND_HALF_EXTENT, GROUND_THICKNESS / 2]
    collision = p.createCollisionShape(
        p.GEOM_BOX, halfExtents=half, collisionFramePosition=[0.0, 0.0, -half[2]], physicsClientId=client
    )
    visual = p.createVisualShape(
        p.GEOM_BOX,
        halfExtents=half,
        visualFramePosition=[0.0, 0.0, -half[2]],
        rgbaColor=list(_COLOURS["ground"]),
        physicsClientId=client,
    )
    ground = p.createMultiBody(0.0, collision, visual, physicsClientId=client)
    p.changeDynamics(ground, -1, lateralFriction=friction, physicsClientId=client)
    return ground


def _static_box(client: int, centre: Sequence[float], yaw: float, size: Sequence[float], rgba: Sequence[float]) -> int:
    half = [s / 2 for s in size]
    col = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=client)
    vis = p.createVisualShape(p.GEOM_BOX, halfExtents=half, rgbaColor=list(rgba), physicsClientId=client)
    position, orientation = matrix_to_pose(planar_matrix(centre[0], centre[1], yaw, centre[2]))
    return p.createMultiBody(0.0, col, vis, basePosition=position, baseOrientation=orientation, physicsClientId=client)


# --------------------------------------------------------------------------------------------------
# Loading and validation
# --------------------------------------------------------------------------------------------------


def worlds_dir() -> Path:
    """The folder of the named worlds."""
    return assets_dir() / "worlds"


def available() -> list[str]:
    """Names of the worlds in ``assets/worlds``."""
    return sorted(f.stem for f in worlds_dir().glob("*.json"))


def load_world(name_or_path: str | Path) -> WorldSpec:
    """Read and validate a world by name (``assets/worlds/<name>.json``) or path.

    Raises:
        InputError: naming the file and key of every problem found.
    """
    path = Path(name_or_path)
    if path.suffix != ".json" and not path.exists():
        path = worlds_dir() / f"{name_or_path}.json"
        if not path.exists():
            raise InputError(
                f"world {name_or_path!r}: no such world; known: {', '.join(available())}, "
                "or give a path to a .json world file"
            )
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as error:
        raise InputError(f"{path}: cannot read the world file ({error.strerror}); check the path") from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as error:
        raise InputError(f"{path}:{error.lineno}:{error.colno}: not valid JSON ({error.msg}); fix the syntax") from None
    return parse_world(data, str(path))


class _Checker:
    """Collects every problem of a world description, each naming the file and the key."""

    def __init__(self, origin: str):
        self.origin = origin
        self.problems: list[str] = []

    def fail(self, key: str, problem: str) -> None:
        self.problems.append(f"{self.origin}: {key}: {problem}")

    def number(self, obj: Any, key: str, where: str, positive: bool = False, default: float | None = None) -> float:
        if key not in obj:
            if default is not None:
                return default
            self.fail(f"{where}{key}", "missing; add it")
            return 0.0
        value = obj[key]
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            self.fail(f"{where}{key}", f"must be a number, not {value!r}")
            return 0.0
        if positive and value <= 0:
            self.fail(f"{where}{key}", f"must be positive, not {value!r}")
        return float(value)

    def vector(self, obj: Any, key: str, where: str, length: int, positive: bool = False) -> tuple[float, ...]:
        if key not in obj:
            self.fail(f"{where}{key}", f"missing; add a list of {length} numbers")
            return (0.0,) * length
        value = obj[key]
        if (
            not isinstance(value, list)
            or len(value) != length
            or not all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in value)
        ):
            self.fail(f"{where}{key}", f"must be a list of {length} numbers, not {value!r}")
            return (0.0,) * length
        if positive and any(v <= 0 for v in value):
            self.fail(f"{where}{key}", f"every value must be positive, not {value!r}")
        return tuple(float(v) for v in value)

    def string(self, obj: Any, key: str, where: str, default: str | None = None) -> str:
        value = obj.get(key, default)
        if not isinstance(value, str) or not value:
            self.fail(f"{where}{key}", "missing; add a name" if value is None else f"must be a string, not {value!r}")
            return ""
        return value

    def items(self, data: dict[str, Any], key: str) -> list[tuple[str, dict[str, Any]]]:
        value = data.get(key, [])
        if not isinstance(value, list):
            self.fail(key, "must be a list of objects")
            return []
        out = []
        for i, item in enumerate(value):
            if not isinstance(item, dict):
                self.fail(f"{key}[{i}]", f"must be an object, not {item!r}")
            else:
                out.append((f"{key}[{i}].", item))
        return out


_TOP_KEYS = {"name", "description", "bounds", "ground", "walls", "kerbs", "boxes", "pick", "drop", "start", "route"}
# Spacing of the points at which a route's legs are checked for free space (m).
_ROUTE_CHECK_STEP = 0.05
_ITEM_KEYS = {
    "walls": {"name", "from", "to", "height", "thickness"},
    "kerbs": {"name", "from", "to", "height", "width"},
    "boxes": {"name", "kind", "center", "size", "yaw"},
}


def _segment_box(
    name: str, kind: str, start: Sequence[float], end: Sequence[float], width: float, height: float
) -> StaticBox:
    dx, dy = end[0] - start[0], end[1] - start[1]
    # A wall's box runs past both end points by half its thickness so corners close.
    length = math.hypot(dx, dy) + width
    return StaticBox(
        name, kind, ((start[0] + end[0]) / 2, (start[1] + end[1]) / 2), (length, width, height), math.atan2(dy, dx)
    )


def parse_world(data: Any, origin: str) -> WorldSpec:
    """Validate a parsed world description; ``origin`` names it in messages.

    Raises:
        InputError: with one line per problem.
    """
    check = _Checker(origin)
    if not isinstance(data, dict):
        raise InputError(f"{origin}: the world must be a JSON object with keys {', '.join(sorted(_TOP_KEYS))}")
    for key in sorted(set(data) - _TOP_KEYS):
        check.fail(key, f"unknown key; known: {', '.join(sorted(_TOP_KEYS))}")
    name = check.string(data, "name", "")
    description = data.get("description", "")
    if not isinstance(description, str):
        check.fail("description", "must be a string")
        description = ""
    bounds = check.vector(data, "bounds", "", 4)
    if not check.problems and (bounds[2] <= bounds[0] or bounds[3] <= bounds[1]):
        check.fail("bounds", f"must be [x_min, y_min, x_max, y_max] with max > min, not {list(bounds)}")
    ground = data.get("ground", {})
    friction = 1.0
    if not isinstance(ground, dict):
        check.fail("ground", 'must be an object like {"friction": 1.0}')
    else:
        friction = check.number(ground, "friction", "ground.", positive=True, default=1.0)
    obstacles: list[StaticBox] = []
    for list_key in ("walls", "kerbs", "boxes"):
        for where, item in check.items(data, list_key):
            for key in sorted(set(item) - _ITEM_KEYS[list_key]):
                check.fail(f"{where}{key}", f"unknown key; known: {', '.join(sorted(_ITEM_KEYS[list_key]))}")
            item_name = check.string(item, "name", where)
            height = check.number(item, "height", where, positive=True) if list_key != "boxes" else 0.0
            if list_key == "boxes":
                kind = check.string(item, "kind", where, default="crate")
                centre = check.vector(item, "center", where, 2)
                size = check.vector(item, "size", where, 3, positive=True)
                yaw = check.number(item, "yaw", where, default=0.0)
                obstacles.append(StaticBox(item_name, kind, (centre[0], centre[1]), (size[0], size[1], size[2]), yaw))
            else:
                width_key = "thickness" if list_key == "walls" else "width"
                start = check.vector(item, "from", where, 2)
                end = check.vector(item, "to", where, 2)
                width = check.number(item, width_key, where, positive=True)
                if start == end:
                    check.fail(f"{where}to", "equals 'from'; a wall needs two different end points")
                obstacles.append(_segment_box(item_name, list_key[:-1], start, end, width, height))
    seen: set[str] = set()
    for box in obstacles:
        if box.name and box.name in seen:
            check.fail("walls/kerbs/boxes", f"the name {box.name!r} is used twice; names must be unique")
        seen.add(box.name)
    pick = check.vector(data, "pick", "", 2)
    drop = check.vector(data, "drop", "", 2)
    start = check.vector(data, "start", "", 3)
    route = _route(check, data)
    if check.problems:
        raise InputError(check.problems)
    spec = WorldSpec(
        name=name,
        description=description,
        bounds=(bounds[0], bounds[1], bounds[2], bounds[3]),
        ground_friction=friction,
        obstacles=tuple(obstacles),
        pick=(pick[0], pick[1]),
        drop=(drop[0], drop[1]),
        start=(start[0], start[1], start[2]),
        source=origin,
        route=route,
    )
    for key, (x, y) in (("pick", pick), ("drop", drop), ("start", start[:2])):
        if not spec.is_free(x, y):
            check.fail(key, f"({x:g}, {y:g}) lies inside an obstacle or outside the bounds; move it into free space")
    legs = list(zip(((start[0], start[1]), *route), route, strict=False))
    for index, (a, b) in enumerate(legs):
        count = max(int(math.ceil(math.hypot(b[0] - a[0], b[1] - a[1]) / _ROUTE_CHECK_STEP)), 1)
        fractions = np.linspace(0.0, 1.0, count + 1)
        xs, ys = a[0] + fractions * (b[0] - a[0]), a[1] + fractions * (b[1] - a[1])
        blocked = np.nonzero(spec.clearance(xs, ys) <= 0.0)[0]
        if len(blocked):
            x, y = xs[blocked[0]], ys[blocked[0]]
            came_from = "the start" if index == 0 else f"route[{index - 1}]"
            check.fail(
                f"route[{index}]",
                f"the leg from {came_from} runs into an obstacle or off the block at ({x:.2f}, {y:.2f}); "
                "add a waypoint around it",
            )
    if check.problems:
        raise InputError(check.problems)
    return spec


def _route(check: _Checker, data: dict[str, Any]) -> tuple[tuple[float, float], ...]:
    """The optional exploration route: a list of [x, y] waypoints."""
    value = data.get("route", [])
    if not isinstance(value, list):
        check.fail("route", f"must be a list of [x, y] waypoints, not {value!r}")
        return ()
    points: list[tuple[float, float]] = []
    for index, point in enumerate(value):
        if (
            not isinstance(point, list)
            or len(point) != 2
            or not all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in point)
        ):
            check.fail(f"route[{index}]", f"must be a list of 2 numbers [x, y], not {point!r}")
            continue
        points.append((float(point[0]), float(point[1])))
    return tuple(points)
