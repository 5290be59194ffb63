"""TRC (OpenSim / Motion Analysis track-row-column) import: ``read_trc(path) -> Trial``.

Layout (tab separated)::

    PathFileType  4  (X/Y/Z)  name.trc
    DataRate  CameraRate  NumFrames  NumMarkers  Units  OrigDataRate  OrigDataStartFrame  ...
    100       100         1206       26          mm     100           1                   ...
    Frame#  Time  LASI  <tab> <tab>  RASI ...
                  X1    Y1    Z1     X2 ...
    1       0.44  ...

Units (``mm``, ``cm``, ``m``) are honoured. The time column is the file's own clock. TRC
files carry no events, plates or subject data: pass ``subject=`` when height and mass are
needed.

Every data row is checked against the header, which declares 2 + 3 x NumMarkers cells
(Frame#, Time, X/Y/Z per marker):

- a file in which no row has the declared count is an :class:`InputError` (a column is
  missing or NumMarkers is wrong: reading it would give markers their neighbours' columns);
- a shorter row is read as missing samples (NaN) for its last markers, because some
  writers drop the trailing empty cells of markers that are missing; it must end on a
  marker's Z cell;
- a longer row is an :class:`InputError` naming the row (its extra cells cannot be placed;
  trailing empty cells are ignored);
- empty and ``NaN`` cells are missing samples; a marker sample with any coordinate missing
  is missing as a whole; ``inf``, text, an empty Time and a Time not after the previous
  row's are :class:`InputError` naming the row;
- a NumFrames different from the number of data rows is an
  :class:`~gaitfsr.errors.InputWarning` (the rows are read).
"""

from __future__ import annotations

import math
import os
import warnings
from collections import Counter
from pathlib import Path

import numpy as np

from gaitfsr.errors import InputError, InputWarning
from gaitfsr.mocap.io.trial import UNIT_TO_M, Subject, Trial, check_marker_scale, check_trial_file

#: The first data row is line 6: five header lines (a blank one may follow them).
_FIRST_DATA_LINE = 6


def _cells(line: str) -> list[str]:
    return [c.strip() for c in line.rstrip("\r\n").split("\t")]


def read_trc(
    path: str | os.PathLike[str],
    *,
    subject: Subject | None = None,
    check_units: bool = True,
) -> Trial:
    """Read a TRC file into a :class:`Trial` (metres, the file's time column).

    Raises :class:`InputError` naming the file (and the row, where one is at fault) for
    the rules in the module docstring.
    """
    p = str(path)
    check_trial_file(p)
    try:
        text = Path(p).read_text(encoding="utf-8", errors="replace")
    except OSError as exc:
        raise InputError(f"{p}: cannot read the file ({exc.strerror}); check the path") from exc
    lines = text.splitlines()
    if len(lines) < _FIRST_DATA_LINE or not lines[0].startswith("PathFileType"):
        raise InputError(
            f"{p}: not a TRC file (the first line must start with 'PathFileType' and the "
            "header needs 5 lines); export the trial as TRC or C3D"
        )
    header = dict(zip(_cells(lines[1]), _cells(lines[2]), strict=False))
    try:
        rate = float(header["DataRate"])
        n_markers = int(header["NumMarkers"])
        unit = header.get("Units", "mm").strip().lower()
    except (KeyError, ValueError) as exc:
        raise InputError(
            f"{p}: TRC header line 3 must give DataRate, NumMarkers and Units ({exc}); "
            "fix the header"
        ) from exc
    if not (np.isfinite(rate) and rate > 0):
        raise InputError(f"{p}: TRC DataRate = {rate!r}; must be a rate > 0 Hz")
    if unit not in UNIT_TO_M:
        raise InputError(f"{p}: TRC Units = {unit!r}; supported {sorted(UNIT_TO_M)}")
    if n_markers < 1:
        raise InputError(f"{p}: TRC NumMarkers = {n_markers}; a trial needs >= 1 marker")
    labels = [c for c in _cells(lines[3])[2:] if c]
    if len(labels) != n_markers:
        raise InputError(
            f"{p}: TRC header says {n_markers} markers but line 4 names {len(labels)}; "
            "fix NumMarkers or the marker name row"
        )
    declared = 2 + 3 * n_markers
    rows = _data_rows(p, lines, declared, n_markers)
    data = _parse_rows(p, rows, declared, labels)
    time_s = data[:, 1]
    back = np.flatnonzero(np.diff(time_s) <= 0.0)
    if back.size:
        i = int(back[0]) + 1
        raise InputError(
            f"{p}: line {rows[i][0]}: Time {time_s[i]:.6g} s is not after the previous row's "
            f"{time_s[i - 1]:.6g} s; the rows must be in increasing time: fix or sort the file"
        )
    notes = _frame_count_notes(p, header.get("NumFrames", ""), len(rows))
    for note in notes:
        warnings.warn(note, InputWarning, stacklevel=2)
    scale = UNIT_TO_M[unit]
    markers: dict[str, np.ndarray] = {}
    for m, label in enumerate(labels):
        xyz = data[:, 2 + 3 * m : 5 + 3 * m] * scale
        xyz[~np.isfinite(xyz).all(axis=1)] = np.nan  # a sample is a point, not a coordinate
        if label not in markers:
            markers[label] = np.ascontiguousarray(xyz)
    if check_units:
        check_marker_scale(p, markers)
    return Trial(
        path=p,
        time_s=np.ascontiguousarray(time_s, dtype=float),
        markers=markers,
        rate_hz=rate,
        subject=subject if subject is not None else Subject(),
        notes=notes,
    )


def _data_rows(
    p: str, lines: list[str], declared: int, n_markers: int
) -> list[tuple[int, list[str]]]:
    """(line number, cells) of every non-blank data row, checked against ``declared``."""
    rows = []
    for k, line in enumerate(lines[_FIRST_DATA_LINE - 1 :], start=_FIRST_DATA_LINE):
        if not line.strip():
            continue
        cells = _cells(line)
        while len(cells) > declared and not cells[-1]:  # trailing tabs, as some writers add
            cells.pop()
        if len(cells) > declared:
            raise InputError(
                f"{p}: line {k} has {len(cells)} cells, more than the {declared} its header "
                f"declares (Frame#, Time and 3 x NumMarkers = {n_markers}); the extra cells "
                "cannot be placed: fix the row or NumMarkers"
            )
        rows.append((k, cells))
    if len(rows) < 2:
        raise InputError(f"{p}: the TRC file has {len(rows)} data rows; need >= 2")
    if not any(len(cells) == declared for _, cells in rows):
        common, n_common = Counter(len(cells) for _, cells in rows).most_common(1)[0]
        raise InputError(
            f"{p}: no data row has the {declared} cells its header declares (Frame#, Time "
            f"and 3 x NumMarkers = {n_markers}); {n_common} of {len(rows)} rows have "
            f"{common}: a column is missing or NumMarkers is wrong; fix the file"
        )
    return rows


def _parse_rows(
    p: str, rows: list[tuple[int, list[str]]], declared: int, labels: list[str]
) -> np.ndarray:
    """(n_rows, declared) floats; NaN for empty, ``NaN`` and dropped trailing cells."""
    data = np.full((len(rows), declared), np.nan)
    for i, (k, cells) in enumerate(rows):
        if len(cells) < 2:
            raise InputError(f"{p}: line {k} has no Time (column 2); fix the file")
        if (len(cells) - 2) % 3:
            inside = labels[(len(cells) - 2) // 3]
            raise InputError(
                f"{p}: line {k} has {len(cells)} cells and ends inside marker {inside!r}'s "
                f"coordinates (of the {declared} declared, a row may drop only whole "
                "trailing markers); fix the row"
            )
        for j, cell in enumerate(cells):
            if not cell:
                continue
            try:
                value = float(cell)
            except ValueError:
                raise InputError(
                    f"{p}: line {k} column {j + 1} is {cell!r}, not a number; fix the file"
                ) from None
            if math.isinf(value):
                raise InputError(
                    f"{p}: line {k} column {j + 1} is {cell!r}, not a finite number (a "
                    "missing sample is an empty cell); fix the file"
                )
            data[i, j] = value
        if not math.isfinite(data[i, 1]):
            raise InputError(f"{p}: line {k} has no Time (column 2); fix the file")
    return data


def _frame_count_notes(p: str, declared: str, n_rows: int) -> tuple[str, ...]:
    try:
        n_frames = int(declared)
    except ValueError:
        return ()  # NumFrames is informative only; the rows are the data
    if n_frames == n_rows:
        return ()
    return (
        f"{p}: the TRC header's NumFrames is {n_frames} but the file has {n_rows} data rows; "
        "the rows were read (a truncated or edited file? check it)",
    )
