"""Pictures of point clouds and grasps, and of maps, drawn with Pillow (no display, no OpenGL).

The view is a pinhole camera at the cloud's first viewpoint looking at the best grasps (or at the
cloud's median point when there are none), so a single-view cloud is seen the way its camera saw
it. Points are painted far to near, shaded
by distance; each grasp is drawn as a gripper seen from that camera: the palm across the closing
direction and two fingers along the approach.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from PIL import Image, ImageDraw

from autotrans.config import GripperConfig
from autotrans.files import save_image_atomic
from autotrans.interfaces import Grasp, PointCloud, Pose2D
from autotrans.skills.navigation.grid import GridGeometry, OccupancyGrid


def _view(eye: np.ndarray, target: np.ndarray, up_hint: np.ndarray) -> np.ndarray:
    forward = target - eye
    forward /= np.linalg.norm(forward)
    if abs(forward @ up_hint) > 0.95:
        up_hint = np.array([0.0, 1.0, 0.0]) if abs(forward[1]) < 0.95 else np.array([1.0, 0.0, 0.0])
    right = np.cross(forward, up_hint)
    right /= np.linalg.norm(right)
    down = np.cross(forward, right)
    return np.stack([right, down, forward])  # rows: image x, image y, depth


def grasp_picture(
    cloud: PointCloud,
    grasps: Sequence[Grasp],
    gripper: GripperConfig,
    path: str | Path,
    size: tuple[int, int] = (1024, 768),
    highlight: int = 10,
) -> None:
    """Draw the cloud and the grasps (best first) and write the picture to ``path`` (its suffix names the format)."""
    width, height = size
    points = cloud.points
    eye = cloud.viewpoints[0]
    # Frame the best grasps (with some of their surroundings) when there are any, else the whole cloud.
    focus = np.array([g.position for g in grasps[: max(highlight, 1)]]) if len(grasps) else points
    target = np.median(focus, axis=0)
    # A camera-frame cloud (OpenCV axes) has "up" along -y; a robot or world frame along +z.
    up_hint = np.array([0.0, -1.0, 0.0]) if cloud.frame == "camera" else np.array([0.0, 0.0, 1.0])
    axes = _view(eye, target, up_hint)
    local = (points - eye) @ axes.T
    in_front = local[:, 2] > 1e-3
    local = local[in_front]
    if len(grasps):
        around = (focus - eye) @ axes.T
        margin = 0.25 / np.maximum(around[:, 2:3], 1e-3)  # a quarter metre beyond the grasps
        spread = np.abs(around[:, :2] / around[:, 2:3]).max(axis=0) + margin.max()
    else:
        spread = np.percentile(np.abs(local[:, :2] / local[:, 2:3]), 99, axis=0)
    focal = 0.45 * min(width / max(spread[0], 1e-6), height / max(spread[1], 1e-6))

    def project(xyz: np.ndarray) -> np.ndarray:
        cam = (np.atleast_2d(xyz) - eye) @ axes.T
        depth = np.maximum(cam[:, 2:3], 1e-3)
        return cam[:, :2] / depth * focal + np.array([width / 2, height / 2])

    image = Image.new("RGB", size, (250, 250, 250))
    pixels = project(points[in_front])
    # Shade by distance from the camera: near surfaces (objects on a table) dark, far ones light.
    depth = local[:, 2]
    near, far = np.percentile(depth, [2, 98])
    shade = np.clip((depth - near) / max(far - near, 1e-6), 0.0, 1.0)
    order = np.argsort(-depth)  # far first, so near points are painted over them
    colours = np.stack([40 + 170 * shade, 60 + 150 * shade, 110 + 120 * shade], axis=1).astype(np.uint8)
    canvas = np.asarray(image).copy()
    xy = np.round(pixels[order]).astype(int)
    for dx, dy in ((0, 0), (1, 0), (0, 1), (1, 1)):  # 2 x 2 pixel dots
        px, py = xy[:, 0] + dx, xy[:, 1] + dy
        inside = (px >= 0) & (px < width) & (py >= 0) & (py < height)
        canvas[py[inside], px[inside]] = colours[order][inside]
    image = Image.fromarray(canvas)
    draw = ImageDraw.Draw(image)
    for rank, grasp in reversed(list(enumerate(grasps))):
        colour = (220, 30, 30) if rank == 0 else (245, 140, 0) if rank < highlight else (120, 170, 230)
        line_width = 3 if rank < highlight else 1
        half = grasp.closing * (grasp.width / 2 + gripper.finger_width / 2)
        tip = grasp.approach * gripper.hand_depth
        base_left, base_right = grasp.position - half, grasp.position + half
        outline = project(np.array([base_left + tip, base_left, base_right, base_right + tip]))
        draw.line([tuple(p) for p in outline], fill=colour, width=line_width)
        back = project(np.array([grasp.position, grasp.position - grasp.approach * 0.03]))
        draw.line([tuple(p) for p in back], fill=colour, width=line_width)
    save_image_atomic(image, path)


def map_picture(
    grid: OccupancyGrid,
    path: str | Path,
    *,
    costs: np.ndarray | None = None,
    route: np.ndarray | None = None,
    points: Sequence[tuple[float, float]] = (),
    labels: Sequence[str] = (),
    max_side: int = 1600,
) -> None:
    """Draw a map seen from above (x right, y up) and write the picture to ``path`` (its suffix names the format).

    Args:
        grid: the map: free cells white, occupied black, unknown grey, in-between occupancies in grey levels.
        path: the picture file.
        costs: optional (height, width) uint8 costmap of the same cells, laid over the map as a tint from
            yellow (low cost) to red (inscribed); lethal and unknown cells keep the map's colours.
        route: optional (N, 2) world points of a path, drawn as a blue line.
        points: world points to mark (e.g. the start and the goal), each with a ring.
        labels: a label per point (fewer labels than points leave the rest unlabelled).
        max_side: the picture's longer side in pixels at most; small maps are scaled up by whole pixels.

    The picture shows the known part of the map (and the path and points) with a margin, not the unknown
    space around it that map_saver's maps often hold.
    """
    grid, costs = _crop_to_known(grid, costs, route, points)
    data = grid.data.astype(int)
    grey = np.where(data < 0, 205, 255 - np.clip(data, 0, 100) * 255 // 100).astype(np.uint8)
    rgb = np.repeat(grey[:, :, None], 3, axis=2)
    if costs is not None:
        tinted = (costs > 0) & (costs < 254) & (data >= 0)
        level = costs[tinted].astype(float) / 253.0
        rgb[tinted] = np.stack([255 - 40 * level, 235 - 200 * level, 150 - 120 * level], axis=1).astype(np.uint8)
    geometry = grid.geometry
    scale = max(1, min(8, max_side // max(geometry.width, geometry.height)))
    # Rows grow along y, which points up in the picture: flip them.
    image = Image.fromarray(rgb[::-1]).resize(
        (geometry.width * scale, geometry.height * scale), Image.Resampling.NEAREST
    )
    if image.width > max_side or image.height > max_side:
        factor = max_side / max(image.width, image.height)
        image = image.resize(
            (max(1, round(image.width * factor)), max(1, round(image.height * factor))), Image.Resampling.NEAREST
        )
    pixel_x, pixel_y = image.width / geometry.width, image.height / geometry.height

    def to_pixels(xy: np.ndarray) -> list[tuple[float, float]]:
        local = geometry.world_to_grid(np.asarray(xy, dtype=float).reshape(-1, 2)) / geometry.resolution
        return [(float(gx * pixel_x), float(image.height - gy * pixel_y)) for gx, gy in local]

    draw = ImageDraw.Draw(image)
    line_width = max(2, image.width // 400)
    if route is not None and len(route) > 1:
        draw.line(to_pixels(route), fill=(30, 90, 220), width=line_width)
    radius = max(4, image.width // 150)
    marks = ((40, 170, 60), (220, 40, 40))  # the first point (a start) green, the others (goals) red
    for index, (px, py) in enumerate(to_pixels(np.array(points).reshape(-1, 2))):
        colour = marks[0] if index == 0 else marks[1]
        draw.ellipse((px - radius, py - radius, px + radius, py + radius), outline=colour, width=line_width)
        if index < len(labels):
            draw.text((px + radius + 2, py - radius - 2), labels[index], fill=colour)
    save_image_atomic(image, path)


def _crop_to_known(
    grid: OccupancyGrid,
    costs: np.ndarray | None,
    route: np.ndarray | None,
    points: Sequence[tuple[float, float]],
    margin: int = 20,
) -> tuple[OccupancyGrid, np.ndarray | None]:
    """The map (and costs) cut to the known cells, the route and the points, with ``margin`` cells around."""
    keep = grid.data >= 0
    extra = [np.asarray(points, dtype=float).reshape(-1, 2)]
    if route is not None:
        extra.append(np.asarray(route, dtype=float).reshape(-1, 2))
    rows, cols = np.nonzero(keep)
    marked_rows, marked_cols = grid.geometry.world_to_cell(np.concatenate(extra))
    rows, cols = np.concatenate([rows, marked_rows]), np.concatenate([cols, marked_cols])
    if len(rows) == 0:
        return grid, costs
    geometry = grid.geometry
    r0, r1 = max(0, int(rows.min()) - margin), min(geometry.height, int(rows.max()) + margin + 1)
    c0, c1 = max(0, int(cols.min()) - margin), min(geometry.width, int(cols.max()) + margin + 1)
    if r0 >= r1 or c0 >= c1:
        return grid, costs
    # The new corner is cell (r0, c0)'s outer corner: its centre less half a cell along the grid's axes.
    centre = geometry.cell_to_world(np.array([r0]), np.array([c0]))[0]
    half = geometry.resolution / 2.0
    c, s = math.cos(geometry.origin.yaw), math.sin(geometry.origin.yaw)
    corner = Pose2D(centre[0] - half * (c - s), centre[1] - half * (s + c), geometry.origin.yaw)
    cropped = OccupancyGrid(GridGeometry(c1 - c0, r1 - r0, geometry.resolution, corner), grid.data[r0:r1, c0:c1])
    return cropped, None if costs is None else costs[r0:r1, c0:c1]


# Box colours by BT.CPP node kind, close to Groot2's palette.
_KIND_COLOURS = {
    "Control": (255, 214, 153),
    "Decorator": (204, 224, 255),
    "Action": (204, 240, 204),
    "Condition": (255, 245, 170),
    "SubTree": (230, 210, 245),
}


def tree_picture(root: Any, path: str | Path, title: str = "", font_size: int = 15) -> None:
    """Draw a built tree as boxes and edges, top down (as Groot2 lays trees out), and write it to ``path``.

    Each box holds the node's BT.CPP ID, its name when it has its own, and its port bindings; its
    colour says its kind (control, decorator, action, condition, SubTree). Needs no Graphviz.
    """
    from PIL import ImageFont

    from autotrans.engine.render import node_label

    font = ImageFont.load_default(size=font_size)
    measure = ImageDraw.Draw(Image.new("RGB", (1, 1)))
    pad, gap_x, gap_y = 8, 18, 46

    def box_size(node: Any) -> tuple[int, int]:
        left, top, right, bottom = measure.multiline_textbbox((0, 0), node_label(node), font=font, spacing=3)
        return int(right - left) + 2 * pad, int(bottom - top) + 2 * pad

    sizes: dict[int, tuple[int, int]] = {}
    spans: dict[int, int] = {}

    def span(node: Any) -> int:
        sizes[id(node)] = box_size(node)
        children = sum(span(child) for child in node.children) + gap_x * max(0, len(node.children) - 1)
        spans[id(node)] = max(sizes[id(node)][0], children)
        return spans[id(node)]

    span(root)
    rows: dict[int, int] = {}

    def depth_heights(node: Any, depth: int) -> None:
        rows[depth] = max(rows.get(depth, 0), sizes[id(node)][1])
        for child in node.children:
            depth_heights(child, depth + 1)

    depth_heights(root, 0)
    header = font_size + 20 if title else 10
    tops = {0: header}
    for depth in range(1, len(rows)):
        tops[depth] = tops[depth - 1] + rows[depth - 1] + gap_y
    boxes: list[tuple[Any, tuple[int, int, int, int]]] = []
    edges: list[tuple[tuple[int, int], tuple[int, int]]] = []

    def place(node: Any, left: int, depth: int) -> tuple[int, int]:
        width, height = sizes[id(node)]
        centre = left + spans[id(node)] // 2
        box = (centre - width // 2, tops[depth], centre + width // 2, tops[depth] + height)
        boxes.append((node, box))
        children_width = sum(spans[id(c)] for c in node.children) + gap_x * max(0, len(node.children) - 1)
        x = left + (spans[id(node)] - children_width) // 2
        for child in node.children:
            top_centre = place(child, x, depth + 1)
            edges.append(((centre, box[3]), top_centre))
            x += spans[id(child)] + gap_x
        return centre, box[1]

    place(root, 10, 0)
    width = spans[id(root)] + 20
    height = tops[len(rows) - 1] + rows[len(rows) - 1] + 10
    image = Image.new("RGB", (width, height), (255, 255, 255))
    draw = ImageDraw.Draw(image)
    if title:
        draw.text((10, 6), title, fill=(30, 30, 30), font=font)
    for (x0, y0), (x1, y1) in edges:
        middle = (y0 + y1) // 2
        draw.line([(x0, y0), (x0, middle), (x1, middle), (x1, y1)], fill=(90, 90, 90), width=2)
    for node, box in boxes:
        kind = getattr(getattr(node, "KIND", None), "value", "Control")
        draw.rounded_rectangle(box, radius=6, fill=_KIND_COLOURS.get(kind, (235, 235, 235)), outline=(60, 60, 60))
        draw.multiline_text((box[0] + pad, box[1] + pad), node_label(node), fill=(20, 20, 20), font=font, spacing=3)
    save_image_atomic(image, path)


def readme_pictures(folder: str | Path, seed: int = 2) -> list[Path]:
    """Make the README's pictures in ``folder`` (about a minute): the scene, grasps, a drive on the map, trees.

    ``scene.png`` (the robot at the pick point beside the pile, and the bin), ``grasps.png`` (the
    grasps ``plan_grasp`` detected in the registered cloud, the chosen one first), ``drive_map.png``
    (the prior map with the path the robot drove with ``GoTo``) and ``drive.gif`` (that drive recorded
    from above), ``tree_plan_grasp.png`` and ``tree_goto.png`` (the trees as boxes).
    """
    import dataclasses
    import tempfile

    import py_trees

    from autotrans.config import Config, RunConfig
    from autotrans.engine.catalog import resolve
    from autotrans.engine.loader import load
    from autotrans.experiments import TrialSpec, run_trial
    from autotrans.package_data import assets_dir
    from autotrans.sim.session import open_session
    from autotrans.skills.navigation.map_io import load_map

    out = Path(folder)
    out.mkdir(parents=True, exist_ok=True)
    config = Config()
    written: list[Path] = []
    with open_session(config, seed, object_set="tools", robot_at="pick") as session:
        written.append(session.snapshot(out / "scene.png", 1120, 420))
    found: dict[str, Any] = {}

    def keep_cloud_and_grasps(runner: Any) -> None:
        for value in py_trees.blackboard.Blackboard.storage.values():
            if isinstance(value, PointCloud):
                found["cloud"] = value
            elif isinstance(value, (list, tuple)) and value and isinstance(value[0], Grasp):
                found["grasps"] = value

    with tempfile.TemporaryDirectory() as scratch:
        run_trial(
            TrialSpec("plan_grasp", start="pick", objects="tools", seed=seed, out=Path(scratch) / "grasp"),
            on_tick=keep_cloud_and_grasps,
        )
        grasp_picture(found["cloud"], found["grasps"], config.gripper, out / "grasps.png", size=(900, 600))
        written.append(out / "grasps.png")
        poses: list[tuple[float, float]] = []

        def keep_pose(runner: Any) -> None:
            pose = runner.resources.robot.base_pose()
            poses.append((pose.x, pose.y))

        # Two frames a simulated second, small: the GIF of a minute's drive stays under a megabyte.
        small = dataclasses.replace(config, run=RunConfig(record_fps=2.0, record_size=(320, 180)))
        goal = (28.0, 15.0)
        drive = TrialSpec(
            "GoTo",
            config=small,
            seed=seed,
            blackboard=(("goal", f"{goal[0]};{goal[1]};0.3"),),
            out=Path(scratch) / "drive",
            record=out / "drive.gif",
            record_view="top",
        )
        run_trial(drive, on_tick=keep_pose)
        written.append(out / "drive.gif")
        prior = load_map(assets_dir() / config.navigation.map_file)
        map_picture(
            prior,
            out / "drive_map.png",
            route=np.array(poses),
            points=[poses[0], goal],
            labels=["start", "goal"],
            max_side=1000,
        )
        written.append(out / "drive_map.png")
    for name in ("plan_grasp", "goto"):
        path, tree_id = resolve(name, config=config.engine)
        loaded = load(path, tree_id, config=config.engine)
        tree_picture(loaded.root, out / f"tree_{name}.png", title=f"{loaded.tree_id} ({path.name})")
        written.append(out / f"tree_{name}.png")
    return written


if __name__ == "__main__":
    import sys

    if len(sys.argv) != 3 or sys.argv[1] != "readme":
        sys.exit("usage: python -m autotrans.pictures readme FOLDER   (makes the README's pictures there)")
    for made in readme_pictures(sys.argv[2]):
        print(f"wrote {made}")
