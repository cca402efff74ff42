from __future__ import annotations

import numpy as np
from bare_client import add_box, bare_client
from PIL import Image

from autotrans.sim.scene import build_scene
from autotrans.sim.snapshot import FrameRecorder, render_rgb, render_snapshot
from autotrans.sim.worlds import load_world


def test_snapshot_shows_the_scene(tmp_path):
    with bare_client() as client:
        scene = build_scene(client, load_world("dock"), "fruits", 0, drop=(34.0, 16.0))
        px, py = scene.pick
        add_box(client, (0.76, 0.69, 0.415), (px - 1.6, py, 0.415))
        path = render_snapshot(client, (px - 0.8, py, 0.3), tmp_path / "snap.png", width=320, height=180)
        image = np.asarray(Image.open(path))
        assert image.shape == (180, 320, 3)
        # The bin is dark green, the oranges orange: both are in the picture.
        r, g, b = (image[..., i].astype(int) for i in range(3))
        assert np.sum((g > r + 30) & (g > b + 30)) > 20
        assert np.sum((r > 180) & (g > 90) & (g < 170) & (b < 60)) > 5
        top_down = render_rgb(client, (px, py, 0.0), 160, 90, distance=2.0, elevation_deg=89.0)
        assert top_down.shape == (90, 160, 3) and top_down.std() > 5


def test_frames_become_a_gif(tmp_path):
    with bare_client() as client:
        add_box(client, (2.0, 2.0, 0.05), (0.0, 0.0, -0.05))
        add_box(client, (0.2, 0.2, 0.2), (0.0, 0.0, 0.2))
        add_box(client, (0.1, 0.3, 0.1), (0.6, 0.3, 0.1))  # asymmetric, so no two frames are alike
        recorder = FrameRecorder(client, width=96, height=54, distance=2.0)
        for heading in (0.0, 90.0, 180.0):
            recorder.capture((0.0, 0.0, 0.2), heading_deg=heading)
        path = recorder.save_gif(tmp_path / "run.gif", fps=5)
        gif = Image.open(path)
        assert gif.n_frames == 3 and gif.size == (96, 54)
