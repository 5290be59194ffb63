"""Suspect boundary points: less extreme than the quadratic through their neighbours."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gaitfsr.errors import InputError
from gaitfsr.fsr.ocp.problem import Limit
from gaitfsr.fsr.points.audit import (
    CHORD_CURVATURE_ND,
    chord_shortfalls,
    leave_one_out_residuals,
    suspect_points,
)

X = np.linspace(-2.25, 0.0, 10)


def _quadratic(a1: float, a2: float, a3: float) -> np.ndarray:
    return a1 * X**2 + a2 * X + a3


@settings(max_examples=40, deadline=None)
@given(
    a1=st.floats(-0.2, 0.2),
    a2=st.floats(-0.5, 0.5),
    a3=st.floats(-0.4, 0.4),
    k=st.integers(0, 9),
    dip=st.floats(0.05, 0.4),
)
def test_a_less_extreme_point_is_flagged_and_only_it(
    a1: float, a2: float, a3: float, k: int, dip: float
) -> None:
    v = _quadratic(a1, a2, a3)
    upper = v.copy()
    upper[k] -= dip  # an upper limit that falls short at one position
    assert list(np.flatnonzero(suspect_points(X, upper, Limit.UPPER))) == [k]
    lower = v.copy()
    lower[k] += dip  # a lower limit that falls short (too high) at one position
    assert list(np.flatnonzero(suspect_points(X, lower, Limit.LOWER))) == [k]


@settings(max_examples=40, deadline=None)
@given(k=st.integers(0, 9), bump=st.floats(0.05, 0.4))
def test_more_extreme_points_are_never_suspect(k: int, bump: float) -> None:
    v = _quadratic(-0.1, -0.2, 0.2)
    upper = v.copy()
    upper[k] += bump
    assert not suspect_points(X, upper, Limit.UPPER)[k]
    lower = v.copy()
    lower[k] -= bump
    assert not suspect_points(X, lower, Limit.LOWER)[k]


def test_smooth_limits_and_small_noise_flag_nothing() -> None:
    rng = np.random.default_rng(3)
    v = _quadratic(-0.05, -0.25, 0.2) + rng.normal(0.0, 0.003, X.size)
    for limit in Limit:
        assert not suspect_points(X, v, limit).any()


def test_leave_one_out_is_exact_on_a_quadratic_and_nan_when_too_few() -> None:
    assert np.allclose(leave_one_out_residuals(X, _quadratic(0.1, -0.3, 0.05)), 0.0, atol=1e-12)
    assert np.isnan(leave_one_out_residuals(X[:4], X[:4])).all()
    with pytest.raises(InputError, match="same length"):
        leave_one_out_residuals(X, X[:3])
    with pytest.raises(InputError, match="tolerance"):
        suspect_points(X, X, Limit.UPPER, tolerance_nd=0.0)


@settings(max_examples=40, deadline=None)
@given(
    n=st.integers(3, 4),
    a1=st.floats(-0.15, 0.15),
    a2=st.floats(-0.5, 0.5),
    dip=st.floats(0.06, 0.4),
    data=st.data(),
)
def test_a_short_grid_judges_its_interior_points_by_the_chord(
    n: int, a1: float, a2: float, dip: float, data: st.DataObject
) -> None:
    """Three or four positions: too few for the quadratic; an interior point that falls
    short of its neighbours' chord is flagged, a Table-1 curvature is not, nor is an end
    point (it would be judged by an extrapolation) or a more extreme point."""
    x = -1.5 + 0.25 * np.arange(n)  # the default grid's spacing
    k = data.draw(st.integers(1, n - 2))
    v = a1 * x**2 + a2 * x + 0.1
    for limit in Limit:
        assert not suspect_points(x, v, limit).any()
    upper, lower = v.copy(), v.copy()
    upper[k] -= dip
    lower[k] += dip
    assert list(np.flatnonzero(suspect_points(x, upper, Limit.UPPER))) == [k]
    assert list(np.flatnonzero(suspect_points(x, lower, Limit.LOWER))) == [k]
    assert not suspect_points(x, lower, Limit.UPPER)[k]  # more extreme as an upper limit
    ends = v.copy()
    ends[[0, -1]] -= dip
    assert not suspect_points(x, ends, Limit.UPPER)[[0, -1]].any()


def test_chord_shortfalls_allow_for_curvature_and_read_any_order() -> None:
    x = np.array([-1.0, -1.5, -1.25])  # unsorted
    v = np.array([0.727, 0.666, 0.558])  # an upper limit whose middle fell short
    short = chord_shortfalls(x, v, Limit.UPPER)
    assert np.isnan(short[0]) and np.isnan(short[1])
    chord = (0.666 + 0.727) / 2
    assert short[2] == pytest.approx(chord - 0.558 - CHORD_CURVATURE_ND * 0.25 * 0.25)
    assert list(np.flatnonzero(suspect_points(x, v, Limit.UPPER))) == [2]
    assert not suspect_points(x[:2], v[:2], Limit.UPPER).any()
    with pytest.raises(InputError, match="same length"):
        chord_shortfalls(x, v[:2], Limit.UPPER)
