"""Shared fixtures: seeded randomness and the path to the shared real recordings."""

from __future__ import annotations

import os
import signal
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from hypothesis import settings

#: Property-based tests draw the same examples on every run (``derandomize``), so that a
#: run's verdict does not depend on a new random draw; ``GAITFSR_HYPOTHESIS=explore``
#: draws new ones, to look for defects the fixed draw does not reach.
settings.register_profile("repeatable", derandomize=True)
settings.register_profile("explore", derandomize=False)
settings.load_profile(os.environ.get("GAITFSR_HYPOTHESIS", "repeatable"))

REPO_ROOT = Path(__file__).resolve().parents[1]
SHARED_DATA = REPO_ROOT.parent / "shared" / "data"


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20261214)


@pytest.fixture(scope="session")
def shared_data() -> Path:
    """``../shared/data``: real recordings, read in place (never copied into the repo)."""
    if not SHARED_DATA.is_dir():
        pytest.skip(f"shared data not found at {SHARED_DATA}")
    return SHARED_DATA


@pytest.fixture
def python_sigint() -> Iterator[None]:
    """Python's own SIGINT handler for one test, as in a process started from a terminal
    (a test runner started in the background may run with SIGINT ignored)."""
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, previous)
