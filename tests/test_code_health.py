"""Code health, checked from the suite: the package type-checks with mypy, and ruff finds nothing to fix or reformat.

Each check runs the tool the way a developer would from the repository root, with the settings in
pyproject.toml, and shows the tool's own report when it fails.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]


def _tool(name: str) -> str:
    path = shutil.which(name) or str(Path(sys.executable).parent / name)
    if not Path(path).exists():
        pytest.fail(f"{name} is missing: install the test extras (pip install -e '.[test]')")
    return path


def _run(*command: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(command, cwd=REPO, capture_output=True, text=True, check=False, timeout=240)


def test_mypy_finds_no_error_in_the_package():
    done = _run(_tool("mypy"), "--no-incremental")
    assert done.returncode == 0, done.stdout + done.stderr


def test_ruff_lint_is_clean():
    done = _run(_tool("ruff"), "check", ".")
    assert done.returncode == 0, done.stdout + done.stderr


def test_ruff_format_changes_nothing():
    done = _run(_tool("ruff"), "format", "--check", ".")
    assert done.returncode == 0, done.stdout + done.stderr
