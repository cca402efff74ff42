"""Map files in ROS map_server's format: a YAML description and a PGM (or PNG) image.

Reading follows map_server's ``image_loader``: a pixel's occupancy probability is
``p = (255 - v) / 255`` (``v / 255`` with ``negate: 1``), colour pixels averaged over their
channels; then, by ``mode``:

- ``trinary`` (the default): ``p > occupied_thresh`` -> 100, ``p < free_thresh`` -> 0, else -1 (unknown);
- ``scale``: as trinary at both ends, in between ``99 * (p - free_thresh) / (occupied_thresh - free_thresh)``;
- ``raw``: the pixel value itself (0..100, anything else unknown).

The image's top row is the map's last row (largest y), as map_server reads it. Writing follows
``map_saver``: free cells 254, occupied 0, unknown 205, with thresholds 0.65 / 0.196, so a saved
map reads back cell for cell. Every problem with a file is one :class:`~autotrans.errors.InputError`
line naming the file, the key or place, and the fix.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from autotrans.errors import InputError
from autotrans.files import write_atomic
from autotrans.interfaces import Pose2D
from autotrans.skills.navigation.grid import FREE, OCCUPIED, UNKNOWN, GridGeometry, OccupancyGrid

MODES = ("trinary", "scale", "raw")
#: map_saver's pixel values and thresholds.
SAVED_FREE, SAVED_OCCUPIED, SAVED_UNKNOWN = 254, 0, 205
SAVED_OCCUPIED_THRESH, SAVED_FREE_THRESH = 0.65, 0.196


def _number(data: dict[str, Any], key: str, path: Path, *, positive: bool = False) -> float:
    if key not in data:
        raise InputError(f"{path}: no '{key}'; map_server files give it (e.g. '{key}: 0.05')")
    value = data[key]
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise InputError(f"{path}: '{key}' is {value!r}; give a finite number")
    if positive and value <= 0:
        raise InputError(f"{path}: '{key}' is {value}; it must be greater than 0")
    return float(value)


def _read_yaml(path: Path) -> dict[str, Any]:
    import yaml

    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError(f"{path}: no such map file; give the YAML file of a map_server map") from None
    except (OSError, UnicodeDecodeError) as error:
        raise InputError(f"{path}: cannot read it ({error}); give the YAML file of a map_server map") from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as error:
        mark = getattr(error, "problem_mark", None)
        place = f" at line {mark.line + 1}" if mark is not None else ""
        raise InputError(f"{path}: not valid YAML{place}; fix the file (see map_server's format)") from None
    if not isinstance(data, dict):
        raise InputError(f"{path}: not a map description; expected keys image, resolution, origin, ...")
    return data


def _probabilities(image_path: Path, yaml_path: Path, negate: bool) -> tuple[np.ndarray, np.ndarray]:
    """Occupancy probabilities (rows bottom-up, as the map's rows) and the raw grey values of an image."""
    from PIL import Image, UnidentifiedImageError

    try:
        with Image.open(image_path) as image:
            image.load()
            if image.mode in ("RGB", "RGBA", "P", "LA"):
                grey = np.asarray(image.convert("RGB"), dtype=float).mean(axis=2)  # map_server averages channels
            else:
                grey = np.asarray(image.convert("L"), dtype=float)
    except FileNotFoundError:
        raise InputError(f"{yaml_path}: its image {image_path} does not exist; fix 'image'") from None
    except (UnidentifiedImageError, OSError, ValueError) as error:
        raise InputError(f"{yaml_path}: its image {image_path} cannot be read ({error}); give a PGM or PNG") from None
    if grey.ndim != 2 or grey.size == 0:
        raise InputError(f"{yaml_path}: its image {image_path} is empty; give an image with pixels")
    p = grey / 255.0 if negate else (255.0 - grey) / 255.0
    return p[::-1], grey[::-1]


def load_map(path: str | Path) -> OccupancyGrid:
    """Read a map_server map (the YAML; the image path inside it is relative to the YAML's folder).

    Raises:
        InputError: for a missing or unreadable file, a missing key, or a value out of range.
    """
    yaml_path = Path(path)
    data = _read_yaml(yaml_path)
    image = data.get("image")
    if not isinstance(image, str) or not image:
        raise InputError(f"{yaml_path}: no 'image'; name the map's PGM file (e.g. 'image: map.pgm')")
    image_path = Path(image) if Path(image).is_absolute() else yaml_path.parent / image
    resolution = _number(data, "resolution", yaml_path, positive=True)
    origin = data.get("origin")
    if (
        not isinstance(origin, (list, tuple))
        or len(origin) != 3
        or not all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in origin)
    ):
        raise InputError(f"{yaml_path}: 'origin' is {origin!r}; give [x, y, yaw] (finite numbers)")
    negate = data.get("negate", 0)
    if negate not in (0, 1, True, False):
        raise InputError(f"{yaml_path}: 'negate' is {negate!r}; give 0 or 1")
    mode = data.get("mode", "trinary")
    if mode not in MODES:
        raise InputError(f"{yaml_path}: 'mode' is {mode!r}; give one of {', '.join(MODES)}")
    occupied_thresh = _number(data, "occupied_thresh", yaml_path)
    free_thresh = _number(data, "free_thresh", yaml_path)
    if not 0.0 <= free_thresh < occupied_thresh <= 1.0:
        raise InputError(
            f"{yaml_path}: free_thresh {free_thresh} and occupied_thresh {occupied_thresh} must satisfy "
            "0 <= free_thresh < occupied_thresh <= 1"
        )
    p, raw = _probabilities(image_path, yaml_path, bool(negate))
    cells = np.full(p.shape, UNKNOWN, dtype=np.int8)
    if mode == "raw":
        valid = (raw >= 0) & (raw <= OCCUPIED)
        cells[valid] = raw[valid].astype(np.int8)
    else:
        cells[p > occupied_thresh] = OCCUPIED
        cells[p < free_thresh] = FREE
        if mode == "scale":
            between = (p >= free_thresh) & (p <= occupied_thresh)
            cells[between] = (99.0 * (p[between] - free_thresh) / (occupied_thresh - free_thresh)).astype(np.int8)
    geometry = GridGeometry(p.shape[1], p.shape[0], resolution, Pose2D(*(float(v) for v in origin)))
    return OccupancyGrid(geometry, cells)


def save_map(grid: OccupancyGrid, path: str | Path) -> Path:
    """Write ``grid`` as map_saver does: ``path`` (the YAML) and a PGM of the same stem beside it.

    Returns:
        The YAML's path.
    """
    import io

    from PIL import Image

    yaml_path = Path(path)
    if yaml_path.suffix.lower() not in (".yaml", ".yml"):
        raise InputError(f"{yaml_path}: a map is written as YAML + PGM; name the file *.yaml")
    image_path = yaml_path.with_suffix(".pgm")
    pixels = np.full(grid.data.shape, SAVED_UNKNOWN, dtype=np.uint8)
    pixels[(grid.data >= 0) & (grid.data <= 100 * SAVED_FREE_THRESH)] = SAVED_FREE
    pixels[grid.data >= 100 * SAVED_OCCUPIED_THRESH] = SAVED_OCCUPIED
    buffer = io.BytesIO()
    Image.fromarray(pixels[::-1]).save(buffer, format="PPM")  # greyscale PPM is PGM (P5)
    origin = grid.geometry.origin
    description = (
        f"image: {image_path.name}\n"
        f"resolution: {grid.geometry.resolution:.6f}\n"
        f"origin: [{origin.x:.6f}, {origin.y:.6f}, {origin.yaw:.6f}]\n"
        "negate: 0\n"
        f"occupied_thresh: {SAVED_OCCUPIED_THRESH}\n"
        f"free_thresh: {SAVED_FREE_THRESH}\n"
    )
    write_atomic(image_path, buffer.getvalue())
    write_atomic(yaml_path, description)
    return yaml_path
