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
