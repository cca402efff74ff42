"""``map.png`` of a run: the prior map with the driven path, the points, the goals and where each object ended.

The driven path is drawn true and estimated, beside the pick and drop points, the
goals the robot was given, and where each object ended (in the bin, in the basket, left at the pick point,
elsewhere). Drawn with matplotlib's Agg backend (no display).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from autotrans.skills.navigation.grid import OccupancyGrid

#: Marker colour of an object by where it ended.
ENDED_COLOURS = {
    "in_bin": "tab:green",
    "in_basket": "tab:orange",
    "left_at_pick": "tab:red",
    "elsewhere": "tab:purple",
}

_MARGIN_M = 6.0  # metres of map shown around the path, the points and the objects


def where_objects_ended(world: Mapping[str, Any]) -> dict[str, str]:
    """Each object's place at the end: in_bin, in_basket, left_at_pick or elsewhere (the ground truth's lists)."""
    places: dict[str, str] = {}
    for name in world.get("objects", []):
        if name in world.get("in_bin", []):
            places[name] = "in_bin"
        elif name in world.get("in_basket", []):
            places[name] = "in_basket"
        elif name in world.get("left_at_pick", []):
            places[name] = "left_at_pick"
        else:
            places[name] = "elsewhere"
    return places


def draw_task_map(grid: OccupancyGrid, result: Mapping[str, Any], path: Path) -> Path:
    """Draw the run of ``result`` (``result.json``'s content) on the prior map ``grid`` and save a PNG at ``path``.

    Returns:
        ``path``.
    """
    # A bare Figure draws with Agg and never touches pyplot's global state or a display.
    from matplotlib.figure import Figure
    from matplotlib.transforms import Affine2D

    world = result.get("world") or {}
    trial = result.get("trial") or {}
    driven = result.get("path") or {"true": [], "estimated": []}
    true_path = np.asarray(driven["true"], dtype=float).reshape(-1, 3)
    estimated = np.asarray(driven["estimated"], dtype=float).reshape(-1, 3)
    positions = world.get("object_positions", {})

    figure = Figure(figsize=(10, 7), dpi=110)
    axes = figure.add_subplot()
    geometry = grid.geometry
    data = grid.data.astype(int)
    grey = np.where(data < 0, 0.8, 1.0 - np.clip(data, 0, 100) / 100.0)
    width, height = geometry.width * geometry.resolution, geometry.height * geometry.resolution
    image = axes.imshow(grey, cmap="gray", vmin=0.0, vmax=1.0, origin="lower", extent=(0, width, 0, height))
    origin = geometry.origin
    image.set_transform(Affine2D().rotate(origin.yaw).translate(origin.x, origin.y) + axes.transData)

    shown: list[np.ndarray] = []
    if len(true_path):
        axes.plot(true_path[:, 0], true_path[:, 1], color="tab:blue", lw=1.8, label="driven (true)")
        shown.append(true_path[:, :2])
    if len(estimated):
        axes.plot(estimated[:, 0], estimated[:, 1], color="tab:cyan", lw=1.0, ls="--", label="driven (estimated)")
    for stage, marker, colour in (("pick", "o", "tab:red"), ("drop", "s", "tab:green")):
        point = world.get(stage)
        if point is not None:
            axes.scatter([point[0]], [point[1]], s=160, marker=marker, facecolors="none", edgecolors=colour, lw=2)
            axes.annotate(f"{stage} point", (point[0], point[1]), textcoords="offset points", xytext=(8, 8))
            shown.append(np.asarray([point[:2]], dtype=float))
        goal = trial.get(f"{stage}_goal")
        if goal is not None:
            axes.annotate(
                "",
                xy=(goal[0] + 0.8 * np.cos(goal[2]), goal[1] + 0.8 * np.sin(goal[2])),
                xytext=(goal[0], goal[1]),
                arrowprops={"arrowstyle": "->", "color": colour, "lw": 1.5},
            )
    places = where_objects_ended(world)
    for place, colour in ENDED_COLOURS.items():
        names = [name for name, where in places.items() if where == place and name in positions]
        if names:
            xy = np.asarray([positions[name][:2] for name in names], dtype=float)
            axes.scatter(xy[:, 0], xy[:, 1], s=18, color=colour, label=f"{place.replace('_', ' ')} ({len(names)})")
            shown.append(xy)
    if shown:
        points = np.concatenate(shown)
        low, high = points.min(axis=0) - _MARGIN_M, points.max(axis=0) + _MARGIN_M
        axes.set_xlim(low[0], high[0])
        axes.set_ylim(low[1], high[1])
    axes.set_aspect("equal")
    axes.set_xlabel("x (m)")
    axes.set_ylabel("y (m)")
    status = result.get("status", "")
    axes.set_title(f"{result.get('tree', '')} {world.get('object_set', '')} seed {result.get('seed', '')}: {status}")
    axes.legend(loc="best", fontsize=8)
    figure.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    partial = path.with_name(path.name + ".partial.png")
    figure.savefig(partial, format="png")
    partial.replace(path)
    return path
