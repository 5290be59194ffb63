"""XCOM margin of stability (Eq. 2.9-2.11): hand-computed cases and invariances."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from measures_builders import make_states, make_step, walking_trial

from gaitfsr.errors import InputError
from gaitfsr.measures.xcom import (
    extrapolated_com_m,
    leg_length_from_height_m,
    omega0_rad_s,
    time_to_boundary_s,
    xcom_measures,
)
from gaitfsr.mocap.states import StepStates
from gaitfsr.units import Normalization


def test_hand_computed_step() -> None:
    # l = 0.981 m, g = 9.81 -> omega0 = sqrt(10) 1/s
    height, fl = 1.8, 0.25
    vscale = math.sqrt(9.81 * height)
    x_m = np.linspace(-0.1, 0.2, 10)
    v_m_s = np.full(10, 1.2)
    bos_m = np.where(np.arange(10) < 6, 0.0, 0.5)
    step = make_step(0, x_m / fl, v_m_s / vscale, bos_front_nd=bos_m / fl)
    res = xcom_measures(make_states([step], height_m=height, foot_length_m=fl, leg_length_m=0.981))
    b = bos_m - (x_m + 1.2 / math.sqrt(10.0))
    i = int(np.argmin(b))
    assert res.b_min_m[0] == pytest.approx(b[i], rel=1e-12)
    assert res.b_min_time_s[0] == pytest.approx(i / 100.0)
    assert res.b_tau_at_min_s[0] == pytest.approx(b[i] / 1.2, rel=1e-12)
    assert res.b_min_nd[0] == pytest.approx(b[i] / fl, rel=1e-12)


def test_building_blocks() -> None:
    assert leg_length_from_height_m(1.8) == pytest.approx(0.954)
    assert omega0_rad_s(0.981) == pytest.approx(math.sqrt(10.0))
    np.testing.assert_allclose(extrapolated_com_m([0.1], [0.5], 2.0), [0.35])
    tau = time_to_boundary_s(np.array([0.2, 0.2, 0.2]), np.array([0.4, 0.0, -1.0]))
    assert tau[0] == pytest.approx(0.5) and np.isnan(tau[1]) and np.isnan(tau[2])
    with pytest.raises(InputError, match="leg_length_m"):
        omega0_rad_s(0.0)
    with pytest.raises(InputError, match="height_m"):
        leg_length_from_height_m(-1.0)


def _rescaled(states: StepStates, k: float) -> StepStates:
    """The same trial in another length unit (k units per metre), g rescaled too."""
    n = states.normalization
    norm = Normalization(n.body_height_m * k, n.foot_length_m * k, gravity_m_s2=n.gravity_m_s2 * k)
    return StepStates(states.steps, norm, states.leg_length_m * k)


@settings(max_examples=25, deadline=None)
@given(st.floats(1e-3, 1e3))
def test_consistent_units_change_no_normalized_result(k: float) -> None:
    base = walking_trial(6)
    a, b = xcom_measures(base), xcom_measures(_rescaled(base, k))
    np.testing.assert_allclose(b.b_min_nd, a.b_min_nd, rtol=1e-10)
    np.testing.assert_allclose(b.b_min_m, a.b_min_m * k, rtol=1e-10)
    # b_tau is a time: unchanged by a change of length unit
    np.testing.assert_allclose(b.b_tau_at_min_s, a.b_tau_at_min_s, rtol=1e-10)


def test_time_origin_does_not_matter() -> None:
    base = walking_trial(4)
    moved = make_states(
        [
            make_step(s.index, s.x_nd, s.v_nd, t0_s=s.time_s[0] - 77.0, bos_front_nd=s.bos_front_nd)
            for s in base.steps
        ]
    )
    a, b = xcom_measures(base), xcom_measures(moved)
    np.testing.assert_array_equal(a.b_min_m, b.b_min_m)
    np.testing.assert_allclose(b.b_min_time_s, a.b_min_time_s - 77.0)


def test_bad_steps_flagged() -> None:
    s = walking_trial(2).steps
    bos = s[1].bos_front_nd.copy()
    bos[4] = np.nan
    res = xcom_measures(make_states([s[0], make_step(1, s[1].x_nd, s[1].v_nd, bos_front_nd=bos)]))
    assert res.step_index == (0,)
    assert "BOS" in res.excluded[0].reason
