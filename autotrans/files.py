"""Writing files so that a reader never sees half of one: through a temporary file in the same folder.

Every file autotrans writes (run folders, pictures, point clouds, generated assets, benchmark
results) goes through :func:`write_atomic`, so a run that is killed leaves either the old file or
the new one. A new file gets the mode ``open()`` would give it (0666 less the umask, so 0644
usually); a replaced file keeps its mode.

Output paths a user names are checked before any work starts (:func:`check_output_file`,
:func:`check_output_dir`, :func:`image_format`), and a write that fails anyway raises
:class:`~autotrans.errors.OutputError`: one line naming the file, the reason and the fix.
"""

from __future__ import annotations

import io
import json
import os
import stat
import tempfile
from pathlib import Path
from typing import Any

from autotrans.errors import OutputError

# Pillow's format name for each picture suffix autotrans writes (what ``-o PICTURE`` accepts).
IMAGE_FORMATS = {
    ".png": "PNG",
    ".jpg": "JPEG",
    ".jpeg": "JPEG",
    ".bmp": "BMP",
    ".tif": "TIFF",
    ".tiff": "TIFF",
    ".gif": "GIF",
}


def _current_umask() -> int:
    # The only portable way to read the umask is to set it and put it back.
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _nearest_existing(path: Path) -> Path:
    """``path`` itself, or the closest of its ancestors that exists."""
    candidate = path
    while not candidate.exists() and candidate != candidate.parent:
        candidate = candidate.parent
    return candidate


def _probe_folder(folder: Path) -> str | None:
    """Why no file can be created in ``folder`` (an existing directory), or None when one can."""
    try:
        handle, probe = tempfile.mkstemp(dir=folder, prefix=".autotrans-probe-", suffix=".tmp")
    except OSError as error:
        return error.strerror or str(error)
    os.close(handle)
    Path(probe).unlink(missing_ok=True)
    return None


def _check_parent(target: Path, what: str) -> None:
    """Refuse ``target`` when the folder it would go into cannot be made or written to."""
    existing = _nearest_existing(target.parent)
    if not existing.is_dir():
        raise OutputError(f"{what} {target}: {existing} is a file, not a folder; choose a path in a folder")
    reason = _probe_folder(existing)
    if reason is not None:
        raise OutputError(f"{what} {target}: cannot write in {existing} ({reason}); choose a folder you can write to")


def check_output_file(path: str | Path, what: str) -> Path:
    """Check, before any work, that a file can be written at ``path``; return it as a Path.

    Args:
        path: the file the user named.
        what: how the user named it, for the message (``"-o"``, ``"--json"``).

    Raises:
        OutputError: when ``path`` is a folder, lies under a file, or its folder cannot be written to.
    """
    target = Path(path)
    if str(path).strip() == "":
        raise OutputError(f"{what}: the file name is empty; give a file name")
    if target.is_dir():
        raise OutputError(f"{what} {target}: is a folder; give a file name (e.g. {target / 'out'}{target.suffix})")
    _check_parent(target, what)
    return target


def check_output_dir(path: str | Path, what: str, must_be_empty: bool = False) -> Path:
    """Check, before any work, that a folder can be made (or used) at ``path``; return it as a Path.

    Args:
        path: the folder the user named.
        what: how the user named it, for the message (``"--clouds"``, ``"--out"``).
        must_be_empty: also refuse an existing folder that holds anything.

    Raises:
        OutputError: when ``path`` is a file, lies under a file, is not empty (if asked), or cannot be written to.
    """
    target = Path(path)
    if str(path).strip() == "":
        raise OutputError(f"{what}: the folder name is empty; give a folder")
    if target.exists() and not target.is_dir():
        raise OutputError(f"{what} {target}: is a file, not a folder; give a folder (it is made when missing)")
    if target.is_dir():
        if must_be_empty and any(target.iterdir()):
            raise OutputError(f"{what} {target}: the folder is not empty; give a new or empty folder")
        reason = _probe_folder(target)
        if reason is not None:
            raise OutputError(f"{what} {target}: cannot write in it ({reason}); choose a folder you can write to")
        return target
    _check_parent(target, what)
    return target


def image_format(path: str | Path, what: str) -> str:
    """Pillow's format for a picture path, from its suffix (``.png`` -> ``"PNG"``).

    Raises:
        OutputError: for a suffix autotrans cannot write, naming the known ones.
    """
    suffix = Path(path).suffix.lower()
    if suffix not in IMAGE_FORMATS:
        known = ", ".join(IMAGE_FORMATS)
        shown = f"unknown picture suffix {suffix!r}" if suffix else "no suffix"
        raise OutputError(f"{what} {path}: {shown}; pictures are written as {known}: name the file so")
    return IMAGE_FORMATS[suffix]


def write_atomic(path: str | Path, content: str | bytes) -> Path:
    """Write ``content`` (text as UTF-8, line ends as given) to ``path`` atomically; make its folder.

    Raises:
        OutputError: when the folder cannot be made or the file cannot be written (one line, with the reason).
    """
    target = Path(path)
    payload = content.encode("utf-8") if isinstance(content, str) else content
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        try:
            mode = stat.S_IMODE(target.stat().st_mode)
        except FileNotFoundError:
            mode = 0o666 & ~_current_umask()
        handle, temporary = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=".tmp")
    except OSError as error:
        raise OutputError(f"{target}: cannot write ({error.strerror or error}); choose another path") from error
    try:
        with os.fdopen(handle, "wb") as stream:
            os.fchmod(stream.fileno(), mode)  # mkstemp makes 0600; give the mode open() would
            stream.write(payload)
        os.replace(temporary, target)
    except BaseException as error:
        Path(temporary).unlink(missing_ok=True)
        if isinstance(error, OSError):
            raise OutputError(f"{target}: cannot write ({error.strerror or error}); choose another path") from error
        raise
    return target


def write_json_atomic(path: str | Path, data: Any, indent: int | None = 2) -> Path:
    """Write ``data`` as JSON (objects that JSON does not know become their text) atomically."""
    return write_atomic(path, json.dumps(data, indent=indent, default=str) + "\n")


def save_image_atomic(image: Any, path: str | Path, **options: Any) -> Path:
    """Save a Pillow image atomically, in the format its suffix names (``options`` go to ``Image.save``).

    Raises:
        OutputError: for a suffix that is not a known picture format (unless ``format=`` is given).
    """
    buffer = io.BytesIO()
    options.setdefault("format", image_format(path, "picture"))
    if options["format"] == "JPEG" and image.mode not in ("RGB", "L"):
        image = image.convert("RGB")  # JPEG has no alpha channel
    image.save(buffer, **options)
    return write_atomic(path, buffer.getvalue())
