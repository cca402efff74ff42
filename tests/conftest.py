"""Shared fixtures: a clean py_trees blackboard around every test, and where ../shared lies."""

from __future__ import annotations

from pathlib import Path

import pytest

from autotrans.testing import clear_blackboard

REPO = Path(__file__).resolve().parents[1]
SHARED = REPO.parent / "shared"


@pytest.fixture(autouse=True)
def _clean_blackboard():
    clear_blackboard()
    yield
    clear_blackboard()


@pytest.fixture
def shared_data() -> Path:
    """../shared/data beside the checkout; the test is skipped when it is absent."""
    data = SHARED / "data"
    if not data.is_dir():
        pytest.skip(f"{data} not present: these tests read the project's shared real data")
    return data
