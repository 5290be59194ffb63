"""Fixtures of the live tests: the two shared recordings the issue names."""

from __future__ import annotations

from pathlib import Path

import pytest


@pytest.fixture
def treadmill(shared_data: Path) -> Path:
    return shared_data / "treadmill" / "treadmill_events.c3d"


@pytest.fixture
def children(shared_data: Path) -> Path:
    return shared_data / "overground" / "walkNorm_NP1001a16.c3d"
