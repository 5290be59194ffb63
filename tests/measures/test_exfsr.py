"""ExFSR geometry, exact distances and M_L/M_U: analytic cases and properties."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from measures_builders import make_states, make_step, walking_trial

from gaitfsr.errors import InputError
from gaitfsr.fsr.published.limits import EnvelopeLimit, EnvelopeMode, FSRLimits, PolynomialLimit
from gaitfsr.fsr.published.tables import fsr_limits
from gaitfsr.measures.exfsr import (
    exfsr_measures,
    extended_fsr,
    signed_distance_lower,
    signed_distance_upper,
    step_margin,
    toe_off_inclusion_pct,
)

LIMITS = fsr_limits("vertical", 1.0, amplitude_m=0.01)
coef = st.floats(-2.0, 2.0, allow_nan=False)
coord = st.floats(-3.0, 3.0, allow_nan=False)


def _roots_reference(curve: PolynomialLimit, p: float, q: float) -> float:
    """Second formulation: all roots by numpy's companion matrix, one point at a time."""
    a, b, c = curve.coefficients
    cubic = [2 * a * a, 3 * a * b, b * b + 2 * a * (c - q) + 1, b * (c - q) - p]
    scale = max(abs(v) for v in cubic)
    while cubic and abs(cubic[0]) <= 1e-14 * scale:  # negligible leading terms
        cubic = cubic[1:]
    cands = [r.real for r in np.roots(cubic) if abs(r.imag) < 1e-7]
    return min(math.hypot(x - p, (a * x + b) * x + c - q) for x in cands)


def test_straight_line_distance_is_analytic() -> None:
    line = PolynomialLimit(0.0, -0.5, 0.2)
    p = np.array([-1.0, 0.0, 2.0, 0.3])
    q = np.array([1.0, -0.7, 0.0, 0.05])
    expected = np.abs(q - (-0.5 * p + 0.2)) / math.sqrt(1 + 0.25)
    np.testing.assert_allclose(line.distance(p, q), expected, rtol=1e-13, atol=1e-15)


@pytest.mark.parametrize("a", [0.1, 0.5, 2.0])
def test_parabola_on_axis_and_curvature_circle(a: float) -> None:
    """y = a x^2 from (0, q): |q| up to the centre of curvature q = 1/(2a), the radius of
    the osculating circle, then sqrt(q/a - 1/(4a^2)) from the two symmetric feet."""
    parabola = PolynomialLimit(a, 0.0, 0.0)
    r = 1.0 / (2.0 * a)
    q = np.array([-1.0, 0.3 * r, r, 1.5 * r, 4.0 * r])
    expected = np.where(q <= r, np.abs(q), np.sqrt(np.maximum(q / a - r * r, 0.0)))
    np.testing.assert_allclose(parabola.distance(np.zeros_like(q), q), expected, rtol=1e-12)


def test_circular_trajectory_against_a_line() -> None:
    """A circle of radius r centred d above a line: M_L = d - r (nearest point sampled)."""
    line = PolynomialLimit(0.0, 0.3, -0.1)
    cx, d, r = -0.4, 0.25, 0.1
    normal = np.array([-0.3, 1.0]) / math.hypot(0.3, 1.0)
    centre = np.array([cx, 0.3 * cx - 0.1]) + d * normal
    phase = math.atan2(-normal[1], -normal[0])
    theta = phase + np.linspace(0.0, 2 * np.pi, 73)
    x = centre[0] + r * np.cos(theta)
    v = centre[1] + r * np.sin(theta)
    ex = extended_fsr(FSRLimits(line, PolynomialLimit(0.0, 0.0, 5.0), "test", {}), 0.3)
    margin = step_margin(ex, np.arange(x.size) / 100.0, x, v)
    assert margin.m_lower == pytest.approx(d - r, abs=1e-12)
    assert margin.t_lower_s == pytest.approx(0.0)


def test_point_on_the_limit_has_zero_margin() -> None:
    lo, up = LIMITS.lower, LIMITS.upper
    x = np.array([-1.3, -0.5, 0.0, 0.4])
    np.testing.assert_allclose(signed_distance_lower(lo, x, lo.value(x)), 0.0, atol=1e-13)
    np.testing.assert_allclose(signed_distance_upper(up, x, up.value(x)), 0.0, atol=1e-13)


def test_sign_convention() -> None:
    lo, up = LIMITS.lower, LIMITS.upper
    x = np.array([-0.5])
    assert signed_distance_lower(lo, x, lo.value(x) + 0.1)[0] > 0  # above L: feasible
    assert signed_distance_lower(lo, x, lo.value(x) - 0.1)[0] < 0
    assert signed_distance_upper(up, x, up.value(x) - 0.1)[0] > 0  # below U: feasible
    assert signed_distance_upper(up, x, up.value(x) + 0.1)[0] < 0


def test_exfsr_upper_limit_is_anterior_foot_shifted() -> None:
    gap = 0.4
    ex = extended_fsr(LIMITS, gap)
    x = np.linspace(-2, 3, 11)
    np.testing.assert_allclose(ex.upper.value(x), LIMITS.upper.value(x - (gap + 1.0)), atol=1e-14)
    np.testing.assert_allclose(ex.lower.value(x), LIMITS.lower.value(x))
    # the anterior toe (x = gap + 1) has U_ex = U(0) = 0 for Table 2's upper limits
    assert ex.upper.value(np.array([gap + 1.0]))[0] == pytest.approx(0.0, abs=1e-14)


@settings(max_examples=150, deadline=None)
@given(coef, coef, coef, coord, coord)
def test_distance_never_exceeds_sampled_points(
    a: float, b: float, c: float, p: float, q: float
) -> None:
    curve = PolynomialLimit(a, b, c)
    d = float(curve.distance(np.array([p]), np.array([q]))[0])
    xs = np.linspace(-8, 8, 4001)
    sampled = np.hypot(xs - p, curve.value(xs) - q)
    assert d <= sampled.min() + 1e-12
    assert d == pytest.approx(_roots_reference(curve, p, q), rel=1e-9, abs=1e-12)


@settings(max_examples=60, deadline=None)
@given(coef, coef, coef, coef, coef, coef, coord, coord, st.sampled_from(list(EnvelopeMode)))
def test_envelope_distance_never_exceeds_sampled_points(
    a1: float,
    b1: float,
    c1: float,
    a2: float,
    b2: float,
    c2: float,
    p: float,
    q: float,
    mode: EnvelopeMode,
) -> None:
    env = EnvelopeLimit((PolynomialLimit(a1, b1, c1), PolynomialLimit(a2, b2, c2)), mode)
    d = float(env.distance(np.array([p]), np.array([q]))[0])
    xs = np.linspace(-8, 8, 8001)
    values = env.value(xs)
    sampled = np.hypot(xs - p, values - q).min()
    assert d <= sampled + 1e-12
    # the nearest point x* lies within d of p, inside the sampled span when that span is
    # wide enough; a grid point lies within h/2 of x*, which adds at most
    # h/2 * sqrt(1 + slope^2) to the distance (the curve's steepest slope near x*)
    if abs(p) + d < 7.5:
        h = xs[1] - xs[0]
        near = np.abs(xs - p) <= d + 2 * h
        slope = float(np.abs(np.gradient(values, xs)[near]).max())
        assert sampled - d <= 0.5 * h * np.hypot(1.0, slope) * 1.01 + 1e-9


@settings(max_examples=60, deadline=None)
@given(
    st.floats(-1.4, 0.6),
    st.floats(0.1, 1.0),
    st.floats(0.05, 0.95),
    st.floats(0.0, 1.0),
    st.floats(0.02, 0.3),
)
def test_inside_is_positive_and_crossing_turns_negative(
    x0: float, span: float, frac: float, gap: float, delta: float
) -> None:
    ex = extended_fsr(LIMITS, gap)
    x = np.linspace(x0, x0 + span, 30)
    lo, up = ex.lower.value(x), ex.upper.value(x)
    assume(np.all(up - lo > 0.05))
    v = lo + frac * (up - lo)
    t = np.arange(x.size) / 100.0
    inside = step_margin(ex, t, x, v)
    assert inside.m_lower > 0 and inside.m_upper > 0
    below = v.copy()
    below[12] = lo[12] - delta
    assert step_margin(ex, t, x, below).m_lower < 0
    above = v.copy()
    above[20] = up[20] + delta
    assert step_margin(ex, t, x, above).m_upper < 0


def test_batched_trial_equals_per_step_formulation() -> None:
    states = walking_trial(12)
    res = exfsr_measures(states, LIMITS)
    assert res.step_index == tuple(range(12))
    for k, step in enumerate(states.steps):
        ex = extended_fsr(LIMITS, step.gap_nd)
        m = step_margin(ex, step.time_s, step.x_nd, step.v_nd)
        assert res.m_lower[k] == pytest.approx(m.m_lower, abs=1e-12)
        assert res.m_upper[k] == pytest.approx(m.m_upper, abs=1e-12)
        assert res.t_upper_s[k] == m.t_upper_s
        assert res.toe_off_inside[k] == bool(LIMITS.contains(step.x_nd[:1], step.v_nd[:1])[0])


def test_envelope_limits_batched_equals_per_step() -> None:
    states = walking_trial(6)
    lim = fsr_limits("none", 0.0)
    res = exfsr_measures(states, lim)
    for k, step in enumerate(states.steps):
        m = step_margin(extended_fsr(lim, step.gap_nd), step.time_s, step.x_nd, step.v_nd)
        assert res.m_lower[k] == pytest.approx(m.m_lower, abs=1e-12)
        assert res.m_upper[k] == pytest.approx(m.m_upper, abs=1e-12)


def test_time_origin_does_not_matter() -> None:
    a = walking_trial(5)
    shifted = make_states(
        [
            make_step(s.index, s.x_nd, s.v_nd, t0_s=s.time_s[0] + 1234.5, gap_nd=s.gap_nd)
            for s in a.steps
        ]
    )
    ra, rb = exfsr_measures(a, LIMITS), exfsr_measures(shifted, LIMITS)
    np.testing.assert_array_equal(ra.m_lower, rb.m_lower)
    np.testing.assert_array_equal(ra.m_upper, rb.m_upper)


def test_aggregates_follow_table3() -> None:
    ex = extended_fsr(LIMITS, 0.3)
    x = np.linspace(-0.8, 0.4, 20)
    mid = 0.5 * (ex.lower.value(x) + ex.upper.value(x))
    low = mid.copy()
    low[5] = ex.lower.value(x[5]) - 0.05
    high = mid.copy()
    high[8] = ex.upper.value(x[8]) + 0.05
    both = low.copy()
    both[8] = high[8]
    steps = [make_step(i, x, v) for i, v in enumerate([mid, low, high, both])]
    res = exfsr_measures(make_states(steps), LIMITS)
    assert res.m_l_neg_pct == pytest.approx(50.0)
    assert res.m_u_neg_pct == pytest.approx(50.0)
    assert res.m_neg_pct == pytest.approx(75.0)
    assert res.m_l_avg == pytest.approx(np.mean(res.m_lower))


def test_bad_steps_are_flagged_and_excluded() -> None:
    good = walking_trial(3).steps
    nan_v = good[1].v_nd.copy()
    nan_v[3] = np.nan
    steps = [
        good[0],
        make_step(1, good[1].x_nd, nan_v),
        make_step(2, good[2].x_nd[:3], good[2].v_nd[:3]),
    ]
    res = exfsr_measures(make_states(steps), LIMITS)
    assert res.step_index == (0,)
    reasons = {e.index: e.reason for e in res.excluded}
    assert "NaN" in reasons[1]
    assert "only 3 samples" in reasons[2]
    with pytest.raises(InputError, match="no valid step"):
        exfsr_measures(make_states(steps[1:]), LIMITS)


def test_toe_off_inclusion_share() -> None:
    x0 = np.array([-0.5, -0.5, -0.5, -0.5])
    lo, up = LIMITS.lower.value(x0), LIMITS.upper.value(x0)
    v0 = np.array([lo[0] + 0.01, up[1] - 0.01, up[2] + 0.01, lo[3] - 0.01])
    assert toe_off_inclusion_pct(LIMITS, x0, v0) == pytest.approx(50.0)


def test_beyond_range_warning_is_carried() -> None:
    lim = fsr_limits("vertical", 5.0, amplitude_m=0.05)
    res = exfsr_measures(walking_trial(3), lim)
    assert res.warnings and "5 Hz" in res.warnings[0]


@settings(max_examples=20, deadline=None)
@given(st.floats(1e-3, 1e3))
def test_consistent_units_change_no_normalized_result(k: float) -> None:
    """The same trial recorded in metres and in another length unit (g rescaled too)
    normalizes to the same states, hence the same M_L, M_U."""
    from gaitfsr.units import Normalization

    base = walking_trial(4)
    si = base.normalization
    other = Normalization(si.body_height_m * k, si.foot_length_m * k, gravity_m_s2=9.81 * k)
    rebuilt = []
    for s in base.steps:
        x_m = si.position_from_nd(s.x_nd)
        v_m_s = si.velocity_from_nd(s.v_nd)
        x_nd = other.position_to_nd(x_m * k)
        v_nd = other.velocity_to_nd(v_m_s * k)
        rebuilt.append(
            make_step(
                s.index, x_nd, v_nd, gap_nd=(s.gap_nd * si.foot_length_m * k) / other.foot_length_m
            )
        )
    a = exfsr_measures(base, LIMITS)
    b = exfsr_measures(make_states(rebuilt, height_m=1.8 * k, foot_length_m=0.27 * k), LIMITS)
    np.testing.assert_allclose(b.m_lower, a.m_lower, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(b.m_upper, a.m_upper, rtol=1e-9, atol=1e-12)


def test_located_margins_span_the_distance_they_measure() -> None:
    step = walking_trial(1).steps[0]
    ex = extended_fsr(LIMITS, step.gap_nd)
    m = step_margin(ex, step.time_s, step.x_nd, step.v_nd)
    for t_min, value, state, near, curve in (
        (m.t_lower_s, m.m_lower, m.lower_state, m.lower_nearest, ex.lower),
        (m.t_upper_s, m.m_upper, m.upper_state, m.upper_nearest, ex.upper),
    ):
        i = int(np.flatnonzero(step.time_s == t_min)[0])
        assert state == (step.x_nd[i], step.v_nd[i])
        assert near is not None and isinstance(curve, PolynomialLimit)
        assert near[1] == pytest.approx(float(curve.value(np.array([near[0]]))[0]), abs=1e-12)
        # the segment from the state to its nearest point is the distance the margin is
        assert math.hypot(state[0] - near[0], state[1] - near[1]) == pytest.approx(
            abs(value), abs=1e-9
        )
        assert math.hypot(state[0] - near[0], state[1] - near[1]) == pytest.approx(
            _roots_reference(curve, *state), abs=1e-9
        )
    envelope = fsr_limits("none", 0.0)
    m = step_margin(extended_fsr(envelope, step.gap_nd), step.time_s, step.x_nd, step.v_nd)
    assert m.lower_state is not None and m.lower_nearest is None
