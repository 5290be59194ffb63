"""TRC import: a TRC written from a real C3D trial reads back to the same markers."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from gaitfsr.errors import InputError
from gaitfsr.mocap.io.c3d import read_trial
from gaitfsr.mocap.io.trc import read_trc


def write_trc(path: Path, time_s: np.ndarray, markers: dict[str, np.ndarray], unit: str) -> None:
    scale = {"mm": 1000.0, "m": 1.0}[unit]
    names = list(markers)
    n = time_s.size
    lines = [
        f"PathFileType\t4\t(X/Y/Z)\t{path.name}",
        "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame"
        "\tOrigNumFrames",
        f"100\t100\t{n}\t{len(names)}\t{unit}\t100\t1\t{n}",
        "Frame#\tTime\t" + "\t\t\t".join(names),
        "\t\t" + "\t".join(f"X{k + 1}\tY{k + 1}\tZ{k + 1}" for k in range(len(names))),
        "",
    ]
    for i in range(n):
        cells = [str(i + 1), f"{time_s[i]:.5f}"]
        for name in names:
            xyz = markers[name][i] * scale
            cells += ["" if not np.isfinite(v) else f"{v:.6f}" for v in xyz]
        lines.append("\t".join(cells))
    path.write_text("\n".join(lines) + "\n")


@pytest.mark.realdata
@pytest.mark.parametrize("unit", ["mm", "m"])
def test_trc_round_trip_of_a_real_trial(shared_data: Path, tmp_path: Path, unit: str) -> None:
    trial = read_trial(shared_data / "overground/PlugInC3D.c3d")  # has gaps (NaN)
    names = ["LHEE", "RHEE", "LTOE", "RTOE", "SACR", "LASI", "RASI"]
    markers = {k: trial.markers[k] for k in names}
    path = tmp_path / "trial.trc"
    write_trc(path, trial.time_s, markers, unit)
    back = read_trial(path)  # read_trial dispatches on the suffix
    assert back.rate_hz == 100.0
    np.testing.assert_allclose(back.time_s, trial.time_s, atol=1e-5)
    for k in names:
        np.testing.assert_allclose(back.markers[k], markers[k], atol=1e-6, equal_nan=True)


def test_trc_bad_header_and_unit_mix_up(tmp_path: Path, rng: np.random.Generator) -> None:
    bad = tmp_path / "bad.trc"
    bad.write_text("hello\n")
    with pytest.raises(InputError, match="not a TRC file"):
        read_trc(bad)
    # markers really in metres but labelled mm -> body 1000x too small
    t = np.arange(50) / 100.0
    markers = {f"M{k}": rng.normal(0, 0.3, (50, 3)) + np.array([0.0, 0.0, 1.0]) for k in range(6)}
    path = tmp_path / "units.trc"
    write_trc(path, t, {k: v / 1000.0 for k, v in markers.items()}, "mm")
    with pytest.raises(InputError, match="metres labelled as mm"):
        read_trc(path)


def _lines(path: Path) -> tuple[list[str], list[list[str]]]:
    lines = path.read_text().splitlines()
    return lines[:6], [line.split("\t") for line in lines[6:]]


def _rewrite(path: Path, header: list[str], rows: list[list[str]]) -> Path:
    path.write_text("\n".join(header + ["\t".join(r) for r in rows]) + "\n")
    return path


@pytest.fixture
def small_trc(tmp_path: Path, rng: np.random.Generator) -> Path:
    """A 40-frame TRC of 5 body-sized markers (mm), every cell present."""
    t = 0.5 + np.arange(40) / 100.0
    markers = {f"M{k}": rng.normal(0, 0.3, (40, 3)) + np.array([0.0, 0.0, 1.0]) for k in range(5)}
    path = tmp_path / "small.trc"
    write_trc(path, t, markers, "mm")
    return path


def test_rows_short_of_the_declared_cells_everywhere_are_an_error(small_trc: Path) -> None:
    header, rows = _lines(small_trc)
    # three cells missing after Time in every row: read as is, every marker would take its
    # neighbour's columns
    bad = _rewrite(small_trc, header, [r[:2] + r[5:] for r in rows])
    with pytest.raises(InputError, match=r"no data row has the 17 cells .* 40 of 40 rows have 14"):
        read_trc(bad)
    with pytest.raises(InputError, match=str(bad)):
        read_trc(bad)


def test_short_rows_among_full_ones_are_trailing_gaps(small_trc: Path) -> None:
    full = read_trc(small_trc)
    header, rows = _lines(small_trc)
    rows[3] = rows[3][:-3]  # a writer dropped the last marker's empty cells
    rows[7] = rows[7][:-6]
    back = read_trc(_rewrite(small_trc, header, rows))
    assert np.isnan(back.markers["M4"][[3, 7]]).all() and np.isnan(back.markers["M3"][7]).all()
    assert np.isfinite(back.markers["M3"][3]).all()
    mask = np.ones(40, bool)
    mask[[3, 7]] = False
    np.testing.assert_array_equal(back.markers["M4"][mask], full.markers["M4"][mask])


def test_a_short_row_must_end_on_a_whole_marker(small_trc: Path) -> None:
    header, rows = _lines(small_trc)
    rows[5] = rows[5][:-1]
    with pytest.raises(InputError, match=r"line 12 has 16 cells and ends inside marker 'M4'"):
        read_trc(_rewrite(small_trc, header, rows))


def test_a_row_longer_than_declared_is_an_error_naming_it(small_trc: Path) -> None:
    header, rows = _lines(small_trc)
    rows[9] = [*rows[9], "", ""]  # trailing empty cells are harmless
    read_trc(_rewrite(small_trc, header, rows))
    rows[9] = [*rows[9][:2], "0", *rows[9][2:]]  # an extra column in one row
    with pytest.raises(InputError, match=r"line 16 has 18 cells, more than the 17"):
        read_trc(_rewrite(small_trc, header, rows))
    every = [[*r[:2], "0", *r[2:]] for r in _lines(small_trc)[1]]  # and in every row
    with pytest.raises(InputError, match=r"line 7 has 18 cells"):
        read_trc(_rewrite(small_trc, header, every))


@pytest.mark.parametrize("cell", ["inf", "-inf", "Infinity", "1e999"])
def test_infinite_cells_are_errors_naming_the_row(small_trc: Path, cell: str) -> None:
    header, rows = _lines(small_trc)
    rows[2][6] = cell
    with pytest.raises(InputError, match=rf"line 9 column 7 is '{cell}', not a finite number"):
        read_trc(_rewrite(small_trc, header, rows))


def test_nan_cells_are_gaps_and_a_partial_sample_is_a_gap(small_trc: Path) -> None:
    header, rows = _lines(small_trc)
    rows[2][2] = "NaN"  # M0's X
    rows[4][6] = ""  # M1's Y
    back = read_trc(_rewrite(small_trc, header, rows))
    assert np.isnan(back.markers["M0"][2]).all() and np.isnan(back.markers["M1"][4]).all()


@pytest.mark.parametrize(("time", "why"), [("0.52", "not after"), ("0.5", "not after")])
def test_time_must_increase(small_trc: Path, time: str, why: str) -> None:
    header, rows = _lines(small_trc)
    rows[4][1] = time  # row 5 at 0.54 s: back to 0.52 s (equal) / 0.5 s (before)
    with pytest.raises(InputError, match=rf"line 11: Time {time} s is {why} the previous"):
        read_trc(_rewrite(small_trc, header, rows))


def test_empty_time_and_marker_count_mismatch(small_trc: Path) -> None:
    header, rows = _lines(small_trc)
    rows[6][1] = ""
    with pytest.raises(InputError, match=r"line 13 has no Time"):
        read_trc(_rewrite(small_trc, header, rows))
    header, rows = _lines(small_trc)
    header[3] += "\tEXTRA"  # six names for NumMarkers = 5
    with pytest.raises(InputError, match=r"says 5 markers but line 4 names 6"):
        read_trc(_rewrite(small_trc, header, rows))


def test_num_frames_disagreeing_with_the_rows_is_a_warning(small_trc: Path) -> None:
    from gaitfsr.errors import InputWarning

    header, rows = _lines(small_trc)
    path = _rewrite(small_trc, header, rows[:30])  # a truncated copy: NumFrames says 40
    with pytest.warns(InputWarning, match=r"NumFrames is 40 but the file has 30 data rows"):
        trial = read_trc(path)
    assert trial.n_frames == 30 and len(trial.notes) == 1


def test_a_folder_is_named_as_one(tmp_path: Path) -> None:
    with pytest.raises(InputError, match=r"is a folder, not a trial file"):
        read_trc(tmp_path)
