"""Marker gaps and zero-lag low-pass filtering (docs/mocap.md lists the choices).

- **Gaps**: a run of missing samples (NaN) no longer than :data:`MAX_GAP_S` is filled by
  a cubic spline through up to :data:`SPLINE_NEIGHBOURS` valid samples on each side.
  Longer gaps, and gaps touching the start or end of the trial (nothing to interpolate
  towards), stay NaN and are reported as :class:`InvalidInterval` with the
  reason: nothing is fabricated. 0.1 s is within the gap lengths for which cubic
  interpolation of walking marker data stays at the millimetre level (Howarth & Callaghan
  2010, J Biomech 43:1816).
- **Low-pass**: Butterworth, 2nd order run forwards and backwards (``filtfilt``: zero
  phase lag, 4th-order attenuation), cutoff :data:`CUTOFF_HZ` = 6 Hz, the cutoff
  residual analysis gives for walking marker trajectories (Winter 2009, §3.4.4). The
  filter runs over each contiguous valid run separately; runs too short for the filter's
  padding are left unfiltered and reported.
- **Long gaps in derived signals**: detectors that differentiate or search for peaks
  (events, steps) need a signal defined everywhere; :func:`smooth` joins what is still
  missing after the two steps above by straight lines and returns a mask of those
  samples, so that the caller drops whatever falls there.

This module is the package's one door to ``scipy.signal`` (filters, peaks, spectra), so
that every path through a trial filters it the same way.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, replace

import numpy as np
import numpy.typing as npt
from scipy.interpolate import CubicSpline
from scipy.signal import butter, filtfilt, find_peaks, welch

from gaitfsr.errors import InputError
from gaitfsr.mocap.io.trial import Trial
from gaitfsr.types import BoolArray, FloatArray

#: Longest gap (s) that is interpolated (Howarth & Callaghan 2010).
MAX_GAP_S = 0.1
#: Valid samples on each side of a gap that the interpolating spline passes through.
SPLINE_NEIGHBOURS = 10
#: Low-pass cutoff for marker trajectories (Winter 2009, §3.4.4), Hz.
CUTOFF_HZ = 6.0
#: Butterworth order per pass (filtfilt doubles it).
BUTTERWORTH_ORDER = 2


@dataclass(frozen=True, slots=True)
class InvalidInterval:
    """Time span [start_s, stop_s] where ``name`` is unusable, and why."""

    name: str
    start_s: float
    stop_s: float
    reason: str

    def to_dict(self) -> dict[str, object]:
        return {
            "name": self.name,
            "start_s": self.start_s,
            "stop_s": self.stop_s,
            "reason": self.reason,
        }


def runs(mask: npt.NDArray[np.bool_]) -> list[tuple[int, int]]:
    """[start, stop) index pairs of the True runs of a 1-D mask."""
    m = np.concatenate([[False], np.asarray(mask, dtype=bool), [False]])
    d = np.diff(m.astype(np.int8))
    return list(zip(np.flatnonzero(d == 1).tolist(), np.flatnonzero(d == -1).tolist(), strict=True))


def fill_gaps(
    x: FloatArray,
    time_s: FloatArray,
    name: str,
    max_gap_s: float = MAX_GAP_S,
) -> tuple[FloatArray, list[InvalidInterval]]:
    """Interpolate short gaps of ``x`` (n,) or (n, k); report the rest (module docstring).

    A sample counts as missing when any of its k components is NaN.
    """
    arr = np.asarray(x, dtype=float)
    t = np.asarray(time_s, dtype=float)
    if arr.shape[0] != t.shape[0]:
        raise InputError(f"{name}: {arr.shape[0]} samples but {t.shape[0]} times")
    two_d = arr.reshape(arr.shape[0], -1)
    missing = ~np.isfinite(two_d).all(axis=1)
    out = two_d.copy()
    out[missing] = np.nan
    invalid: list[InvalidInterval] = []
    if missing.all():
        invalid.append(InvalidInterval(name, float(t[0]), float(t[-1]), "missing in every frame"))
        return out.reshape(arr.shape), invalid
    dt = float(np.median(np.diff(t)))
    good_idx = np.flatnonzero(~missing)
    n = t.size
    for start, stop in runs(missing):
        span_s = (stop - start + 1) * dt  # the time between the valid neighbours
        t0, t1 = float(t[start]), float(t[stop - 1])
        if start == 0 or stop == n:
            invalid.append(
                InvalidInterval(name, t0, t1, "gap at the trial's edge (not interpolated)")
            )
        elif span_s > max_gap_s + 1e-9:
            invalid.append(
                InvalidInterval(
                    name, t0, t1, f"gap of {span_s:.3f} s > {max_gap_s:g} s (not interpolated)"
                )
            )
        else:
            k = np.searchsorted(good_idx, start)
            near = good_idx[max(k - SPLINE_NEIGHBOURS, 0) : k + SPLINE_NEIGHBOURS]
            if near.size < 4:
                invalid.append(
                    InvalidInterval(name, t0, t1, "too few valid samples around the gap")
                )
                continue
            out[start:stop] = CubicSpline(t[near], two_d[near], axis=0)(t[start:stop])
    return out.reshape(arr.shape), invalid


@functools.lru_cache(maxsize=32)
def _butterworth(order: int, normalized_cutoff: float) -> tuple[FloatArray, FloatArray]:
    # designing the filter costs more than running it on a few seconds of markers, and
    # the live path (gaitfsr live) filters short windows many times a second
    b, a = butter(order, normalized_cutoff)
    return np.asarray(b, dtype=float), np.asarray(a, dtype=float)


def lowpass(
    x: FloatArray,
    rate_hz: float,
    cutoff_hz: float = CUTOFF_HZ,
    order: int = BUTTERWORTH_ORDER,
) -> FloatArray:
    """Zero-lag Butterworth low-pass along axis 0 over each contiguous finite run.

    Runs no longer than the filter's padding (3 * (order + 1) samples) are returned
    unfiltered; NaN stays NaN. InputError for a cutoff outside (0, rate_hz / 2).
    """
    if not 0 < cutoff_hz < rate_hz / 2:
        raise InputError(
            f"cutoff_hz = {cutoff_hz:g} must lie in (0, {rate_hz / 2:g}) Hz (half the "
            f"sampling rate {rate_hz:g} Hz)"
        )
    arr = np.asarray(x, dtype=float)
    two_d = arr.reshape(arr.shape[0], -1)
    b, a = _butterworth(order, cutoff_hz / (rate_hz / 2.0))
    pad = 3 * max(len(a), len(b))
    out = two_d.copy()
    finite = np.isfinite(two_d).all(axis=1)
    for start, stop in runs(finite):
        if stop - start > pad:
            out[start:stop] = filtfilt(b, a, two_d[start:stop], axis=0)
    result: FloatArray = out.reshape(arr.shape)
    return result


def clean_markers(
    markers: dict[str, FloatArray],
    time_s: FloatArray,
    rate_hz: float,
    cutoff_hz: float = CUTOFF_HZ,
    max_gap_s: float = MAX_GAP_S,
) -> tuple[dict[str, FloatArray], list[InvalidInterval]]:
    """Fill short gaps, then low-pass, every marker; report the long gaps per marker."""
    out: dict[str, FloatArray] = {}
    invalid: list[InvalidInterval] = []
    for name, xyz in markers.items():
        filled, bad = fill_gaps(xyz, time_s, name, max_gap_s)
        out[name] = lowpass(filled, rate_hz, cutoff_hz)
        invalid.extend(bad)
    return out, invalid


def clean_trial(
    trial: Trial, cutoff_hz: float = CUTOFF_HZ, max_gap_s: float = MAX_GAP_S
) -> tuple[Trial, list[InvalidInterval]]:
    """The trial with every marker cleaned by :func:`clean_markers`, and the long gaps."""
    clean, invalid = clean_markers(trial.markers, trial.time_s, trial.rate_hz, cutoff_hz, max_gap_s)
    return replace(trial, markers=clean), invalid


def bridge(time_s: FloatArray, xyz: FloatArray, label: str) -> tuple[FloatArray, BoolArray]:
    """Join the samples still missing (NaN) by straight lines, held at the trial's edges.

    Returns (joined, missing): ``missing`` ``(n,)`` is True where a sample was joined, so
    that derivatives and peak searches can run across the run and the caller can drop
    what falls inside it. ``label`` names the signal in the InputError raised when it is
    missing in every frame.
    """
    out = np.array(xyz, dtype=float, copy=True)
    two_d = out.reshape(out.shape[0], -1)
    missing = ~np.isfinite(two_d).all(axis=1)
    if missing.all():
        raise InputError(
            f"{label} is NaN in every frame; fill it or map another label with --markers FILE.toml"
        )
    if missing.any():
        good = ~missing
        for k in range(two_d.shape[1]):
            two_d[:, k] = np.interp(time_s, time_s[good], two_d[good, k])
    return two_d.reshape(out.shape), missing


def smooth(
    time_s: FloatArray,
    xyz: FloatArray,
    rate_hz: float,
    cutoff_hz: float = CUTOFF_HZ,
    max_gap_s: float = MAX_GAP_S,
    label: str = "a marker",
) -> tuple[FloatArray, BoolArray]:
    """One signal for a detector: :func:`fill_gaps`, :func:`lowpass`, then :func:`bridge`.

    Returns (signal, long_gap): ``long_gap`` ``(n,)`` is True in the gaps that were not
    interpolated (longer than ``max_gap_s``, or at the trial's edges).
    """
    filled, _ = fill_gaps(xyz, time_s, label, max_gap_s)
    return bridge(time_s, lowpass(filled, rate_hz, cutoff_hz), label)


def peak_indices(signal: FloatArray, min_distance: int) -> npt.NDArray[np.intp]:
    """Indices of the local maxima of ``signal`` at least ``min_distance`` samples apart."""
    idx, _ = find_peaks(signal, distance=max(1, int(min_distance)))
    return np.asarray(idx, dtype=np.intp)


def welch_spectrum(
    signal: FloatArray, rate_hz: float, segment: int, nfft: int
) -> tuple[FloatArray, FloatArray]:
    """Welch power spectrum (Hann segments of ``segment`` samples, linear detrend)."""
    freqs, power = welch(signal, fs=rate_hz, nperseg=segment, nfft=nfft, detrend="linear")
    return np.asarray(freqs, dtype=float), np.asarray(power, dtype=float)
