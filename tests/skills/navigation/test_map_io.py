from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from autotrans.errors import InputError
from autotrans.interfaces import Pose2D
from autotrans.skills.navigation.grid import GridGeometry, OccupancyGrid
from autotrans.skills.navigation.map_io import load_map, save_map

SANDBOX = Path(__file__).resolve().parents[3] / ".." / "shared" / "data" / "tb3_sandbox.yaml"


def write_map(folder: Path, pixels: np.ndarray, **overrides) -> Path:
    Image.fromarray(pixels.astype(np.uint8)).save(folder / "m.pgm")
    fields = {
        "image": "m.pgm",
        "resolution": 0.1,
        "origin": "[1.0, 2.0, 0.5]",
        "negate": 0,
        "occupied_thresh": 0.65,
        "free_thresh": 0.196,
        **overrides,
    }
    text = "".join(f"{k}: {v}\n" for k, v in fields.items() if v is not None)
    (folder / "m.yaml").write_text(text)
    return folder / "m.yaml"


def test_trinary_thresholds_rows_and_origin(tmp_path):
    # top image row is the map's last row; black occupied, white free, mid grey unknown
    pixels = np.array([[0, 254, 205], [254, 254, 0]])
    grid = load_map(write_map(tmp_path, pixels))
    assert grid.data.tolist() == [[0, 0, 100], [100, 0, -1]]
    assert grid.geometry == GridGeometry(3, 2, 0.1, Pose2D(1.0, 2.0, 0.5))


def test_negate_and_scale_modes(tmp_path):
    pixels = np.array([[0, 255, 128]])
    assert load_map(write_map(tmp_path, pixels, negate=1)).data.tolist() == [[0, 100, -1]]
    scaled = load_map(write_map(tmp_path, pixels, mode="scale")).data
    p = (255 - 128) / 255
    assert scaled.tolist() == [[100, 0, int(99 * (p - 0.196) / (0.65 - 0.196))]]


def test_a_saved_map_reads_back_cell_for_cell(tmp_path):
    rng = np.random.default_rng(0)
    data = rng.choice(np.array([-1, 0, 100], dtype=np.int8), size=(7, 9))
    grid = OccupancyGrid(GridGeometry(9, 7, 0.05, Pose2D(-3.0, 4.5, 0.25)), data)
    back = load_map(save_map(grid, tmp_path / "out.yaml"))
    assert back.geometry == grid.geometry and (back.data == data).all()
    assert (tmp_path / "out.pgm").read_bytes().startswith(b"P5")


@pytest.mark.skipif(not SANDBOX.exists(), reason="../shared/data/tb3_sandbox.yaml is absent (no shared data here)")
def test_a_real_ros_map():
    grid = load_map(SANDBOX)
    assert grid.geometry.shape == (384, 384) and grid.geometry.resolution == pytest.approx(0.05)
    assert grid.geometry.origin == Pose2D(-10.0, -10.0, 0.0)
    assert grid.occupied().sum() > 500 and (grid.data == 0).sum() > 5000


@pytest.mark.parametrize(
    "overrides, message",
    [
        ({"resolution": None}, "no 'resolution'"),
        ({"resolution": ".nan"}, "'resolution' is nan"),
        ({"resolution": -1}, "must be greater than 0"),
        ({"origin": "[1, 2]"}, "'origin' is [1, 2]"),
        ({"image": "missing.pgm"}, "does not exist"),
        ({"mode": "fancy"}, "'mode' is 'fancy'"),
        ({"negate": 3}, "'negate' is 3"),
        ({"free_thresh": 0.9}, "must satisfy"),
    ],
)
def test_bad_map_files_are_one_clear_line(tmp_path, overrides, message):
    path = write_map(tmp_path, np.zeros((2, 2)), **overrides)
    with pytest.raises(InputError) as error:
        load_map(path)
    assert len(error.value.problems) == 1 and message in error.value.problems[0]
    assert str(path) in error.value.problems[0]


def test_missing_and_broken_files(tmp_path):
    with pytest.raises(InputError, match="no such map file"):
        load_map(tmp_path / "none.yaml")
    (tmp_path / "bad.yaml").write_text("image: [unclosed\n")
    with pytest.raises(InputError, match="not valid YAML at line"):
        load_map(tmp_path / "bad.yaml")
    (tmp_path / "m.pgm").write_bytes(b"P5 nonsense")
    (tmp_path / "m.yaml").write_text(
        "image: m.pgm\nresolution: 0.1\norigin: [0,0,0]\noccupied_thresh: 0.65\nfree_thresh: 0.2\n"
    )
    with pytest.raises(InputError, match="cannot be read"):
        load_map(tmp_path / "m.yaml")
