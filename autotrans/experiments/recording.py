"""``--record FILE.gif|FILE.mp4``: frames of a run on simulated time, written as an animated GIF or an MP4 video.

Each frame is captioned with its simulated time, the last one also with how the run ended (so even
a run that takes no simulated time gives two distinct frames: a GIF merges identical ones). A
recording holds the first frame (before the first tick), one frame each time the simulated clock
passes a multiple of ``1/run.record_fps``, and the last frame (after the tree ended), so a run that
takes no simulated time (``plan_grasp``) gives two frames and a 10-second drive at 10 frames per second
102. Views: ``chase`` (behind the robot, looking down at ``recording.chase_elevation_deg``) and ``top``
(from ``recording.top_distance`` above the robot, north up).

Rendering stays off the control loop where it can: on Linux with PyBullet's software renderer (headless,
no EGL), a forked copy of the process holds the same world (PyBullet's DIRECT world lives in the
process's memory), and at each frame the loop only reads every body's pose and joint positions and sends
them through a pipe; the copy puts its bodies there, renders, captions and encodes, on the other core.
Elsewhere (EGL, the GUI, macOS, Windows) frames are rendered in the loop at the record rate only, and
captioned and encoded in a writer thread fed through a bounded queue. An MP4 is streamed to ffmpeg (the
one the ``imageio-ffmpeg`` wheel carries) as frames come, so a long run does not hold its frames in
memory; a GIF keeps its palette frames until it is written (Pillow writes a GIF whole). Both files are
written under a temporary name and renamed when complete.
"""

from __future__ import annotations

import importlib.util
import math
import os
import queue
import threading
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from autotrans import files
from autotrans.config import Config
from autotrans.errors import InputError

#: Recording views: behind the robot, or from above.
VIEWS = ("chase", "top")
#: What each recording suffix holds, and the optional extra it needs (None: a core dependency).
SUFFIXES = {".gif": None, ".mp4": "video"}
#: Frames waiting for the writer thread, at most (about 40 MB of 480 x 270 frames).
_QUEUE_FRAMES = 100


def check_recording(path: Path, view: str) -> None:
    """Refuse, before any work, a recording that cannot be written: its suffix, its view, a missing extra, its folder.

    Raises:
        InputError: one line naming the fix (for ``.mp4`` without imageio-ffmpeg: the extra to install).
    """
    suffix = path.suffix.lower()
    if suffix not in SUFFIXES:
        raise InputError(f"recording (--record) {path}: name the file *.gif or *.mp4 (an animated GIF or an MP4 video)")
    if view not in VIEWS:
        raise InputError(f"recording view {view!r}: choose one of {', '.join(VIEWS)}")
    if suffix == ".mp4" and importlib.util.find_spec("imageio_ffmpeg") is None:
        raise InputError(
            f"recording (--record) {path}: MP4 needs imageio-ffmpeg, which is not installed; "
            "pip install 'autotrans[video]' (or record a .gif)"
        )
    files.check_output_file(path, "recording (--record)")


def _temporary(path: Path) -> Path:
    # The suffix stays last: ffmpeg picks the container from it.
    return path.with_name(f".{path.stem}.{os.getpid()}.part{path.suffix}")


class _GifWriter:
    """Palette frames kept until the end, then one looping GIF."""

    def __init__(self, path: Path, fps: float) -> None:
        self.path = path
        self.fps = fps
        self.frames: list[Any] = []

    def add(self, frame: np.ndarray) -> None:
        from PIL import Image

        # Fast octree: a twelfth of median cut's time per frame, and no visible loss on rendered scenes.
        self.frames.append(Image.fromarray(frame).quantize(colors=256, method=Image.Quantize.FASTOCTREE))

    def close(self) -> None:
        if not self.frames:
            return
        files.save_image_atomic(
            self.frames[0],
            self.path,
            format="GIF",
            save_all=True,
            append_images=self.frames[1:],
            duration=int(round(1000.0 / self.fps)),
            loop=0,
        )
        self.frames = []

    def abort(self) -> None:
        self.frames = []


class _Mp4Writer:
    """Frames streamed to ffmpeg (H.264, yuv420p, which every player reads) under a temporary name."""

    def __init__(self, path: Path, fps: float, size: tuple[int, int]) -> None:
        import imageio_ffmpeg

        self.path = path
        self.temporary = _temporary(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        # yuv420p wants even sizes; a block of 2 keeps the frame as rendered instead of scaling it to 16s.
        self._stream = imageio_ffmpeg.write_frames(
            str(self.temporary), size, fps=fps, codec="libx264", macro_block_size=2, ffmpeg_log_level="error"
        )
        self._stream.send(None)

    def add(self, frame: np.ndarray) -> None:
        self._stream.send(np.ascontiguousarray(frame))

    def close(self) -> None:
        self._stream.close()
        os.replace(self.temporary, self.path)

    def abort(self) -> None:
        try:
            self._stream.close()
        finally:
            self.temporary.unlink(missing_ok=True)


def _captioned(frame: np.ndarray, caption: str) -> np.ndarray:
    """The frame with ``caption`` in its top left corner, on a dark band so it reads on any scene."""
    from PIL import Image, ImageDraw

    image = Image.fromarray(frame)
    draw = ImageDraw.Draw(image)
    left, top, right, bottom = draw.textbbox((6, 4), caption)
    draw.rectangle((left - 3, top - 2, right + 3, bottom + 2), fill=(20, 20, 20))
    draw.text((6, 4), caption, fill=(255, 255, 255))
    return np.asarray(image)


class _WriterThread:
    """Captions frames and feeds them to a writer in a background thread, so encoding stays out of the control loop."""

    def __init__(self, writer: _GifWriter | _Mp4Writer) -> None:
        self.writer = writer
        self._queue: queue.Queue[tuple[np.ndarray, str] | None] = queue.Queue(maxsize=_QUEUE_FRAMES)
        self._error: BaseException | None = None
        self._thread = threading.Thread(target=self._work, name="recording-writer", daemon=True)
        self._thread.start()

    def _work(self) -> None:
        while True:
            item = self._queue.get()
            if item is None:
                return
            if self._error is None:
                try:
                    self.writer.add(_captioned(*item))
                except BaseException as error:  # noqa: BLE001 - raised again in the control thread at close
                    self._error = error

    def put(self, frame: np.ndarray, caption: str) -> None:
        self._queue.put((frame, caption))

    def _drain(self) -> None:
        self._queue.put(None)
        self._thread.join()

    def close(self) -> None:
        """Wait for the frames in the queue, then finish the file (raises what the writer raised)."""
        self._drain()
        if self._error is not None:
            self.writer.abort()
            raise self._error
        self.writer.close()

    def abort(self) -> None:
        """Stop and leave nothing written."""
        self._drain()
        self.writer.abort()


def _render_worker(
    connection: Any, client: int, size: tuple[int, int], make_writer: Callable[[], _GifWriter | _Mp4Writer]
) -> None:
    """The forked renderer: poses in, frames rendered in its copy of the world, captioned and written."""
    import signal

    from autotrans.sim.snapshot import apply_body_poses, render_rgb

    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the control loop's to handle; it says abort
    writer = make_writer()
    try:
        while True:
            message = connection.recv()
            if message == "close":
                writer.close()
                connection.send("ok")
                return
            if message == "abort":
                writer.abort()
                return
            poses, (target, heading, distance, elevation), caption = message
            apply_body_poses(client, poses)
            frame = render_rgb(client, target, size[0], size[1], distance, heading, elevation)
            writer.add(_captioned(frame, caption))
    except BaseException as error:  # noqa: BLE001 - reported to the control loop, which raises it
        writer.abort()
        try:
            connection.send(f"{type(error).__name__}: {error}")
        except OSError:
            pass


class _ForkedRenderer:
    """Renders and writes frames in a forked copy of the world, on the other core: the loop only sends poses.

    PyBullet's DIRECT world lives in the process's memory, so a fork holds the same bodies with the same
    ids; each frame costs the control loop one read of every body's pose (about a millisecond).
    """

    def __init__(self, client: int, size: tuple[int, int], make_writer: Callable[[], _GifWriter | _Mp4Writer]):
        import multiprocessing

        context = multiprocessing.get_context("fork")
        self._connection, child = context.Pipe()
        self._process = context.Process(
            target=_render_worker, args=(child, client, size, make_writer), name="recording-renderer", daemon=True
        )
        self._process.start()
        child.close()
        self.client = client
        # Poses wait here, not in the pipe, so a renderer slower than the run never holds the loop up (a frame's
        # poses are a few kB); the sender thread starts after the fork, which copies only the forking thread.
        self._outbox: queue.Queue[Any] = queue.Queue()
        self._sender = threading.Thread(target=self._send, name="recording-sender", daemon=True)
        self._sender.start()

    def _send(self) -> None:
        while True:
            message = self._outbox.get()
            try:
                self._connection.send(message)
            except OSError:
                return  # the renderer ended; close() reports why
            if message in ("close", "abort"):
                return

    def put(self, camera: tuple[Any, float, float, float], caption: str) -> None:
        from autotrans.sim.snapshot import body_poses

        self._outbox.put((body_poses(self.client), camera, caption))

    def close(self) -> None:
        """Wait for the frames sent, then the file complete (raises what the renderer met)."""
        self._outbox.put("close")
        self._sender.join()
        reply = self._connection.recv() if self._connection.poll(None) else "the renderer ended"
        self._process.join()
        if reply != "ok":
            raise RuntimeError(f"recording: {reply}")

    def abort(self) -> None:
        """Stop and leave nothing written."""
        try:
            while True:  # frames not yet sent are dropped, not rendered
                self._outbox.get_nowait()
        except queue.Empty:
            pass
        self._outbox.put("abort")
        self._sender.join()
        self._process.join()


def _can_fork_renderer(client: int) -> bool:
    """A forked copy renders like the original with PyBullet's software renderer on Linux, headless."""
    import sys

    from autotrans.sim.snapshot import renderer_of

    return sys.platform.startswith("linux") and renderer_of(client) != "egl" and _connection_is_direct(client)


def _connection_is_direct(client: int) -> bool:
    import pybullet as p

    return bool(p.getConnectionInfo(physicsClientId=client).get("connectionMethod") == p.DIRECT)


class RunRecording:
    """The frames of one run in a world, on its simulated clock.

    Args:
        session: the trial's :class:`~autotrans.sim.session.SimSession`.
        path: the recording (``.gif`` or ``.mp4``, checked by :func:`check_recording`).
        view: ``chase`` or ``top``.
        config: ``run.record_fps``, ``run.record_size`` and the ``recording`` section.
    """

    def __init__(self, session: Any, path: Path, view: str, config: Config) -> None:
        from autotrans.sim.snapshot import FrameRecorder

        self.session = session
        self.path = path
        self.view = view
        self.settings = config.recording
        self.period = 1.0 / config.run.record_fps
        width, height = (int(v) for v in config.run.record_size)
        fps = config.run.record_fps

        def make_writer() -> _GifWriter | _Mp4Writer:
            return _Mp4Writer(path, fps, (width, height)) if path.suffix.lower() == ".mp4" else _GifWriter(path, fps)

        client = session.world.client
        self._writer: _WriterThread | _ForkedRenderer
        self.caption = ""
        self.recorder: FrameRecorder | None = None
        if _can_fork_renderer(client):
            self._writer = _ForkedRenderer(client, (width, height), make_writer)
        else:
            threaded = _WriterThread(make_writer())
            self._writer = threaded
            self.recorder = FrameRecorder(client, width, height, sink=lambda frame: threaded.put(frame, self.caption))
        self.count = 0
        self._next_due = self.period
        self.times: list[float] = []

    @property
    def frames(self) -> int:
        """Frames captured so far."""
        return self.count

    def capture(self, ending: str = "") -> None:
        """Render one frame of the robot now, from the recording's view, captioned with the time (and ``ending``)."""
        now = float(self.session.world.clock.now())
        self.caption = f"t = {now:.2f} s" + (f"  {ending}" if ending else "")
        robot = self.session.robot
        aim = robot.base_matrix()[:3, 3] + np.array([0.0, 0.0, 0.5])
        yaw = math.degrees(robot.base_pose().yaw)
        if self.view == "top":
            # Nearly straight down (PyBullet's view matrix needs the look direction off the up axis), north up.
            camera = (aim.tolist(), 90.0, self.settings.top_distance, 89.0)
        else:
            # Behind the robot and a little to its side, so the arm does not hide what it works on.
            camera = (aim.tolist(), yaw + 35.0, self.settings.chase_distance, self.settings.chase_elevation_deg)
        if self.recorder is None:
            assert isinstance(self._writer, _ForkedRenderer)
            self._writer.put(camera, self.caption)
        else:
            self.recorder.capture(*camera)
        self.count += 1
        self.times.append(now)

    def start(self) -> None:
        """The first frame, before the first tick."""
        self.capture()

    def after_step(self) -> None:
        """A frame when the simulated clock has passed the next multiple of the frame period."""
        now = self.session.world.clock.now()
        if now + 1e-9 >= self._next_due:
            self.capture()
            self._next_due = (math.floor(now / self.period + 1e-9) + 1) * self.period

    def wrap(self, step: Callable[[], None]) -> Callable[[], None]:
        """``step`` followed by :meth:`after_step`."""

        def step_and_record() -> None:
            step()
            self.after_step()

        return step_and_record

    def finish(self, ending: str = "end") -> Path:
        """The last frame (captioned with ``ending``, how the run ended), then the file complete; returns its path."""
        self.capture(ending)
        self._writer.close()
        return self.path

    def abort(self) -> None:
        """Stop recording and leave no file."""
        self._writer.abort()
