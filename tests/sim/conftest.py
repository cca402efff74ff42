"""Fixtures for the simulator tests."""

from __future__ import annotations

import pytest

from autotrans.config import Config


@pytest.fixture
def config() -> Config:
    return Config()
