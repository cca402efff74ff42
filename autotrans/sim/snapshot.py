"""Pictures of the simulation for people: a chase-camera PNG, and frames rendered during a run (kept, or streamed)."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np
import pybullet as p
from PIL import Image

from autotrans.files import save_image_atomic
from autotrans.sim import quiet_native_output
from autotrans.sim.sensors import renderer_of


def render_rgb(
    client: int,
    target_xyz: Sequence[float],
    width: int = 1280,
    height: int = 720,
    distance: float = 5.0,
    heading_deg: float = 30.0,
    elevation_deg: float = 45.0,
    fov_deg: float = 50.0,
) -> np.ndarray:
    """Render an (H, W, 3) uint8 image from a camera looking at ``target_xyz``.

    Args:
        client: PyBullet client id.
        target_xyz: the point the camera looks at (the robot, say).
        width: image width (px).
        height: image height (px).
        distance: camera distance from the target (m).
        heading_deg: direction the camera looks in, in the world's x-y plane (deg from +x); the robot's
            heading puts the camera behind the robot.
        elevation_deg: how far the camera looks down (deg).
        fov_deg: vertical field of view (deg).
    """
    heading, elevation = np.radians(heading_deg), np.radians(elevation_deg)
    look = np.array([np.cos(elevation) * np.cos(heading), np.cos(elevation) * np.sin(heading), -np.sin(elevation)])
    eye = np.asarray(target_xyz, dtype=float) - distance * look
    view = p.computeViewMatrix(eye.tolist(), list(target_xyz), [0.0, 0.0, 1.0], physicsClientId=client)
    projection = p.computeProjectionMatrixFOV(fov_deg, width / height, 0.05, 200.0, physicsClientId=client)
    renderer = p.ER_BULLET_HARDWARE_OPENGL if renderer_of(client) == "egl" else p.ER_TINY_RENDERER
    with quiet_native_output():  # EGL prints its driver banner when an image size is first used
        _, _, rgba, _, _ = p.getCameraImage(
            width, height, view, projection, renderer=renderer, flags=p.ER_NO_SEGMENTATION_MASK, physicsClientId=client
        )
    return np.asarray(rgba, dtype=np.uint8).reshape(height, width, 4)[:, :, :3].copy()


def render_snapshot(
    client: int,
    target_xyz: Sequence[float],
    path: str | Path,
    width: int = 1280,
    height: int = 720,
    distance: float = 5.0,
    heading_deg: float = 30.0,
    elevation_deg: float = 45.0,
) -> Path:
    """Write a chase-camera picture of the scene around ``target_xyz`` (format from the suffix); return its path.

    A camera 5 m from the robot, behind it (``heading_deg`` = the robot's heading plus a little, to
    see past its side) and looking down at 45 degrees, shows the robot, its basket, the pile in front
    of it and a bin nearby.
    """
    image = render_rgb(client, target_xyz, width, height, distance, heading_deg, elevation_deg)
    path = Path(path)
    save_image_atomic(Image.fromarray(image), path)
    return path


class FrameRecorder:
    """Renders camera frames during a run, keeping them or handing each to ``sink`` (a video writer, say).

    Args:
        client: PyBullet client id.
        width: frame width (px); small frames keep long recordings light.
        height: frame height (px).
        distance: camera distance from the target (m), unless a capture gives its own.
        elevation_deg: how far the camera looks down (deg), unless a capture gives its own.
        sink: called with each frame instead of keeping it in ``frames``.
    """

    def __init__(
        self,
        client: int,
        width: int = 480,
        height: int = 270,
        distance: float = 6.0,
        elevation_deg: float = 45.0,
        sink: Callable[[np.ndarray], None] | None = None,
    ):
        self.client = client
        self.size = (width, height)
        self.distance = distance
        self.elevation_deg = elevation_deg
        self.frames: list[np.ndarray] = []
        self.count = 0
        self._sink = sink

    def capture(
        self,
        target_xyz: Sequence[float],
        heading_deg: float = 30.0,
        distance: float | None = None,
        elevation_deg: float | None = None,
    ) -> None:
        """Render one frame looking at ``target_xyz`` along ``heading_deg`` and keep it (or hand it to the sink)."""
        frame = render_rgb(
            self.client,
            target_xyz,
            *self.size,
            self.distance if distance is None else distance,
            heading_deg,
            self.elevation_deg if elevation_deg is None else elevation_deg,
        )
        self.count += 1
        if self._sink is None:
            self.frames.append(frame)
        else:
            self._sink(frame)

    def save_gif(self, path: str | Path, fps: float = 10.0) -> Path:
        """Write the frames as a looping GIF at ``fps`` frames per second and return its path.

        Raises:
            ValueError: when no frame was captured.
        """
        if not self.frames:
            raise ValueError("no frames captured; call capture() during the run")
        images = [Image.fromarray(frame) for frame in self.frames]
        path = Path(path)
        save_image_atomic(
            images[0],
            path,
            format="GIF",
            save_all=True,
            append_images=images[1:],
            duration=int(round(1000.0 / fps)),
            loop=0,
        )
        return path


#: One body's pose for a mirrored world: (body id, base position, base orientation, joint positions).
BodyPose = tuple[int, tuple[float, ...], tuple[float, ...], tuple[float, ...]]


def body_poses(client: int) -> list[BodyPose]:
    """Every body's base pose and joint positions now: what a copy of the world needs to look the same."""
    poses: list[BodyPose] = []
    for index in range(p.getNumBodies(physicsClientId=client)):
        body = p.getBodyUniqueId(index, physicsClientId=client)
        position, orientation = p.getBasePositionAndOrientation(body, physicsClientId=client)
        joints = p.getNumJoints(body, physicsClientId=client)
        states = p.getJointStates(body, range(joints), physicsClientId=client) if joints else []
        poses.append((body, tuple(position), tuple(orientation), tuple(state[0] for state in states)))
    return poses


def apply_body_poses(client: int, poses: Sequence[BodyPose]) -> None:
    """Put every body of a copy of the world where :func:`body_poses` found it (no physics step).

    A body the copy lacks (added to the original after the copy was made) is left out of the picture.
    """
    for body, position, orientation, joints in poses:
        try:
            p.resetBasePositionAndOrientation(body, position, orientation, physicsClientId=client)
            for joint, angle in enumerate(joints):
                p.resetJointState(body, joint, angle, physicsClientId=client)
        except p.error:
            continue
