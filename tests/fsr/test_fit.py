"""Eq. 3.5 / Eq. 3.6 fits against independent references (numpy.polyfit, exact data)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gaitfsr.errors import InputError
from gaitfsr.fsr.published.fit import fit_condition_model, fit_limit

#: Thesis Table 2 at f = A = 0 (the unperturbed limits), (a1, a2, a3).
THESIS_LOWER = (-0.040, -0.304, -0.263)
THESIS_UPPER = (-0.027, -0.232, 0.0)

coef = st.floats(-1.0, 1.0, allow_nan=False)


def test_free_fit_recovers_thesis_lower_limit_exactly() -> None:
    x = np.linspace(-2.25, 0.0, 10)
    v = np.polyval(THESIS_LOWER, x)
    fit = fit_limit(x, v)
    assert fit.coefficients == pytest.approx(THESIS_LOWER, abs=1e-12)
    assert fit.rms_residual_nd < 1e-12
    assert not fit.through_origin


def test_upper_fit_through_origin_has_zero_a3_and_reports_free_residual(
    rng: np.random.Generator,
) -> None:
    x = np.linspace(-2.25, 0.0, 10)
    v = np.polyval([-0.027, -0.232, 0.02], x) + rng.normal(0, 0.003, x.size)
    fit = fit_limit(x, v, through_origin=True)
    assert fit.a3 == 0.0
    # the constrained fit can never beat the free one on the same points
    assert fit.rms_residual_nd >= fit.free_rms_residual_nd - 1e-15
    # independent reference: normal equations of v = a1 x^2 + a2 x
    design = np.column_stack([x**2, x])
    ref = np.linalg.solve(design.T @ design, design.T @ v)
    assert (fit.a1, fit.a2) == pytest.approx(tuple(ref), abs=1e-10)


@settings(max_examples=30, deadline=None)
@given(coef, coef, coef, st.integers(3, 12))
def test_free_fit_matches_numpy_polyfit(a1: float, a2: float, a3: float, n: int) -> None:
    x = np.linspace(-2.5, 0.3, n)
    v = a1 * x**2 + a2 * x + a3 + 0.01 * np.sin(7 * x)
    fit = fit_limit(x, v)
    assert fit.coefficients == pytest.approx(tuple(np.polyfit(x, v, 2)), abs=1e-9)
    assert fit(x) == pytest.approx(np.polyval(np.polyfit(x, v, 2), x), abs=1e-9)


def test_fit_rejects_nan_and_too_few_points() -> None:
    with pytest.raises(InputError, match="finite"):
        fit_limit([-1.0, -0.5, np.nan], [0.1, 0.2, 0.3])
    with pytest.raises(InputError, match="at least 3"):
        fit_limit([-1.0, -0.5], [0.1, 0.2])
    with pytest.raises(InputError, match="same length"):
        fit_limit([-1.0, -0.5, 0.0], [0.1, 0.2])


def test_condition_model_recovers_a_known_table2_coefficient() -> None:
    # Table 2, a2 of the lower limit under vertical displacement, sampled on a grid
    f, a = np.meshgrid([0.0, 1.0, 3.0], [0.0, 0.05, 0.10, 0.15])
    truth = -0.003 * f - 0.998 * a - 0.188 * f * a - 0.304
    model = fit_condition_model(f.ravel(), a.ravel(), truth.ravel())
    assert model.coefficients == pytest.approx((-0.003, -0.998, -0.188, -0.304), abs=1e-12)
    assert model.rms_residual < 1e-12
    assert model(2.0, 0.1) == pytest.approx(-0.003 * 2 - 0.0998 - 0.0376 - 0.304)


def test_condition_model_needs_rank_four_design() -> None:
    with pytest.raises(InputError, match="two frequencies"):
        fit_condition_model([1.0, 1.0, 1.0, 1.0], [0.05, 0.1, 0.15, 0.2], [0, 1, 2, 3])


def _lower_fit_by_slsqp(x: np.ndarray, v: np.ndarray) -> np.ndarray:
    """An independent reference: the same constrained least squares by SLSQP."""
    from scipy.optimize import minimize

    x0 = float(x.min())

    def sse(c: np.ndarray) -> float:
        return float(np.sum((c[0] * x**2 + c[1] * x + c[2] - v) ** 2))

    cons = [
        {"type": "ineq", "fun": lambda c: -c[0]},
        {"type": "ineq", "fun": lambda c: -(2 * c[0] * x0 + c[1])},
    ]
    start = np.array([0.0, 0.0, float(np.mean(v))])
    out = minimize(sse, start, constraints=cons, method="SLSQP", options={"ftol": 1e-14})
    return np.asarray(out.x)


@settings(max_examples=60, deadline=None)
@given(
    st.floats(-0.3, 0.3),
    st.floats(-0.6, 0.3),
    st.floats(-0.5, 0.5),
    st.lists(st.floats(-0.02, 0.02), min_size=10, max_size=10),
)
def test_the_lower_fit_never_rises_ahead_and_is_the_constrained_least_squares(
    a1: float, a2: float, a3: float, noise: list[float]
) -> None:
    x = np.linspace(-2.25, 0.0, 10)
    v = a1 * x**2 + a2 * x + a3 + np.asarray(noise)
    fit = fit_limit(x, v, nonincreasing=True)
    ahead = np.linspace(x.min(), 5.0, 200)
    assert np.all(np.diff(fit(ahead)) <= 1e-9)  # non-increasing over and beyond the grid
    ref = _lower_fit_by_slsqp(x, v)
    sse_ref = float(np.sum((ref[0] * x**2 + ref[1] * x + ref[2] - v) ** 2))
    assert fit.rms_residual_nd**2 * x.size <= sse_ref + 1e-8  # as good as SLSQP's optimum
    free = fit_limit(x, v)
    if free.a1 <= 0 and 2 * free.a1 * x.min() + free.a2 <= 0:
        assert fit.coefficients == pytest.approx(free.coefficients)  # unconstrained already


def test_a_convex_lower_limit_is_fitted_falling_not_turning_up() -> None:
    # a region that flattens towards the toe (as the grounded default's does)
    x = np.linspace(-2.25, -0.5, 8)
    v = 0.12 * x**2 + 0.1 * x - 0.05
    fit = fit_limit(x, v, nonincreasing=True)
    assert fit.nonincreasing and fit.a1 <= 0
    assert fit(1.5) <= fit(-0.5) + 1e-12
    assert fit.free_rms_residual_nd < 1e-12 < fit.rms_residual_nd
    with pytest.raises(InputError, match="not both"):
        fit_limit(x, v, through_origin=True, nonincreasing=True)
