"""DESIGN.md's layering, machine-checked: import-linter's contracts in pyproject.toml must hold."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]


def test_import_contracts_are_kept():
    lint = shutil.which("lint-imports") or str(Path(sys.executable).parent / "lint-imports")
    if not Path(lint).exists():
        pytest.fail("lint-imports is missing: install the test extras (pip install -e '.[test]')")
    done = subprocess.run([lint, "--no-cache"], cwd=REPO, capture_output=True, text=True, check=False)
    assert done.returncode == 0, done.stdout + done.stderr
    assert "0 broken" in done.stdout


def test_engine_builds_nodes_only_through_the_registry():
    # The loader may know the node base classes, never a concrete behaviour module.
    for module in ("loader", "runner", "render", "catalog", "groot"):
        source = (REPO / "autotrans" / "engine" / f"{module}.py").read_text()
        imports = [
            line
            for line in source.splitlines()
            if line.startswith(("from autotrans.behaviours", "import autotrans.behaviours"))
        ]
        for line in imports:
            assert line.startswith(("from autotrans.behaviours.base ", "from autotrans.behaviours.ports ")), line
