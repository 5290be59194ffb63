"""Bounded fuzzing of the C3D reader: corrupted bytes of a real file give a Trial or an
InputError, never another exception and never a crash of this process; a header and
parameters that disagree give the original trial (or one whose differences are noted)
or an InputError, never silently other data."""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, event, example, given, settings
from hypothesis import strategies as st

from gaitfsr.errors import InputError, InputWarning
from gaitfsr.mocap.io.c3d import Backend, Isolation, check_c3d_structure, read_trial
from gaitfsr.mocap.io.trial import Trial

pytestmark = pytest.mark.realdata

SOURCE = "overground/PlugInC3D.c3d"  # the smallest file (DEC processor type)
#: header + parameter section (+ the start of the data) is where structure lives
HOT_BYTES = 512 * 12


@st.composite
def mutations(draw: st.DrawFn) -> list[tuple[str, int, int]]:
    ops = []
    for _ in range(draw(st.integers(min_value=1, max_value=4))):
        op = draw(st.sampled_from(["flip", "set", "truncate", "insert", "delete"]))
        hot = draw(st.booleans()) or op == "truncate"
        pos = draw(st.integers(min_value=0, max_value=HOT_BYTES if hot else 600_000))
        val = draw(st.integers(min_value=0, max_value=255))
        ops.append((op, pos, val))
    return ops


def _apply(data: bytes, ops: list[tuple[str, int, int]]) -> bytes:
    buf = bytearray(data)
    for op, pos, val in ops:
        pos = min(pos, max(len(buf) - 1, 0))
        if op == "flip" and buf:
            buf[pos] ^= 1 << (val % 8)
        elif op == "set" and buf:
            buf[pos] = val
        elif op == "truncate":
            del buf[pos:]
        elif op == "insert":
            buf[pos:pos] = bytes([val]) * (1 + val % 7)
        elif op == "delete":
            del buf[pos : pos + 1 + val % 7]
    return bytes(buf)


@pytest.fixture(scope="module")
def original(shared_data: Path) -> bytes:
    return (shared_data / SOURCE).read_bytes()


@pytest.mark.filterwarnings("ignore::gaitfsr.errors.InputWarning")  # noted, not errors
@settings(
    max_examples=120,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
    database=None,
)
@given(ops=mutations())
@example(ops=[("set", 1160, 1)])  # POINT:UNITS's type byte: the units read as numbers
def test_corrupted_c3d_is_a_trial_or_an_input_error(
    original: bytes, tmp_path: Path, ops: list[tuple[str, int, int]]
) -> None:
    path = tmp_path / "fuzz.c3d"
    path.write_bytes(_apply(original, ops))
    try:
        trial = read_trial(path)
    except InputError as exc:
        assert str(path) in str(exc)  # every message names the file
    else:
        assert trial.n_frames >= 2


@pytest.mark.filterwarnings("ignore::gaitfsr.errors.InputWarning")  # noted, not errors
@settings(
    max_examples=50,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
    database=None,
)
@given(ops=mutations())
def test_corrupted_c3d_through_ezc3d_in_a_child(
    original: bytes, tmp_path: Path, ops: list[tuple[str, int, int]]
) -> None:
    path = tmp_path / "fuzz.c3d"
    path.write_bytes(_apply(original, ops))
    try:
        read_trial(path, backend=Backend.EZC3D, isolation=Isolation.CHILD)
    except InputError as exc:
        assert str(path) in str(exc)


def test_truncations_at_every_section_boundary(original: bytes, tmp_path: Path) -> None:
    layout = check_c3d_structure_bytes(original, tmp_path)
    for cut in (0, 1, 100, 511, 512, 513, 1024, 512 * layout - 1, len(original) - 1):
        path = tmp_path / f"cut{cut}.c3d"
        path.write_bytes(original[:cut])
        with pytest.raises(InputError, match=r"cut\d+\.c3d"):
            read_trial(path)


def check_c3d_structure_bytes(data: bytes, tmp_path: Path) -> int:
    path = tmp_path / "whole.c3d"
    path.write_bytes(data)
    return check_c3d_structure(path).data_start_block


# --------------------------------------------------------------------------- disagreements

#: Frame numbers worth trying on a 281-frame file, and any other 16-bit word.
FRAME_WORDS = st.one_of(
    st.sampled_from([0, 1, 2, 100, 280, 281, 282, 1000, 60000, 65535]),
    st.integers(min_value=0, max_value=65535),
)
RATES = st.sampled_from([60.0, 30.0, 59.0, 120.0, 0.0, -60.0, math.nan, math.inf, 1e7])


@st.composite
def disagreements(draw: st.DrawFn) -> tuple[bool, dict[str, float]]:
    """(no_trial, fields): 1-3 of the frame-range witnesses changed (1 without the TRIAL
    group, where two changes can shift the header's range consistently and nothing is left
    to tell), and at most one rate."""
    no_trial = draw(st.booleans())
    names = ["first", "last", "frames"] + ([] if no_trial else ["trial_start", "trial_end"])
    chosen = draw(
        st.lists(st.sampled_from(names), min_size=1, max_size=1 if no_trial else 3, unique=True)
    )
    fields: dict[str, float] = {name: draw(FRAME_WORDS) for name in chosen}
    if draw(st.booleans()):
        fields[draw(st.sampled_from(["header_rate", "point_rate"]))] = draw(RATES)
    return no_trial, fields


@pytest.fixture(scope="module")
def original_trial(shared_data: Path) -> Trial:
    return read_trial(shared_data / SOURCE)


@settings(
    max_examples=150,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
    database=None,
)
@given(case=disagreements())
def test_header_and_parameters_that_disagree(
    original_trial: Trial,
    edit_c3d: Callable[..., Path],
    case: tuple[bool, dict[str, float]],
) -> None:
    no_trial, fields = case
    path = edit_c3d(SOURCE, no_trial=no_trial, **fields)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", InputWarning)
        try:
            trial = read_trial(path)
        except InputError as exc:
            assert str(path) in str(exc)
            event("InputError")
            return
    event("a trial with notes" if trial.notes else "the original trial")
    assert [str(w.message) for w in caught if w.category is InputWarning] == list(trial.notes)
    assert all(str(path) in note for note in trial.notes)
    n = trial.n_frames
    assert trial.rate_hz == original_trial.rate_hz and 2 <= n <= original_trial.n_frames
    for name, xyz in trial.markers.items():  # the data are the file's, from its first frame
        np.testing.assert_array_equal(xyz, original_trial.markers[name][:n])
    if not trial.notes:  # nothing said: then nothing may differ
        assert n == original_trial.n_frames
        np.testing.assert_array_equal(trial.time_s, original_trial.time_s)
        assert trial.events == original_trial.events
