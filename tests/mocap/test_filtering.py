"""Gap filling and zero-lag low-pass against analytic signals and the gappy real file."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gaitfsr.errors import InputError
from gaitfsr.mocap.filtering import MAX_GAP_S, clean_markers, fill_gaps, lowpass, runs, smooth
from gaitfsr.mocap.io.c3d import read_trial

RATE = 100.0
T = np.arange(1000) / RATE


def _steady_gain(f_hz: float, cutoff_hz: float = 6.0) -> tuple[float, float]:
    x = np.sin(2 * np.pi * f_hz * T)
    y = lowpass(x, RATE, cutoff_hz)
    mid = slice(300, 700)  # away from the edges
    gain = np.sqrt(np.mean(y[mid] ** 2) / np.mean(x[mid] ** 2))
    lag = np.angle(np.sum(y[mid] * np.exp(-2j * np.pi * f_hz * T[mid]))) - np.angle(
        np.sum(x[mid] * np.exp(-2j * np.pi * f_hz * T[mid]))
    )
    return float(gain), float(lag)


def test_butterworth_filtfilt_response_is_analytic() -> None:
    # filtfilt squares |H|: Butterworth |H(fc)| = 1/sqrt(2) -> 0.5 at the cutoff
    gain, lag = _steady_gain(6.0)
    assert gain == pytest.approx(0.5, abs=0.01)
    assert abs(lag) < 1e-3  # zero phase
    gain1, lag1 = _steady_gain(1.0)
    # 2nd-order Butterworth: |H|^2 = 1 / (1 + (f/fc)^4) per pass; squared by filtfilt
    assert gain1 == pytest.approx(1.0 / (1.0 + (1.0 / 6.0) ** 4), abs=0.005)
    assert abs(lag1) < 1e-3
    gain20, _ = _steady_gain(20.0)
    assert gain20 < 0.01


@settings(max_examples=30, deadline=None)
@given(
    start=st.integers(min_value=5, max_value=900),
    length=st.integers(min_value=1, max_value=int(MAX_GAP_S * RATE) - 1),
)
def test_short_gaps_filled_close_to_the_truth(start: int, length: int) -> None:
    # walking-like: 0.5 m at the 1 Hz stride rate, 0.1 m at 2 Hz, 1.2 m/s progression
    truth = np.column_stack(
        [0.5 * np.sin(2 * np.pi * 1.0 * T), 0.1 * np.cos(2 * np.pi * 2.0 * T), 1.2 * T]
    )
    x = truth.copy()
    x[start : start + length] = np.nan
    filled, invalid = fill_gaps(x, T, "M")
    assert invalid == []
    assert np.abs(filled - truth).max() < 1e-3  # below 1 mm


def test_long_and_edge_gaps_reported_not_fabricated() -> None:
    x = np.sin(T)
    x[:3] = np.nan
    x[100:130] = np.nan  # 0.31 s between valid neighbours
    x[500:505] = np.nan  # 0.06 s: filled
    filled, invalid = fill_gaps(x, T, "LHEE")
    assert [iv.reason.split(" (")[0] for iv in invalid] == [
        "gap at the trial's edge",
        "gap of 0.310 s > 0.1 s",
    ]
    assert invalid[1].start_s == pytest.approx(1.00) and invalid[1].stop_s == pytest.approx(1.29)
    assert np.isnan(filled[:3]).all() and np.isnan(filled[100:130]).all()
    assert np.isfinite(filled[500:505]).all()
    all_nan, bad = fill_gaps(np.full(10, np.nan), T[:10], "X")
    assert np.isnan(all_nan).all() and bad[0].reason == "missing in every frame"


def test_runs_and_bad_cutoff() -> None:
    assert runs(np.array([0, 1, 1, 0, 1], bool)) == [(1, 3), (4, 5)]
    with pytest.raises(InputError, match="cutoff_hz"):
        lowpass(np.zeros(100), 100.0, 60.0)


@pytest.mark.realdata
def test_gappy_real_file_reports_its_long_gaps(shared_data: Path) -> None:
    trial = read_trial(shared_data / "overground/PlugInC3D.c3d")
    clean, invalid = clean_markers({"LHEE": trial.markers["LHEE"]}, trial.time_s, trial.rate_hz)
    covered = sum(iv.stop_s - iv.start_s + 1 / trial.rate_hz for iv in invalid)
    missing = np.isnan(trial.markers["LHEE"][:, 0]).mean() * trial.n_frames / trial.rate_hz
    assert invalid and all(iv.name == "LHEE" for iv in invalid)
    assert covered == pytest.approx(missing, abs=0.2)  # almost all of the 41 % is long gaps
    assert np.isnan(clean["LHEE"][:, 0]).sum() <= np.isnan(trial.markers["LHEE"][:, 0]).sum()


def test_smooth_fills_short_gaps_and_flags_long_ones() -> None:
    """The detectors' signal: short gaps filled, long ones joined and flagged."""
    t = np.arange(0.0, 1.0, 0.01)
    xyz = np.column_stack([t, 2 * t, np.ones_like(t)])
    xyz[10:13] = np.nan  # 0.04 s span between neighbours: bridged
    xyz[50:80] = np.nan  # 0.31 s: too long
    filled, _ = fill_gaps(xyz, t, "M", max_gap_s=0.1)  # the fill step, before the filter
    np.testing.assert_allclose(filled[10:13, 0], t[10:13])
    _, long_gap = smooth(t, xyz, 100.0, max_gap_s=0.1)
    assert not long_gap[10:13].any() and long_gap[50:80].all()
    with pytest.raises(InputError, match="NaN in every frame"):
        smooth(t, np.full_like(xyz, np.nan), 100.0, max_gap_s=0.1)
