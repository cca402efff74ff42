"""The install: every package is listed, and a wheel carries the trees and assets."""

from __future__ import annotations

import subprocess
import sys
import tomllib
import zipfile
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]


def test_every_subpackage_is_listed_in_pyproject():
    listed = set(tomllib.loads((REPO / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"])
    found = {".".join(init.parent.relative_to(REPO).parts) for init in (REPO / "autotrans").rglob("__init__.py")}
    assert found <= listed, f"add to [tool.setuptools] packages in pyproject.toml: {sorted(found - listed)}"
    assert {"autotrans.trees", "autotrans.assets"} <= listed


@pytest.mark.slow
def test_wheel_carries_trees_and_assets(tmp_path):
    done = subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(tmp_path), str(REPO)],
        capture_output=True,
        text=True,
        check=False,
    )
    assert done.returncode == 0, done.stderr
    wheel = next(tmp_path.glob("autotrans-*.whl"))
    names = set(zipfile.ZipFile(wheel).namelist())
    for tree in (REPO / "trees").glob("*.xml"):
        assert f"autotrans/trees/{tree.name}" in names
    for asset in (REPO / "assets").rglob("*"):
        if asset.is_file() and "__pycache__" not in asset.parts:
            assert f"autotrans/assets/{asset.relative_to(REPO / 'assets').as_posix()}" in names
