"""Bounded fuzzing of the TRC reader: an edited file gives an InputError naming it, or a
Trial whose untouched rows are the original's (never markers read from shifted columns),
with finite, increasing times and no infinite coordinates."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from gaitfsr.errors import InputError, InputWarning
from gaitfsr.mocap.io.trc import read_trc

N_MARKERS = 5
N_ROWS = 30
HEADER_LINES = 6  # five header lines and the blank line some writers put after them
CELLS = ["", " ", "nan", "NaN", "inf", "-inf", "1e999", "abc", "0", "-1500.5", "1,5"]


def original_lines() -> list[list[str]]:
    """A small TRC as cells per line: 5 body-sized markers (mm) at 100 Hz from 0.5 s."""
    names = [f"M{k}" for k in range(N_MARKERS)]
    lines = [
        ["PathFileType", "4", "(X/Y/Z)", "fuzz.trc"],
        ["DataRate", "CameraRate", "NumFrames", "NumMarkers", "Units"],
        ["100", "100", str(N_ROWS), str(N_MARKERS), "mm"],
        ["Frame#", "Time", *[c for n in names for c in (n, "", "")]],
        ["", "", *[f"{a}{k + 1}" for k in range(N_MARKERS) for a in "XYZ"]],
        [""],
    ]
    for i in range(N_ROWS):
        row = [str(i + 1), f"{0.5 + i / 100:.2f}"]
        for m in range(N_MARKERS):
            xyz = (150.0 * m + 10 * np.sin(i), 200.0 + 40 * m, 900.0 + 30 * np.cos(i + m))
            row += [f"{v:.3f}" for v in xyz]
        lines.append(row)
    return lines


def expected_markers() -> dict[str, np.ndarray]:
    lines = original_lines()[HEADER_LINES:]
    data = np.array([[float(c) for c in row] for row in lines])
    return {f"M{m}": data[:, 2 + 3 * m : 5 + 3 * m] / 1000.0 for m in range(N_MARKERS)}


#: (kind, row or header key, column or count, text): one edit of the file
Op = tuple[str, int, int, str]
ROW = st.integers(min_value=0, max_value=N_ROWS - 1)
COL = st.integers(min_value=0, max_value=2 + 3 * N_MARKERS)
TEXT = st.sampled_from(CELLS)
OPS = st.one_of(
    st.tuples(st.just("drop"), ROW, st.integers(1, 4), st.just("")),
    st.tuples(st.sampled_from(["insert", "set"]), ROW, COL, TEXT),
    st.tuples(st.just("truncate"), ROW, st.integers(1, 7), st.just("")),
    st.tuples(st.sampled_from(["swap", "duplicate", "delete", "blank"]), ROW, st.just(0), TEXT),
    st.tuples(
        st.just("header"),
        st.integers(0, 4),  # DataRate, CameraRate, NumFrames, NumMarkers, Units
        st.just(0),
        st.sampled_from(["", "0", "-3", "4", "6", "120", "m", "furlong", "nan", "1e9"]),
    ),
)


def _apply(ops: list[Op]) -> tuple[list[list[str]], set[int], bool]:
    """(lines, indices of the original data rows touched, whether the header's meaning of
    the data changed: rate, marker count or unit)."""
    lines = original_lines()
    header = lines[:HEADER_LINES]
    rows: list[tuple[int | None, list[str]]] = list(enumerate(lines[HEADER_LINES:]))
    touched: set[int] = set()
    meaning_changed = False
    for kind, a, b, text in ops:
        if kind == "header":
            header[2][a] = text
            meaning_changed |= a != 2  # NumFrames is informative only
            continue
        if not rows:
            break
        k = min(a, len(rows) - 1)
        index, cells = rows[k]
        touched |= {index} if index is not None else set()
        if kind == "drop":  # b cells from a column drawn from the row itself
            col = (a * 7) % max(len(cells), 1)
            rows[k] = (index, cells[:col] + cells[col + b :])
        elif kind == "insert":
            rows[k] = (index, [*cells[:b], text, *cells[b:]])
        elif kind == "set":
            col = min(b, len(cells) - 1)
            rows[k] = (index, [*cells[:col], text, *cells[col + 1 :]])
        elif kind == "truncate":
            rows[k] = (index, cells[: max(len(cells) - b, 0)])
        elif kind == "swap" and k + 1 < len(rows):
            rows[k], rows[k + 1] = rows[k + 1], rows[k]
            other = rows[k][0]
            touched |= {other} if other is not None else set()
        elif kind == "duplicate":
            rows.insert(k, (None, list(cells)))
        elif kind == "delete":
            del rows[k]
        elif kind == "blank":
            rows.insert(k, (None, [""]))
    return header + [cells for _, cells in rows], touched, meaning_changed


FUZZ_SETTINGS = settings(
    max_examples=200,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
    database=None,
)


@FUZZ_SETTINGS
@given(ops=st.lists(OPS, min_size=1, max_size=4))
def test_an_edited_trc_is_the_original_where_untouched_or_an_input_error(
    tmp_path: Path, ops: list[Op]
) -> None:
    lines, touched, meaning_changed = _apply(ops)
    path = tmp_path / "fuzz.trc"
    path.write_text("\n".join("\t".join(cells) for cells in lines) + "\n")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", InputWarning)  # NumFrames against the rows
            trial = read_trc(path)
    except InputError as exc:
        assert str(path) in str(exc)  # every message names the file
        event("InputError")
        return
    event("a trial")
    assert np.isfinite(trial.time_s).all() and (np.diff(trial.time_s) > 0).all()
    for xyz in trial.markers.values():
        assert not np.isinf(xyz).any()
        assert (np.isnan(xyz).all(axis=1) | np.isfinite(xyz).all(axis=1)).all()
    if meaning_changed:
        return
    want = expected_markers()
    times = np.round(0.5 + np.arange(N_ROWS) / 100, 2)
    for i, t in enumerate(trial.time_s):
        matches = np.flatnonzero(np.isclose(times, t, atol=1e-9))
        if matches.size and int(matches[0]) not in touched:
            for name, xyz in trial.markers.items():
                np.testing.assert_allclose(xyz[i], want[name][matches[0]], rtol=0, atol=1e-12)


@FUZZ_SETTINGS
@given(
    col=st.integers(min_value=2, max_value=1 + 3 * N_MARKERS),
    n=st.integers(min_value=1, max_value=4),
    insert=st.booleans(),
)
def test_a_column_missing_or_added_in_every_row_is_an_input_error(
    tmp_path: Path, col: int, n: int, insert: bool
) -> None:
    """The issue's reproduction, at every place and width: the markers would otherwise
    be read from their neighbours' columns."""
    lines = original_lines()
    for cells in lines[HEADER_LINES:]:
        cells[col:col] = ["1.0"] * n if insert else []
        if not insert:
            del cells[col : col + n]
    path = tmp_path / "shifted.trc"
    path.write_text("\n".join("\t".join(cells) for cells in lines) + "\n")
    with pytest.raises(InputError, match=r"(no data row has the 17 cells|line 7 has \d+ cells)"):
        read_trc(path)
