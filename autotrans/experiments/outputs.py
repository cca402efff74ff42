"""The output paths of a trial: checked before any work starts, run folders made unique.

Every path a trial writes (its run folder, the folder of run folders, a recording) is checked up
front, so a mistake costs one line and no work: an existing file where a folder goes, a folder that
is not empty (unless forced), a parent that is a file or cannot be written. Writing errors later on
(a full disk) become :class:`~autotrans.errors.InputError` too, naming the file.
"""

from __future__ import annotations

from datetime import UTC, datetime
from pathlib import Path

from autotrans import files
from autotrans.errors import InputError
from autotrans.files import check_output_dir


def check_run_folder(path: Path, what: str, force: bool) -> None:
    """Refuse a run folder that cannot be used: a file, a non-empty folder (unless ``force``), or unwritable.

    Raises:
        InputError: naming the path and the fix.
    """
    if not force and path.is_dir() and any(path.iterdir()):
        raise InputError(f"{what} {path}: the folder is not empty; give a new folder, or --force to write into it")
    check_output_dir(path, what)


def check_output_file(path: Path, what: str, suffix: str, kind: str) -> None:
    """A file the trial writes at its end: right suffix (``kind`` says what it holds), not a folder, writable.

    Raises:
        InputError: naming the path and the fix.
    """
    if path.suffix.lower() != suffix:
        raise InputError(f"{what} {path}: only {kind} are written; name the file *{suffix}")
    files.check_output_file(path, what)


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
