"""The output paths of a trial: checked before any work starts, run folders made unique.

Every path a trial writes (its run folder, the folder of run folders, a recording) is checked up
front, so a mistake costs one line and no work: an existing file where a folder goes, a folder that
is not empty (unless forced), a parent that is a file or cannot be written. Writing errors later on
(a full disk) become :class:`~autotrans.errors.InputError` too, naming the file.
"""

from __future__ import annotations

import os
from datetime import UTC, datetime
from pathlib import Path

from autotrans.errors import InputError


def _nearest_existing(path: Path) -> Path:
    for candidate in (path, *path.parents):
        if candidate.exists():
            return candidate
    return Path(".")


def _check_can_create(path: Path, what: str) -> None:
    """``path`` does not exist yet: its nearest existing ancestor must be a folder we may write in."""
    ancestor = _nearest_existing(path.absolute().parent)
    if not ancestor.is_dir():
        raise InputError(f"{what} {path}: {ancestor} is a file, not a folder; choose a path under a folder")
    if not os.access(ancestor, os.W_OK | os.X_OK):
        raise InputError(f"{what} {path}: cannot write in {ancestor} (permission denied); choose another place")


def check_run_folder(path: Path, what: str, force: bool) -> None:
    """Refuse a run folder that cannot be used: a file, a non-empty folder (unless ``force``), or unwritable.

    Raises:
        InputError: naming the path and the fix.
    """
    if path.exists():
        if not path.is_dir():
            raise InputError(f"{what} {path}: is a file; give a folder (new, or empty)")
        if not force and any(path.iterdir()):
            raise InputError(f"{what} {path}: the folder is not empty; give a new folder, or --force to write into it")
        if not os.access(path, os.W_OK | os.X_OK):
            raise InputError(f"{what} {path}: cannot write in it (permission denied); choose another folder")
        return
    _check_can_create(path, what)


def check_runs_dir(path: Path, what: str) -> None:
    """The folder that holds run folders: it must be (or become) a folder we may write in.

    Raises:
        InputError: naming the path and the fix.
    """
    if path.exists():
        if not path.is_dir():
            raise InputError(f"{what} {path}: is a file; set it to a folder")
        if not os.access(path, os.W_OK | os.X_OK):
            raise InputError(f"{what} {path}: cannot write in it (permission denied); set it to another folder")
        return
    _check_can_create(path, what)


def check_output_file(path: Path, what: str, suffix: str, kind: str) -> None:
    """A file the trial writes at its end: right suffix (``kind`` says what it holds), not a folder, writable.

    Raises:
        InputError: naming the path and the fix.
    """
    if path.suffix.lower() != suffix:
        raise InputError(f"{what} {path}: only {kind} are written; name the file *{suffix}")
    if path.is_dir():
        raise InputError(f"{what} {path}: is a folder; give a file name")
    if path.exists():
        if not os.access(path, os.W_OK) or not os.access(path.parent, os.W_OK | os.X_OK):
            raise InputError(f"{what} {path}: cannot write it (permission denied); choose another file")
        return
    _check_can_create(path, what)


def make_unique_run_folder(runs_dir: Path, stem: str) -> Path:
    """Create and return ``runs_dir/<stem>-<UTC time>``, with ``-2``, ``-3``, ... when that exists already.

    Creating the folder is what claims the name, so two runs started in the same second (even in two
    processes) never share a folder.
    """
    runs_dir.mkdir(parents=True, exist_ok=True)
    base = f"{stem}-{datetime.now(UTC).strftime('%Y%m%d-%H%M%S')}"
    number = 1
    while True:
        candidate = runs_dir / (base if number == 1 else f"{base}-{number}")
        try:
            candidate.mkdir()
        except FileExistsError:
            number += 1
            continue
        return candidate


def write_failure(path: Path, error: OSError) -> InputError:
    """One line for a file that could not be written."""
    reason = error.strerror or str(error)
    return InputError(f"{path}: cannot write it ({reason}); free room or choose another place")
