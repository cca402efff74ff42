"""docs/trees.md is the one place that documents every built-in node: it must name them all."""

from __future__ import annotations

from pathlib import Path

from autotrans.engine.loader import UNSUPPORTED
from autotrans.engine.registry import default_registry

DOC = Path(__file__).resolve().parents[2] / "docs" / "trees.md"


def test_every_builtin_node_is_documented():
    text = DOC.read_text()
    for spec in default_registry():
        if spec.builtin:
            assert f"`{spec.node_id}" in text, f"docs/trees.md does not describe {spec.node_id}"


def test_every_refused_bt_cpp_node_is_listed():
    text = DOC.read_text()
    for node_id in UNSUPPORTED:
        if not node_id.startswith(("Switch", "Loop")):
            assert f"`{node_id}`" in text, node_id
