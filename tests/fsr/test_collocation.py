"""The Hermite-Simpson transcription on small problems with analytic answers.

These verify the solver machinery independently of the body model: a minimum-effort
double integrator (closed-form optimum) and a nonlinear pendulum whose extreme initial
velocity follows from the work-energy balance.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

from gaitfsr.errors import InputError
from gaitfsr.fsr.ocp.collocation import (
    MAX_ITER_STATUS,
    HermiteSimpson,
    InitialGuess,
    OptimalControlProblem,
    SolverOptions,
)

G_OVER_L = 9.81  # 1 m pendulum
BRAKE = 1.0  # torque / (m l^2), rad/s^2


def _syms() -> tuple[ca.SX, ca.SX, ca.SX, ca.SX, ca.SX]:
    return ca.SX.sym("x", 2), ca.SX.sym("xd", 2), ca.SX.sym("u", 1), ca.SX.sym("t"), ca.SX.sym("p")


def _second_order(accel: ca.SX, x: ca.SX, xd: ca.SX, u: ca.SX, t: ca.SX, p: ca.SX) -> ca.Function:
    return ca.Function("r", [x, xd, u, t, p], [ca.vertcat(xd[0] - x[1], xd[1] - accel)])


def min_effort_problem() -> OptimalControlProblem:
    x, xd, u, t, p = _syms()
    inf = np.full(2, np.inf)
    return OptimalControlProblem(
        n_x=2,
        n_u=1,
        n_p=1,
        residual=_second_order(u[0], x, xd, u, t, p),
        lagrange=ca.Function("L", [x, xd, u, t, p], [u[0] ** 2]),
        x_bounds=(-inf, inf),
        xdot_bounds=(-inf, inf),
        u_bounds=(np.array([-np.inf]), np.array([np.inf])),
        duration_bounds_s=(1.0, 1.0),
        x0_bounds=(np.zeros(2), np.zeros(2)),
        xT_bounds=(np.array([1.0, 0.0]), np.array([1.0, 0.0])),
    )


def extreme_velocity_problem(accel_of: str) -> OptimalControlProblem:
    """max v(0) with x(0) = p, |u| <= 1, x(t) <= 0 throughout, ending at rest."""
    x, xd, u, t, p = _syms()
    if accel_of == "double-integrator":
        accel = u[0]
    else:  # inverted pendulum, angle from vertical, braking torque u * BRAKE
        accel = G_OVER_L * ca.sin(x[0]) + BRAKE * u[0]
    x0, xT, T = ca.SX.sym("x0", 2), ca.SX.sym("xT", 2), ca.SX.sym("T")
    inf = np.full(2, np.inf)
    return OptimalControlProblem(
        n_x=2,
        n_u=1,
        n_p=1,
        residual=_second_order(accel, x, xd, u, t, p),
        mayer=ca.Function("J", [x0, xT, T, p], [-x0[1]]),
        lagrange=ca.Function("L", [x, xd, u, t, p], [1e-6 * u[0] ** 2]),
        boundary=ca.Function("b", [x0, xT, T, p], [ca.vertcat(x0[0] - p, xT[1])]),
        boundary_bounds=(np.zeros(2), np.zeros(2)),
        x_bounds=(-inf, np.array([0.0, np.inf])),
        xdot_bounds=(-inf, inf),
        u_bounds=(np.array([-1.0]), np.array([1.0])),
        duration_bounds_s=(0.05, 5.0),
    )


def flat_guess(x0: float, v0: float, duration_s: float) -> InitialGuess:
    t = np.linspace(0.0, duration_s, 5)
    x = np.column_stack([x0 + 0 * t, v0 * (1 - t / duration_s)])
    return InitialGuess(t, x, np.zeros((5, 1)), duration_s)


def test_min_effort_double_integrator_matches_closed_form() -> None:
    # optimum: u = 6 - 12 t, x = 3 t^2 - 2 t^3, cost 12 (cubic: HS is exact)
    nlp = HermiteSimpson(min_effort_problem(), 8)
    sol = nlp.solve([0.0], flat_guess(0.0, 0.0, 1.0))
    assert sol.success, sol.status
    assert sol.objective == pytest.approx(12.0, rel=1e-7)
    assert sol.u[:, 0] == pytest.approx(6 - 12 * sol.time_s, abs=1e-6)
    t = np.linspace(0, 1, 37)
    x, u = sol.sample(t)
    assert x[:, 0] == pytest.approx(3 * t**2 - 2 * t**3, abs=1e-7)
    assert x[:, 1] == pytest.approx(6 * t - 6 * t**2, abs=1e-7)
    assert u[:, 0] == pytest.approx(6 - 12 * t, abs=1e-6)
    report = nlp.constraint_report(sol)
    assert report.state_defect < 1e-9 and report.dynamics_residual < 1e-9


def _pendulum_limit(theta0: float) -> float:
    """Work-energy balance: 1/2 w0^2 = (g/l)(1 - cos theta0) - BRAKE theta0."""
    return math.sqrt(2 * G_OVER_L * (1 - math.cos(theta0)) - 2 * BRAKE * theta0)


def test_nonlinear_pendulum_limit_matches_energy_balance_and_warm_start_agrees() -> None:
    nlp = HermiteSimpson(extreme_velocity_problem("pendulum"), 20)
    cold = nlp.solve([-0.5], flat_guess(-0.5, 1.0, 0.5))
    assert cold.success, cold.status
    assert cold.x[0, 1] == pytest.approx(_pendulum_limit(-0.5), abs=1e-4)
    assert np.all(cold.u[:-2, 0] < -0.999)  # full braking (the last point only touches)
    report = nlp.constraint_report(cold)
    assert report.state_defect < 1e-7 and report.boundary < 1e-7
    warm = nlp.solve([-0.45], cold)  # primal-dual warm start from a neighbour
    fresh = nlp.solve([-0.45], flat_guess(-0.45, 1.0, 0.5))
    assert warm.success and fresh.success
    assert warm.x[0, 1] == pytest.approx(_pendulum_limit(-0.45), abs=1e-4)
    assert warm.x[0, 1] == pytest.approx(fresh.x[0, 1], abs=1e-6)
    assert warm.iterations <= fresh.iterations


def test_mesh_refinement_converges() -> None:
    # the optimum touches the state bound theta <= 0 at the end (a corner), which limits
    # Hermite-Simpson to second order here: the error must fall ~4x per halving of h
    errors = []
    for n in (5, 10):
        nlp = HermiteSimpson(extreme_velocity_problem("pendulum"), n)
        sol = nlp.solve([-0.8], flat_guess(-0.8, 1.0, 0.5))
        assert sol.success, sol.status
        errors.append(abs(sol.x[0, 1] - _pendulum_limit(-0.8)))
    assert errors[1] < errors[0] / 2
    assert errors[1] < 5e-4


def test_bad_arguments_raise_input_error() -> None:
    with pytest.raises(InputError, match="n_intervals"):
        HermiteSimpson(min_effort_problem(), 1)
    with pytest.raises(InputError, match="duration_bounds_s"):
        x, xd, u, t, p = _syms()
        OptimalControlProblem(
            n_x=2,
            n_u=1,
            n_p=1,
            residual=_second_order(u[0], x, xd, u, t, p),
            x_bounds=(np.full(2, -1.0), np.full(2, 1.0)),
            xdot_bounds=(np.full(2, -1.0), np.full(2, 1.0)),
            u_bounds=(np.array([-1.0]), np.array([1.0])),
            duration_bounds_s=(0.0, 1.0),
        )
    nlp = HermiteSimpson(min_effort_problem(), 4, SolverOptions(max_iter=5))
    with pytest.raises(InputError, match="p must have 1"):
        nlp.solve([0.0, 1.0], flat_guess(0.0, 0.0, 1.0))


def _semi_explicit_symbols() -> tuple[ca.SX, ca.SX, ca.SX, ca.SX, ca.SX]:
    """x (angle, rate), z (angular acceleration), u, t, p of the semi-explicit pendulum."""
    return (
        ca.SX.sym("x", 2),
        ca.SX.sym("z", 1),
        ca.SX.sym("u", 1),
        ca.SX.sym("t"),
        ca.SX.sym("p"),
    )


def test_semi_explicit_rates_give_the_implicit_forms_answer() -> None:
    # the same pendulum with z = angular acceleration and xdot = [omega, z] written out
    implicit = extreme_velocity_problem("pendulum")
    x, z, u, t, p = _semi_explicit_symbols()
    xdot = ca.SX.sym("xdot", 2)
    accel = G_OVER_L * ca.sin(x[0]) + BRAKE * u[0]
    from dataclasses import replace

    semi = replace(
        implicit,
        residual=ca.Function("r", [x, z, u, t, p], [z - accel]),
        lagrange=ca.Function("L", [x, z, u, t, p], [1e-6 * u[0] ** 2]),
        xdot_bounds=(np.array([-np.inf]), np.array([np.inf])),
        rates=ca.Function("f", [x, z, u, t, p], [ca.vertcat(x[1], z)]),
        z_of_xdot=ca.Function("z", [x, xdot, u, t, p], [xdot[1]]),
    )
    tight = SolverOptions(tol=1e-10, constr_viol_tol=1e-10)
    nlp = HermiteSimpson(semi, 20, tight)
    assert nlp.unpack(nlp.guess_vector(flat_guess(-0.5, 1.0, 0.5)))[1].shape == (41, 1)
    sol = nlp.solve([-0.5], flat_guess(-0.5, 1.0, 0.5))
    assert sol.success, sol.status
    assert sol.x[0, 1] == pytest.approx(_pendulum_limit(-0.5), abs=1e-4)
    ref = HermiteSimpson(implicit, 20, tight).solve([-0.5], flat_guess(-0.5, 1.0, 0.5))
    # the optimum ends on a state bound (a corner): the two NLPs' optima, identical in
    # exact arithmetic, land ~1e-5 apart there, far inside the 1e-4 discretization error
    assert sol.x[0, 1] == pytest.approx(ref.x[0, 1], abs=5e-5)
    assert sol.xdot[:, 0] == pytest.approx(sol.x[:, 1], abs=1e-12)  # rates evaluated
    assert nlp.constraint_report(sol).state_defect < 1e-7


def test_rates_must_match_the_state_count() -> None:
    x, z, u, t, p = _semi_explicit_symbols()
    from dataclasses import replace

    with pytest.raises(InputError, match="rates must return 2"):
        replace(
            extreme_velocity_problem("pendulum"),
            residual=ca.Function("r", [x, z, u, t, p], [z]),
            rates=ca.Function("f", [x, z, u, t, p], [z]),
        )


def _two_control_effort_problem() -> OptimalControlProblem:
    """min_effort_problem with the acceleration shared by two controls: the optimum splits
    it evenly, cost 12 / 2."""
    x, xd, _, t, p = _syms()
    u = ca.SX.sym("u", 2)
    base = min_effort_problem()
    return OptimalControlProblem(
        n_x=2,
        n_u=2,
        n_p=1,
        residual=_second_order(u[0] + u[1], x, xd, u, t, p),
        lagrange=ca.Function("L", [x, xd, u, t, p], [ca.sumsqr(u)]),
        x_bounds=base.x_bounds,
        xdot_bounds=base.xdot_bounds,
        u_bounds=(np.full(2, -np.inf), np.full(2, np.inf)),
        duration_bounds_s=base.duration_bounds_s,
        x0_bounds=base.x0_bounds,
        xT_bounds=base.xT_bounds,
    )


def test_a_solution_seeds_a_problem_with_more_controls_and_not_fewer() -> None:
    one = HermiteSimpson(min_effort_problem(), 8)
    seed = one.solve([0.0], flat_guess(0.0, 0.0, 1.0))
    two = HermiteSimpson(_two_control_effort_problem(), 8)
    sol = two.solve([0.0], seed)  # its second control starts at zero
    assert sol.success, sol.status
    assert sol.objective == pytest.approx(6.0, rel=1e-7)
    assert np.allclose(sol.u[:, 0], sol.u[:, 1], atol=1e-6)
    with pytest.raises(InputError, match="2 controls"):
        one.solve([0.0], sol)


def test_warm_starts_take_no_second_order_corrections_cold_starts_keep_ipopts() -> None:
    """A warm start's second-order corrections cycled on the FSR problems (docs/fsr.md):
    off in warm starts, IPOPT's own default (4) in cold ones; a chosen value is passed."""
    options = SolverOptions()
    assert options.ipopt_options(warm=True)["max_soc"] == 0
    assert "max_soc" not in options.ipopt_options(warm=False)
    assert SolverOptions(warm_start_max_soc=4).ipopt_options(warm=True)["max_soc"] == 4


def test_a_solve_stops_at_the_iteration_limit_it_is_given() -> None:
    """``max_iter`` per solve (the warm-start budget of points.policy._solve_point): honoured,
    reported as IPOPT's own status, and the solver's default left as it was."""
    nlp = HermiteSimpson(extreme_velocity_problem("pendulum"), 20)
    guess = flat_guess(-0.5, 1.0, 0.5)
    short = nlp.solve([-0.5], guess, max_iter=2)
    assert short.iterations == 2
    assert not short.success and short.status == MAX_ITER_STATUS
    full = nlp.solve([-0.5], guess)
    assert full.success and full.iterations > 2
    resumed = nlp.solve([-0.5], short)  # from where the short solve stopped
    assert resumed.success
    assert resumed.x[0, 1] == pytest.approx(full.x[0, 1], abs=1e-6)
    with pytest.raises(InputError, match="max_iter"):
        nlp.solve([-0.5], guess, max_iter=0)
    for bad in ({"max_iter": 0}, {"warm_start_max_iter": 0}, {"warm_start_max_iter": 2.5}):
        with pytest.raises(InputError, match="must be an integer"):
            SolverOptions(**bad)  # type: ignore[arg-type]


def test_iteration_limit_of_one_solve() -> None:
    options = SolverOptions(max_iter=40)
    assert options.iteration_limit(None) == 40
    assert options.iteration_limit(7) == 7
    for bad in (0, 2.5, "9"):
        with pytest.raises(InputError, match="max_iter must be an integer >= 1"):
            options.iteration_limit(bad)  # type: ignore[arg-type]
