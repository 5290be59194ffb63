"""Variability measures against scipy.stats, and strides from step events."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.stats
from hypothesis import given, settings
from hypothesis import strategies as st
from measures_builders import make_states, make_step

from gaitfsr.errors import InputError
from gaitfsr.measures.variability import (
    cv_pct,
    gait_cycle_times_s,
    mad,
    nmad_pct,
    strides_from_steps,
    swing_phase_pct,
    variability_summary,
)
from gaitfsr.mocap.states import Side

samples = st.lists(st.floats(0.5, 2.0, allow_nan=False), min_size=3, max_size=60)


@settings(max_examples=80, deadline=None)
@given(samples)
def test_agree_with_scipy(values: list[float]) -> None:
    x = np.array(values)
    ref_mad = scipy.stats.median_abs_deviation(x, scale=1.0)
    assert mad(x) == pytest.approx(ref_mad, abs=1e-15)
    assert nmad_pct(x) == pytest.approx(100 * ref_mad / np.median(x), abs=1e-12)
    assert cv_pct(x) == pytest.approx(100 * scipy.stats.variation(x, ddof=1), rel=1e-9, abs=1e-12)


def test_hand_computed_mad() -> None:
    x = [1.0, 1.0, 2.0, 2.0, 4.0, 6.0, 9.0]  # median 2, |x - 2| = 1 1 0 0 2 4 7 -> 1
    assert mad(x) == 1.0
    assert nmad_pct(x) == 50.0


@pytest.mark.parametrize("fn", [mad, nmad_pct, cv_pct])
def test_fewer_than_three_strides_is_input_error(fn: object) -> None:
    with pytest.raises(InputError, match="need at least 3"):
        fn([1.0, 1.1])  # type: ignore[operator]
    with pytest.raises(InputError, match="not finite"):
        fn([1.0, np.nan, 1.2, 1.1])  # type: ignore[operator]


def test_gct_and_spp_of_one_foot() -> None:
    hs = np.array([0.0, 1.1, 2.2, 3.2])
    to = np.array([0.7, 1.8, 2.85])
    np.testing.assert_allclose(gait_cycle_times_s(hs), [1.1, 1.1, 1.0])
    np.testing.assert_allclose(swing_phase_pct(hs, to), [100 * 0.4 / 1.1, 100 * 0.4 / 1.1, 35.0])
    with pytest.raises(InputError, match="toe-off"):
        swing_phase_pct(hs, [0.7, 1.8])


def test_strides_from_steps_and_summary() -> None:
    # alternating steps of 0.55 s; heel strike 0.4 s after each step's toe-off
    steps = []
    for n in range(9):
        t0 = 0.55 * n
        x = np.linspace(-0.6, 1.0, 56)
        steps.append(make_step(n, x, np.full(56, 0.3), t0_s=t0, heel_strike_fraction=0.4 / 0.55))
    strides = strides_from_steps(make_states(steps))
    assert strides.n_strides == 7
    np.testing.assert_allclose(strides.gct_s, 1.1)
    np.testing.assert_allclose(strides.spp_pct, 100 * 0.4 / 1.1)
    assert strides.side[0] is Side.LEFT  # step 0: right stands, left swings
    summary = variability_summary(strides.gct_s, strides.spp_pct)
    assert summary.gct_mad_s == pytest.approx(0.0, abs=1e-12)
    # an invalid step breaks the strides through it, and is reported
    steps[4] = steps[4].invalidated("test")
    strides = strides_from_steps(make_states(steps))
    assert strides.n_strides == 5
    assert [e.index for e in strides.excluded] == [4]
