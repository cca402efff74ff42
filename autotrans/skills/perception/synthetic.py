"""Synthetic single-view clouds of known shapes, for grasp tests and benchmarks.

A pinhole camera is ray-cast onto a floor, axis-aligned boxes and upright cylinders (exact
intersections, so the cloud has real occlusion).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from autotrans.interfaces import Grasp, PointCloud


@dataclass(frozen=True)
class Box:
    """An axis-aligned box standing between its low and high corners (metres)."""

    lo: tuple[float, float, float]
    hi: tuple[float, float, float]


@dataclass(frozen=True)
class Cylinder:
    """An upright cylinder standing on the floor at ``centre``."""

    centre: tuple[float, float]
    radius: float
    height: float


#: A shape the synthetic camera sees.
Shape = Box | Cylinder


def camera_rays(
    position: Sequence[float] | np.ndarray,
    target: Sequence[float] | np.ndarray,
    width: int,
    height: int,
    fov_deg: float,
) -> np.ndarray:
    """Unit ray directions of a pinhole camera (horizontal field of view fov_deg)."""
    eye, aim = np.asarray(position, float), np.asarray(target, float)
    forward = aim - eye
    forward /= np.linalg.norm(forward)
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    focal = (width / 2) / np.tan(np.radians(fov_deg) / 2)
    u, v = np.meshgrid(np.arange(width) - width / 2 + 0.5, np.arange(height) - height / 2 + 0.5)
    rays = forward + (u.reshape(-1, 1) * right - v.reshape(-1, 1) * up) / focal
    return rays / np.linalg.norm(rays, axis=1, keepdims=True)


def _hit_box(origin: np.ndarray, rays: np.ndarray, box: Box) -> np.ndarray:
    lo, hi = np.asarray(box.lo), np.asarray(box.hi)
    with np.errstate(divide="ignore", invalid="ignore"):
        t1, t2 = (lo - origin) / rays, (hi - origin) / rays
    near = np.nanmax(np.minimum(t1, t2), axis=1)
    far = np.nanmin(np.maximum(t1, t2), axis=1)
    return np.where((near <= far) & (near > 0), near, np.inf)


def _hit_cylinder(origin: np.ndarray, rays: np.ndarray, cyl: Cylinder) -> np.ndarray:
    ox, oy = origin[0] - cyl.centre[0], origin[1] - cyl.centre[1]
    a = rays[:, 0] ** 2 + rays[:, 1] ** 2
    b = 2 * (ox * rays[:, 0] + oy * rays[:, 1])
    c = ox**2 + oy**2 - cyl.radius**2
    disc = b * b - 4 * a * c
    with np.errstate(invalid="ignore", divide="ignore"):
        t_side = (-b - np.sqrt(disc)) / (2 * a)
    z_side = origin[2] + t_side * rays[:, 2]
    t_side = np.where((disc >= 0) & (t_side > 0) & (z_side >= 0) & (z_side <= cyl.height), t_side, np.inf)
    with np.errstate(divide="ignore", invalid="ignore"):
        t_top = (cyl.height - origin[2]) / rays[:, 2]
    px, py = ox + t_top * rays[:, 0], oy + t_top * rays[:, 1]
    t_top = np.where((t_top > 0) & (px**2 + py**2 <= cyl.radius**2), t_top, np.inf)
    return np.minimum(t_side, t_top)


def render(
    camera: Sequence[float],
    target: Sequence[float],
    shapes: Sequence[Shape],
    width: int = 320,
    height: int = 240,
    fov_deg: float = 45.0,
    noise: float = 0.0,
    rng: np.random.Generator | None = None,
    frame: str = "base",
) -> PointCloud:
    """Ray-cast a floor (z = 0) and shapes; return the hit points with the camera as viewpoint."""
    origin = np.asarray(camera, float)
    rays = camera_rays(origin, target, width, height, fov_deg)
    with np.errstate(divide="ignore"):
        t = np.where(rays[:, 2] < 0, -origin[2] / rays[:, 2], np.inf)
    for shape in shapes:
        hits = _hit_box(origin, rays, shape) if isinstance(shape, Box) else _hit_cylinder(origin, rays, shape)
        t = np.minimum(t, hits)
    hit = np.isfinite(t)
    ranges = t[hit]
    if noise and rng is not None:
        ranges = ranges + rng.normal(0.0, noise, len(ranges))
    points = origin + rays[hit] * ranges[:, None]
    return PointCloud(points=points, frame=frame, viewpoints=origin[None, :])


BOX = Box((0.55, -0.03, 0.0), (0.61, 0.02, 0.08))
CYLINDER = Cylinder(
    (
        0.60,
        0.15,
    ),
    0.035,
    0.10,
)
CAMERA = (0.0, 0.0, 0.9)
TARGET = (0.6, 0.05, 0.0)


def floor_scene(
    width: int = 240, height: int = 180, fov_deg: float = 25.0, rng: np.random.Generator | None = None
) -> PointCloud:
    """A box and a cylinder on the floor, seen from a camera 0.9 m up, 0.6 m behind them."""
    return render(
        CAMERA, TARGET, [BOX, CYLINDER], width, height, fov_deg=fov_deg, noise=0.0005 if rng else 0.0, rng=rng
    )


def grasp_on_shapes(
    grasps: Sequence[Grasp], shapes: Sequence[Shape], hand_depth: float, margin: float = 0.01, samples: int = 7
) -> np.ndarray:
    """Whether each grasp's centre line, hand base to fingertips, passes within ``margin`` of a shape."""
    steps = np.linspace(0.0, hand_depth, samples)
    line = np.array([[g.position + s * g.approach for s in steps] for g in grasps]).reshape(-1, 3)
    return np.asarray(on_shapes(line, shapes, margin).reshape(len(grasps), samples).any(axis=1))


def on_shapes(points: np.ndarray, shapes: Sequence[Shape], margin: float = 0.01) -> np.ndarray:
    """Which points lie within ``margin`` of one of the shapes (and above the floor by ``margin / 2``)."""
    inside = np.zeros(len(points), dtype=bool)
    for shape in shapes:
        if isinstance(shape, Box):
            lo, hi = np.asarray(shape.lo) - margin, np.asarray(shape.hi) + margin
            inside |= np.all((points >= lo) & (points <= hi), axis=1)
        else:
            radial = np.hypot(points[:, 0] - shape.centre[0], points[:, 1] - shape.centre[1])
            inside |= (radial <= shape.radius + margin) & (points[:, 2] <= shape.height + margin)
    return inside & (points[:, 2] > margin / 2)
