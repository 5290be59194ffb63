"""Contact elements (thesis Eq. A1-A2) checked against hand inversions, energy balances of
small independent rigid-body simulations, and a second (CasADi) evaluation."""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from gaitfsr.errors import InputError
from gaitfsr.model.anthropometry import winter
from gaitfsr.model.backend import CASADI
from gaitfsr.model.contact import (
    CLAMP_FLOOR_N,
    ContactParameters,
    FrictionModel,
    NormalClamp,
    contact_parameters,
    damping_gate,
    element_forces,
    element_points_in_foot,
    friction_coefficient,
    normal_force,
    spring_energy_j,
    spring_force,
)

G = 9.81
BODY = winter(1.8, 80.0)


def _params(**kwargs: object) -> ContactParameters:
    return contact_parameters(BODY, **kwargs)  # type: ignore[arg-type]


# --- The law itself, against hand-written Eq. A1-A2 -------------------------------------


def test_raw_law_matches_thesis_formula_written_out() -> None:
    p = _params(n_elements=10, clamp=NormalClamp.NONE)
    heights = np.array([-0.002, 0.0, 0.0065905, 0.01, 0.02, 0.05])
    velocity = np.array([-0.3, 0.2, -1.0, 0.5, -2.0, 1.0])
    a_element = 10 * 0.5336 / 10
    g = 1.0 / (1.0 + 10.0 * np.exp(500.0 * (heights - 0.02)))
    expected = a_element * np.exp(-1150.0 * (heights - 0.0065905)) - 100.0 * velocity * g
    np.testing.assert_allclose(normal_force(heights, velocity, p), expected, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(damping_gate(heights, p), g, rtol=1e-12)


def test_force_at_y0_is_the_significance_threshold_of_the_thesis() -> None:
    # Appendix A: y0 is where the spring force becomes significant (> 0.5 N).
    p = _params()
    assert 0.5 < float(spring_force(np.array(0.0065905), p)) < 0.55
    assert float(spring_force(np.array(0.0066), p)) < float(spring_force(np.array(0.0065), p))


def test_total_law_is_invariant_to_the_element_count() -> None:
    h = np.linspace(-0.003, 0.02, 50)
    totals = [n * spring_force(h, _params(n_elements=n)) for n in (2, 5, 10, 17, 40)]
    for total in totals[1:]:
        np.testing.assert_allclose(total, totals[0], rtol=1e-12)


def test_spring_energy_is_the_integral_of_the_spring_force() -> None:
    p = _params()
    heights = np.array([-0.008, -0.004, 0.0, 0.003, 0.01])  # includes the capped region
    for h in heights:
        grid = np.linspace(h, 0.2, 400_001)
        integral = np.trapezoid(spring_force(grid, p), grid)
        assert float(spring_energy_j(np.array(h), p)) == pytest.approx(integral, rel=1e-6)


def test_force_is_continuous_and_c1_across_the_cap() -> None:
    p = _params()
    h_cap = p.offset_m - p.cap_exponent / p.decay_per_m
    x = ca.SX.sym("h")
    fn = spring_force(x, p, xp=CASADI)
    df = ca.Function("df", [x], [ca.jacobian(fn, x)])
    f = ca.Function("f", [x], [fn])
    d = 1e-9
    assert float(f(h_cap - d)) == pytest.approx(float(f(h_cap + d)), rel=1e-5)
    assert float(df(h_cap - d)) == pytest.approx(float(df(h_cap + d)), rel=1e-5)
    assert float(f(h_cap)) == pytest.approx(p.element_force_cap_n, rel=1e-12)
    assert np.isfinite(float(f(-1.0)))  # a metre below ground: large but finite


# --- Properties ---------------------------------------------------------------------------


@settings(max_examples=200, deadline=None)
@given(
    st.floats(-0.02, 0.5),
    st.floats(-10.0, 10.0),
    st.floats(-5.0, 5.0),
    st.integers(2, 40),
)
def test_normal_force_never_pulls_beyond_the_clamp_floor(
    h: float, vn: float, vt: float, n: int
) -> None:
    p = _params(n_elements=n)
    f_t, f_n = element_forces(np.array([h]), np.array([vn]), np.array([vt]), p)
    assert f_n[0] >= -CLAMP_FLOOR_N * (1 + 1e-6)  # rounding of S - (S + floor)
    assert abs(f_t[0]) <= p.mu_static * abs(f_n[0]) * (1 + 1e-9) + 1e-300


@settings(max_examples=200, deadline=None)
@given(st.floats(-0.01, 0.1), st.floats(1e-6, 0.05), st.floats(-10.0, 0.0))
def test_normal_force_grows_with_penetration(h: float, dh: float, vn: float) -> None:
    # At rest or approaching (v_n <= 0) the force never decreases as the element sinks.
    p = _params()
    lower = normal_force(np.array(h - dh), np.array(vn), p)
    upper = normal_force(np.array(h), np.array(vn), p)
    assert lower >= upper


def test_clamp_removes_the_pulling_force_of_the_damping_term() -> None:
    # Lifting off at 1 m/s from 1 cm: Eq. A1 verbatim pulls the foot down.
    raw = normal_force(np.array(0.01), np.array(1.0), _params(clamp="none"))
    clamped = normal_force(np.array(0.01), np.array(1.0), _params())
    assert raw < -50.0
    assert -CLAMP_FLOOR_N * (1 + 1e-6) <= clamped < 1e-12
    # Pressing or at rest: Eq. A1 exactly.
    h = np.array([0.002, 0.004, 0.0])
    v = np.array([-0.2, 0.0, -1.0])
    verbatim = normal_force(h, v, _params(clamp="none"))
    np.testing.assert_array_equal(normal_force(h, v, _params()), verbatim)
    # Separating slowly: below the spring force, above zero, close to Eq. A1.
    slow = normal_force(np.array(0.002), np.array(0.01), _params())
    spring = spring_force(np.array(0.002), _params())
    slow_raw = normal_force(np.array(0.002), np.array(0.01), _params(clamp="none"))
    assert slow_raw < slow < spring
    assert slow == pytest.approx(slow_raw, rel=1e-4)


def test_friction_has_the_brown_mcphee_shape() -> None:
    p = _params()
    v = np.linspace(-2.0, 2.0, 4001)
    mu = friction_coefficient(v, p)
    np.testing.assert_allclose(mu, -friction_coefficient(-v, p), atol=1e-15)  # odd
    # Peak of mu_s at the transition velocity (tanh(4) ~ 0.99933), mu_d when sliding fast.
    assert float(friction_coefficient(np.array(p.transition_velocity_m_s), p)) == (
        pytest.approx(p.mu_static, abs=4e-4)
    )
    assert float(friction_coefficient(np.array(2.0), p)) == pytest.approx(p.mu_dynamic, abs=1e-3)
    assert np.max(np.abs(mu)) <= p.mu_static + 1e-12
    frictionless = _params(friction=FrictionModel.NONE)
    assert np.all(element_forces(np.zeros(3), np.zeros(3), np.ones(3), frictionless)[0] == 0)


def test_numpy_and_casadi_give_the_same_forces(rng: np.random.Generator) -> None:
    p = _params(n_elements=7)
    n = 7
    h = rng.uniform(-0.008, 0.05, n)
    vn = rng.uniform(-3, 3, n)
    vt = rng.uniform(-1, 1, n)
    sh, sn, st_ = (ca.SX.sym(s, n) for s in ("h", "vn", "vt"))
    f_t, f_n = element_forces(sh, sn, st_, p, xp=CASADI)
    fun = ca.Function("contact", [sh, sn, st_], [f_t, f_n])
    ct, cn = (np.asarray(v).ravel() for v in fun(h, vn, vt))
    nt, nn = element_forces(h, vn, vt, p)
    np.testing.assert_allclose(ct, nt, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(cn, nn, rtol=1e-12, atol=1e-12)
    # Batched numpy input, shape (m, n), works elementwise too.
    bt, bn = element_forces(np.tile(h, (3, 1)), np.tile(vn, (3, 1)), np.tile(vt, (3, 1)), p)
    np.testing.assert_allclose(bn[2], nn, rtol=1e-15)
    np.testing.assert_allclose(bt[1], nt, rtol=1e-15)


def test_derivatives_are_smooth_where_the_solvers_look(rng: np.random.Generator) -> None:
    p = _params()
    x = ca.SX.sym("x", 3)
    f_t, f_n = element_forces(x[0], x[1], x[2], p, xp=CASADI)
    jac = ca.Function("contact_jacobian", [x], [ca.jacobian(ca.vertcat(f_t, f_n), x)])
    fun = ca.Function("fun", [x], [ca.vertcat(f_t, f_n)])
    for _ in range(30):
        point = np.array([rng.uniform(-0.005, 0.03), rng.uniform(-2, 2), rng.uniform(-1, 1)])
        analytic = np.asarray(jac(point))
        assert np.all(np.isfinite(analytic))
        step = np.array([1e-8, 1e-6, 1e-7])
        for k in range(3):
            e = np.zeros(3)
            e[k] = step[k]
            fd = (np.asarray(fun(point + e)) - np.asarray(fun(point - e))).ravel() / (2 * step[k])
            np.testing.assert_allclose(fd, analytic[:, k], rtol=2e-4, atol=1e-4)


def test_second_derivatives_stay_finite_high_above_the_ground() -> None:
    # A foot a metre up gave NaN Hessians (0 x inf) that stopped IPOPT; the clamp's floor
    # bounds its curvature by (100 g)^2 / CLAMP_FLOOR_N.
    p = _params()
    x = ca.SX.sym("x", 2)
    f_n = normal_force(x[0], x[1], p, xp=CASADI)
    hess = ca.Function("contact_hessian", [x], [ca.hessian(f_n, x)[0]])
    for h in (0.0, 0.01, 0.02, 0.05, 0.1, 0.3, 0.6, 1.0, 2.0):
        for v in (-2.0, -1e-3, 0.0, 1e-3, 2.0):
            values = np.asarray(hess([h, v]))
            assert np.all(np.isfinite(values)), (h, v)
            assert np.all(np.abs(values) <= 1e4 / CLAMP_FLOOR_N + 1e10), (h, v)


# --- Geometry ----------------------------------------------------------------------------


def test_elements_are_equally_spaced_heel_to_toe_on_the_sole() -> None:
    foot = BODY.foot
    pts = element_points_in_foot(foot, 6)
    assert pts.shape == (6, 2)
    np.testing.assert_allclose(pts[0], foot.heel_xy_m)
    np.testing.assert_allclose(pts[-1], foot.toe_xy_m)
    np.testing.assert_allclose(np.diff(pts[:, 0]), foot.foot_length_m / 5)
    np.testing.assert_allclose(pts[:, 1], -foot.ankle_height_m)


@pytest.mark.parametrize(
    ("kwargs", "word"),
    [
        ({"n_elements": 1}, "n_elements"),
        ({"n_elements": 2.5}, "n_elements"),
        ({"clamp": "soft"}, "clamp"),
        ({"friction": "viscous"}, "friction"),
        ({"mu_static": 0.3, "mu_dynamic": 0.5}, "mu_dynamic"),
        ({"transition_velocity_m_s": 0.0}, "transition_velocity_m_s"),
        ({"total_amplitude_n": -1.0}, "total_amplitude_n"),
    ],
)
def test_bad_parameters_are_named(kwargs: dict[str, object], word: str) -> None:
    with pytest.raises(InputError, match=word):
        _params(**kwargs)


# --- Independent rigid-body simulations --------------------------------------------------


def _drop_point_mass(p: ContactParameters, mass_kg: float, y0: float, t_end: float) -> object:
    """A flat rigid sole (all n elements at the same height) as a point mass, with the
    dissipated work integrated as a third state."""
    n = p.n_elements

    def rhs(_t: float, s: np.ndarray) -> list[float]:
        y, v, _ = s
        f_n = normal_force(np.array(y), np.array(v), p)
        spring = spring_force(np.array(y), p)
        return [v, n * float(f_n) / mass_kg - G, n * float(f_n - spring) * v]

    return solve_ivp(rhs, (0.0, t_end), [y0, 0.0, 0.0], method="LSODA", rtol=1e-11, atol=1e-13)


def test_dropped_flat_foot_settles_at_the_height_the_law_predicts() -> None:
    p = _params(n_elements=10)
    mass = 80.0
    sol = _drop_point_mass(p, mass, 0.03, 4.0)
    assert sol.success
    # Hand inversion of Eq. A1 at rest: m g = n A e^{-1150 (p - y0)}.
    predicted = 0.0065905 - math.log(mass * G / (10 * 0.5336)) / 1150.0
    assert sol.y[0, -1] == pytest.approx(predicted, abs=1e-8)
    assert p.static_height_m(mass * G) == pytest.approx(predicted, abs=1e-15)
    assert abs(sol.y[1, -1]) < 1e-6


def test_dissipated_energy_equals_the_work_of_the_damping_term() -> None:
    p = _params(n_elements=10)
    mass = 80.0
    sol = _drop_point_mass(p, mass, 0.03, 1.0)
    y, v, work = sol.y

    def energy(k: int) -> float:
        return 0.5 * mass * v[k] ** 2 + mass * G * y[k] + 10 * float(spring_energy_j(y[k], p))

    lost = energy(0) - energy(-1)
    assert lost > 1.0  # a 3 cm drop of 80 kg dissipates most of its ~24 J
    assert -work[-1] == pytest.approx(lost, rel=1e-6)


def test_tilted_sliding_bar_settles_flat_and_balances_energy_with_friction() -> None:
    # A rigid foot as a bar (x, y, pitch), elements along its sole, dropped tilted and
    # sliding forward: it comes to rest flat, at the predicted height, and the energy lost
    # equals the work of the damping and friction forces.
    n = 8
    p = _params(n_elements=n, transition_velocity_m_s=0.1)
    mass, length = 20.0, 0.27
    inertia = mass * length**2 / 12.0
    r = np.linspace(-length / 2, length / 2, n)

    def forces(s: np.ndarray) -> tuple[np.ndarray, ...]:
        _x, y, th, vx, vy, w = s[:6]
        py = y + r * np.sin(th)
        vtx = vx - r * np.sin(th) * w
        vny = vy + r * np.cos(th) * w
        f_t, f_n = element_forces(py, vny, vtx, p)
        return f_t, f_n, py, vtx, vny

    def rhs(_t: float, s: np.ndarray) -> list[float]:
        th, vx, vy, w = s[2], s[3], s[4], s[5]
        f_t, f_n, py, vtx, vny = forces(s)
        moment = np.sum(r * (-np.sin(th) * f_t + np.cos(th) * f_n))
        spring = spring_force(py, p)
        power = np.sum(f_t * vtx + (f_n - spring) * vny)
        return [vx, vy, w, f_t.sum() / mass, f_n.sum() / mass - G, moment / inertia, power]

    s0 = [0.0, 0.04, 0.15, 0.4, 0.0, 0.0, 0.0]
    sol = solve_ivp(rhs, (0.0, 3.0), s0, method="LSODA", rtol=1e-10, atol=1e-12)
    assert sol.success

    def energy(s: np.ndarray) -> float:
        py = s[1] + r * np.sin(s[2])
        kinetic = 0.5 * mass * (s[3] ** 2 + s[4] ** 2) + 0.5 * inertia * s[5] ** 2
        return kinetic + mass * G * s[1] + float(np.sum(spring_energy_j(py, p)))

    end = sol.y[:, -1]
    lost = energy(sol.y[:, 0]) - energy(end)
    assert -end[6] == pytest.approx(lost, rel=1e-5)
    assert abs(end[2]) < 1e-6  # flat
    assert end[1] == pytest.approx(p.static_height_m(mass * G), abs=1e-7)
    assert abs(end[3]) < 1e-4  # friction stopped the slide
    assert end[0] > 0.0
