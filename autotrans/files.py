"""Writing files so that a reader never sees half of one: through a temporary file in the same folder.

Every file autotrans writes (run folders, pictures, point clouds, generated assets, benchmark
results) goes through :func:`write_atomic`, so a run that is killed leaves either the old file or
the new one.
"""

from __future__ import annotations

import io
import json
import os
import tempfile
from pathlib import Path
from typing import Any


def write_atomic(path: str | Path, content: str | bytes) -> Path:
    """Write ``content`` (text as UTF-8, line ends as given) to ``path`` atomically; make its folder."""
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    payload = content.encode("utf-8") if isinstance(content, str) else content
    handle, temporary = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=".tmp")
    try:
        with os.fdopen(handle, "wb") as stream:
            stream.write(payload)
        os.replace(temporary, target)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise
    return target


def write_json_atomic(path: str | Path, data: Any, indent: int | None = 2) -> Path:
    """Write ``data`` as JSON (objects that JSON does not know become their text) atomically."""
    return write_atomic(path, json.dumps(data, indent=indent, default=str) + "\n")


def save_image_atomic(image: Any, path: str | Path, **options: Any) -> Path:
    """Save a Pillow image (``options`` go to ``Image.save``, e.g. ``format="GIF"``) atomically."""
    buffer = io.BytesIO()
    options.setdefault("format", Path(path).suffix.lstrip(".").upper() or "PNG")
    image.save(buffer, **options)
    return write_atomic(path, buffer.getvalue())
