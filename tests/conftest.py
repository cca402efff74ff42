"""Shared fixtures: a clean py_trees blackboard around every test, and where ../shared lies."""

from __future__ import annotations

import signal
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


@pytest.fixture
def interruptible_children():
    """Children started in the test get Ctrl-C's default disposition.

    A shell starts a background job (``pytest ... &``) with SIGINT ignored, and children inherit an ignored
    signal through exec: tests that send a child SIGINT would then see it run on. Python's own handler is
    set for the test's duration, so the children start as from a terminal.
    """
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, previous)
