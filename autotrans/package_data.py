"""Where the package's data lives: the named trees and the assets.

``trees/`` and ``assets/`` sit at the top of the repository and are installed as the packages
``autotrans.trees`` and ``autotrans.assets`` (see pyproject.toml), so the same lookup works in a
checkout, an editable install and a wheel.
"""

from __future__ import annotations

import importlib.resources
from pathlib import Path


def _package_dir(package: str) -> Path:
    return Path(str(importlib.resources.files(package)))


def trees_dir() -> Path:
    """The folder of named task trees (BehaviorTree.CPP v4 XML)."""
    return _package_dir("autotrans.trees")


def assets_dir() -> Path:
    """The folder of URDFs, generated meshes, world descriptions and maps."""
    return _package_dir("autotrans.assets")
