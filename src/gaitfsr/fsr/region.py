"""The feasible stability region over a grid of positions (thesis §3.3.1, Fig. 7).

``compute_fsr(body, perturbation, positions, ...)`` solves one boundary-point problem
(:mod:`gaitfsr.fsr.problem`) per position and limit, warm-starting each from its solved
neighbour, and fits Eq. 3.5 to each limit (:mod:`gaitfsr.fsr.fit`). Every point carries a
status: ``solved`` (with ``v_nd``), ``infeasible`` (with the reason) or ``failed`` (with
the solver's own message); a point that is not solved is never reported as a number.

Results serialize to JSON and ``.npz`` with :data:`SCHEMA_VERSION` and every input.
"""

from __future__ import annotations

import json
import math
import time
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from enum import Enum
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np
import numpy.typing as npt

from gaitfsr.errors import InputError
from gaitfsr.fsr.audit import more_extreme, suspect_points
from gaitfsr.fsr.collocation import (
    MAX_ITER_STATUS,
    CollocationSolution,
    SolverOptions,
)
from gaitfsr.fsr.fit import LimitFit, fit_region_limit
from gaitfsr.fsr.grid import sweep_order
from gaitfsr.fsr.problem import (
    NQ,
    FSRFormulation,
    FSRProblem,
    Limit,
    ReactionConstraint,
    StanceHeel,
    base_expression,
)
from gaitfsr.fsr.protocols import JointActuators, SwingDynamics
from gaitfsr.fsr.stagewise import PointNLP, StagewiseHermiteSimpson, build_nlp
from gaitfsr.interrupts import call_interruptibly, ignore_sigint, terminate_workers
from gaitfsr.jsonio import atomic_write_text, to_json, to_plain
from gaitfsr.model.anthropometry import BodyParameters
from gaitfsr.model.indices import N_JOINTS
from gaitfsr.model.joints import JOINT_MATRIX, JOINT_OFFSET
from gaitfsr.model.perturbation import NO_PERTURBATION, Perturbation, PerturbationKind

FloatArray = npt.NDArray[np.float64]

SCHEMA_VERSION = "gaitfsr.fsr-result/1"
#: The thesis's grid (Fig. 7): x_nd from -2.25 to 0 in steps of 0.25.
DEFAULT_POSITIONS_ND: tuple[float, ...] = tuple(float(v) for v in np.linspace(-2.25, 0.0, 10))
#: Mesh intervals of the default transcription (docs/fsr.md: mesh study).
DEFAULT_N_INTERVALS = 20


class PointStatus(Enum):
    SOLVED = "solved"
    INFEASIBLE = "infeasible"
    FAILED = "failed"


@dataclass(frozen=True, slots=True, eq=False)
class FSRPoint:
    """One boundary point. ``v_nd`` is None unless ``status`` is ``SOLVED``.

    ``max_defect`` is the largest Hermite-Simpson state defect of the solution (rad,
    rad/s); ``duration_s`` the optimal swing duration; ``trajectory`` the collocated
    solution (kept in memory and the ``.npz``, not in JSON).
    """

    x_nd: float
    limit: Limit
    status: PointStatus
    message: str
    v_nd: float | None = None
    solve_time_s: float = 0.0
    iterations: int = 0
    duration_s: float | None = None
    max_defect: float | None = None
    trajectory: CollocationSolution | None = field(default=None, repr=False)
    cpu_time_s: float = 0.0

    def to_dict(self) -> dict[str, object]:
        return {
            "x_nd": self.x_nd,
            "limit": self.limit.value,
            "v_nd": self.v_nd,
            "status": self.status.value,
            "message": self.message,
            "solve_time_s": self.solve_time_s,
            "iterations": self.iterations,
            "duration_s": self.duration_s,
            "max_defect": self.max_defect,
            "cpu_time_s": self.cpu_time_s,
        }


@dataclass(frozen=True, slots=True, eq=False)
class FSRResult:
    """All points of a region, the Eq. 3.5 fits and the inputs that produced them."""

    points: tuple[FSRPoint, ...]
    fits: dict[Limit, LimitFit | None]
    inputs: dict[str, Any]

    def solved(self, limit: Limit) -> tuple[FloatArray, FloatArray]:
        """(x_nd, v_nd) of the solved points of one limit, sorted by x_nd."""
        pts = sorted(
            (p for p in self.points if p.limit is limit and p.status is PointStatus.SOLVED),
            key=lambda p: p.x_nd,
        )
        return (
            np.array([p.x_nd for p in pts], dtype=float),
            np.array([float(p.v_nd) for p in pts if p.v_nd is not None], dtype=float),
        )

    @property
    def n_solved(self) -> int:
        return sum(p.status is PointStatus.SOLVED for p in self.points)

    def to_dict(self) -> dict[str, Any]:
        fit = {
            lim.value: (None if f is None else list(f.coefficients)) for lim, f in self.fits.items()
        }
        details = {lim.value: (None if f is None else f.to_dict()) for lim, f in self.fits.items()}
        return {
            "schema_version": SCHEMA_VERSION,
            "inputs": self.inputs,
            "points": [p.to_dict() for p in self.points],
            "fit": fit,
            "fit_details": details,
        }

    def write_json(self, path: str | Path) -> None:
        atomic_write_text(Path(path), to_json(self.to_dict()) + "\n")

    def write_npz(self, path: str | Path) -> None:
        """Points as arrays plus every solved trajectory (time, states, controls)."""
        arrays: dict[str, Any] = {
            "schema_version": np.array(SCHEMA_VERSION),
            "inputs_json": np.array(json.dumps(to_plain(self.inputs))),
            "x_nd": np.array([p.x_nd for p in self.points]),
            "limit": np.array([p.limit.value for p in self.points]),
            "status": np.array([p.status.value for p in self.points]),
            "v_nd": np.array([np.nan if p.v_nd is None else p.v_nd for p in self.points]),
        }
        for i, p in enumerate(self.points):
            if p.trajectory is not None:
                arrays[f"traj{i}_time_s"] = p.trajectory.time_s
                arrays[f"traj{i}_x"] = p.trajectory.x
                arrays[f"traj{i}_u"] = p.trajectory.u
        np.savez_compressed(path, **arrays)


# -- the body model behind the protocols --------------------------------------------


@dataclass(frozen=True, slots=True)
class Smoothing:
    """Smooth stand-ins for the kinks of Eq. 3.1's torque maxima, for a Newton solver.

    Anderson et al.'s curves (``gaitfsr.model.actuators``) switch branches at zero joint
    speed, clip the angle factor at 0 and hold the eccentric factor beyond a speed; the
    switch of Eq. 3.1 at ``a = 0`` is a kink too. IPOPT needs twice-differentiable
    functions, so each switch becomes a softplus of width: ``speed_rad_s`` (branches and
    eccentric hold), ``angle_factor`` (the cosine's clip at 0), ``activation`` (a+ and a-
    as ``(a +/- sqrt(a^2 + eps^2)) / 2``). Away from the switches the torques are the
    model's to within 0.1 % (docs/fsr.md).
    """

    speed_rad_s: float = 0.05
    angle_factor: float = 0.01
    activation: float = 1e-3


def _softplus(x: Any, width: float) -> Any:
    """width * log(1 + exp(x / width)), written so that it cannot overflow."""
    z = x / width
    return width * (ca.fmax(z, 0) + ca.log1p(ca.exp(-ca.fabs(z))))


@dataclass(frozen=True, slots=True, eq=False)
class ModelActuators:
    """:class:`~gaitfsr.fsr.protocols.JointActuators` over ``gaitfsr.model.actuators``:
    Anderson et al. (2007) maxima (same coefficients) with :class:`Smoothing` of their
    switches, passive moments and Eq. 3.2 activation from the model module itself."""

    params: Any
    rom: Any
    source: str
    smoothing: Smoothing = field(default_factory=Smoothing)

    def _direction(self, phi: Any, omega: Any, surface: Any) -> Any:
        sm = self.smoothing

        def c(v: Any) -> Any:
            return ca.DM(np.asarray(v, dtype=float))

        c4, c5, c6 = (
            c(surface.omega_75_rad_s),
            c(surface.omega_50_rad_s),
            c(surface.eccentric_slope_s_rad),
        )
        arg = c(surface.width) * (phi - c(surface.peak_angle_rad))
        angle = _softplus(ca.cos(arg), sm.angle_factor)

        def hill(w: Any) -> Any:
            return (2 * c4 * c5 + w * (c5 - 3 * c4)) / (2 * c4 * c5 + w * (2 * c5 - 4 * c4))

        w_conc = _softplus(omega, sm.speed_rad_s)
        hold_values = np.asarray(surface.eccentric_hold_rad_s, dtype=float)
        hold = c(hold_values)
        w_ecc = hold - _softplus(hold - _softplus(-omega, sm.speed_rad_s), sm.speed_rad_s)
        w_ecc = w_ecc * c(hold_values > 0)  # a zero hold means a constant factor of 1
        velocity = hill(w_conc) * hill(w_ecc) * (1 + c6 * w_ecc)
        return c(surface.peak_torque_nm) * angle * velocity

    def torque(self, a: Any, phi: Any, phid: Any) -> Any:
        from gaitfsr.model.actuators import passive_torques
        from gaitfsr.model.backend import CASADI

        eps = self.smoothing.activation
        a_pos = 0.5 * (a + ca.sqrt(a * a + eps * eps))
        a_neg = a_pos - a
        t_pos = self._direction(phi, phid, self.params.flexion)
        t_neg = self._direction(phi, -phid, self.params.extension)
        return a_pos * t_pos - a_neg * t_neg + passive_torques(phi, phid, self.params, xp=CASADI)

    def activation_rate(self, u: Any, a: Any) -> Any:
        from gaitfsr.model.actuators import activation_rate
        from gaitfsr.model.backend import CASADI

        return activation_rate(u, a, self.params, xp=CASADI)

    def range_of_motion_rad(self) -> tuple[FloatArray, FloatArray]:
        return np.asarray(self.rom.lower_rad, dtype=float), np.asarray(self.rom.upper_rad)

    def max_joint_speed_rad_s(self) -> FloatArray:
        return np.asarray(self.rom.max_velocity_rad_s, dtype=float)


def body_model(
    body: BodyParameters, perturbation: Perturbation, formulation: FSRFormulation
) -> tuple[SwingDynamics, JointActuators]:
    """The seven-segment model (``gaitfsr.model``) behind the solver's protocols.

    With ``StanceHeel.BODY_MODEL`` the contact elements of Eq. A1-A2 are on; with the
    rigid heel they are off (the heel's unilateral support is then part of the NLP).
    """
    from gaitfsr.model import actuators as act
    from gaitfsr.model.dynamics import SwingModel

    params = act.actuator_parameters(body)
    contact = None
    if formulation.stance_heel is StanceHeel.BODY_MODEL:
        from gaitfsr.model import contact as con

        contact = con.contact_parameters(body)
    model = SwingModel(body, contact=contact, pivot_xy_m=perturbation.pivot_xy_m)
    rom = act.range_of_motion(body)
    source = f"{params.source}; range of motion: {rom.source}"
    return model, ModelActuators(params, rom, source)


# -- reach and pre-checks -----------------------------------------------------------


def reachable_range_nd(problem: FSRProblem) -> tuple[float, float]:
    """Smallest and largest x_nd a toe-off posture inside the problem's boxes allows.

    Two tiny NLPs over the initial segment angles (left toe on the ground, joint angles in
    the toe-off box and the range of motion, HAT within its tilt).
    """
    q = ca.SX.sym("q", NQ)
    pts = problem.dynamics.points(q=q, qd=ca.DM.zeros(NQ), base=ca.DM.zeros(6))
    x_nd = pts["com_minus_toe_lab"][0] / problem.body.foot_length_m
    phi = ca.mtimes(ca.DM(JOINT_MATRIX), q) + ca.DM(JOINT_OFFSET)
    jlo, jhi = problem.formulation.toe_off.angle_bounds()
    rlo, rhi = problem.actuators.range_of_motion_rad()
    g = ca.vertcat(phi, pts["heel_toe_bos"][1, 3], pts["heel_toe_bos"][1, 2])
    lbg = np.concatenate([np.maximum(jlo, rlo), [0.0, 0.0]])
    ubg = np.concatenate([np.minimum(jhi, rhi), [0.0, np.inf]])
    ocp = problem.build()
    assert ocp.x0_bounds is not None
    lbx, ubx = ocp.x0_bounds[0][:NQ], ocp.x0_bounds[1][:NQ]
    guess = problem.guess(-1.0).x[0, :NQ]
    ends = []
    for sign in (1.0, -1.0):
        solver = ca.nlpsol(
            "reach",
            "ipopt",
            {"x": q, "f": sign * x_nd, "g": g},
            {"ipopt": {"print_level": 0, "sb": "yes"}, "print_time": False},
        )
        out = call_interruptibly(
            solver, x0=np.clip(guess, lbx, ubx), lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg
        )
        if not solver.stats()["success"]:
            return (-math.inf, math.inf)  # cannot tell: let the swing problem decide
        ends.append(float(sign * out["f"]))
    return ends[0], ends[1]


def _gravity_reason(problem: FSRProblem) -> str | None:
    if problem.formulation.toe_reaction is not ReactionConstraint.HARD:
        return None
    reason = problem.perturbation.gravity_violation(problem.formulation.duration_bounds_s[1])
    if reason is None:
        return None
    return f"{reason}; pass toe_reaction=ReactionConstraint.SOFT (the thesis's penalty) to relax it"


# -- the sweep ----------------------------------------------------------------------


def _solve_point(
    nlp: PointNLP,
    problem: FSRProblem,
    x_nd: float,
    neighbour: CollocationSolution | None,
    guesses: bool = True,
    attempts: list[tuple[Any, CollocationSolution]] | None = None,
) -> tuple[FSRPoint, CollocationSolution | None]:
    """One point from its starts in turn: the neighbour's solution (within
    ``warm_start_max_iter``), then the heuristic guesses; the first that solves stands.

    A neighbour's start that used up its budget is resumed, from where it stopped, with
    the rest of ``max_iter`` when no other start solves: so the budget only reorders the
    starts, and a point the neighbour's start would have solved is not lost.

    With FATROP, a start it does not solve is solved by IPOPT from the same start with
    the same budget (the same NLP), before the next start; the message says so.
    ``attempts``, when given, receives each start and what ``nlp`` made of it.
    """
    budget = nlp.options.max_iter
    cap = min(nlp.options.warm_start_max_iter, budget)
    starts: list[tuple[Any, int]] = []
    if neighbour is not None:
        starts.append((neighbour, cap))
    if guesses or not starts:
        lo, hi = problem.formulation.duration_bounds_s
        for frac in (0.5, 0.2, 0.8):
            starts.append((problem.guess(x_nd, lo + frac * (hi - lo)), budget))
    total = 0.0
    cpu = 0.0
    iters = 0
    stalled: CollocationSolution | None = None
    note = ""
    fallback = nlp.reference if isinstance(nlp, StagewiseHermiteSimpson) else None
    unsolved: list[str] = []  # FATROP's statuses where IPOPT took over
    by_ipopt: list[CollocationSolution] = []

    def attempt(start: Any, max_iter: int) -> CollocationSolution:
        nonlocal total, cpu, iters
        sol = nlp.solve([x_nd], start, max_iter=max_iter)
        if attempts is not None:
            attempts.append((start, sol))
        total += sol.solve_time_s
        cpu += sol.solve_cpu_s
        iters += sol.iterations
        if fallback is not None and not sol.success:
            unsolved.append(sol.status)
            sol = fallback.solve([x_nd], start, max_iter=max_iter)
            by_ipopt.append(sol)
            total += sol.solve_time_s
            cpu += sol.solve_cpu_s
            iters += sol.iterations
        return sol

    solution: CollocationSolution | None = None
    verdict: CollocationSolution | None = None  # whose status a failed point reports
    for start, max_iter in starts:
        sol = attempt(start, max_iter)
        verdict = sol
        if sol.success:
            solution = sol
            break
        if max_iter < budget and sol.status == MAX_ITER_STATUS:
            stalled = sol
    if solution is None and stalled is not None:
        sol = attempt(stalled, budget - cap)
        if sol.success:
            solution = sol
            note = f" (the neighbour's start, resumed after {cap} iterations)"
    if solution is not None:
        if any(sol is solution for sol in by_ipopt):
            note += f"; solved by IPOPT (FATROP: {unsolved[-1]} from the same start)"
        report = nlp.constraint_report(solution)
        on_bounds = problem.active_toe_off_bounds(solution)
        if on_bounds:
            note += f"; on the toe-off bounds: {', '.join(on_bounds)}"
        return (
            FSRPoint(
                x_nd=x_nd,
                limit=problem.limit,
                status=PointStatus.SOLVED,
                message=solution.status + note,
                v_nd=_initial_v_nd(problem, solution),
                solve_time_s=total,
                iterations=iters,
                duration_s=solution.duration_s,
                max_defect=report.state_defect,
                trajectory=solution,
                cpu_time_s=cpu,
            ),
            solution,
        )
    assert verdict is not None
    status = PointStatus.INFEASIBLE if verdict.infeasible else PointStatus.FAILED
    n_starts = len(starts) + (stalled is not None)
    said = f"IPOPT: {verdict.status} (after {n_starts} starts)"
    if fallback is not None:
        said += f"; FATROP before it from each start: {', '.join(unsolved)}"
    return (
        FSRPoint(
            x_nd=x_nd,
            limit=problem.limit,
            status=status,
            message=said,
            solve_time_s=total,
            iterations=iters,
            cpu_time_s=cpu,
        ),
        None,
    )


#: Rounds of re-solving suspect points (a refined point can help its neighbour next round).
REFINE_ROUNDS = 6


def _refine_suspects(
    nlp: PointNLP,
    problem: FSRProblem,
    points: list[FSRPoint],
    solved: dict[float, CollocationSolution],
    tried: set[tuple[float, int]] | None = None,
) -> None:
    """Re-solve this limit's suspect points from their solved neighbours, in place.

    A point is replaced only by a solved, more extreme swing; its time and iterations
    include the extra solves either way, and its message says where the better start came
    from. Each (point, neighbour solution) pair is tried once; rounds stop when nothing
    improved. ``tried`` holds the pairs (``(x_nd, id(solution))``) already solved to an
    end: the same solver from the same start retraces the same iterations to the same
    answer, so the chain's own warm starts are not repeated.
    """
    tried = set() if tried is None else tried
    for _round in range(REFINE_ROUNDS):
        mine = sorted(
            (i for i, p in enumerate(points) if p.limit is problem.limit and p.v_nd is not None),
            key=lambda i: points[i].x_nd,
        )
        xs = [points[i].x_nd for i in mine]
        flags = suspect_points(xs, [float(points[i].v_nd or 0.0) for i in mine], problem.limit)
        improved = False
        for k in np.flatnonzero(flags):
            point = points[mine[k]]
            best: tuple[float, CollocationSolution, float] | None = None
            extra_s, extra_cpu, extra_iter = 0.0, 0.0, 0
            for j in (k - 1, k + 1):
                if not 0 <= j < len(mine) or xs[j] not in solved:
                    continue
                start = solved[xs[j]]
                if (point.x_nd, id(start)) in tried:
                    continue
                tried.add((point.x_nd, id(start)))
                sol = nlp.solve([point.x_nd], start)
                extra_s += sol.solve_time_s
                extra_cpu += sol.solve_cpu_s
                extra_iter += sol.iterations
                if not sol.success:
                    continue
                v = _initial_v_nd(problem, sol)
                current = float(point.v_nd or 0.0) if best is None else best[0]
                if more_extreme(v, current, problem.limit):
                    best = (v, sol, xs[j])
            if extra_iter == 0:
                continue
            changes: dict[str, Any] = {
                "solve_time_s": point.solve_time_s + extra_s,
                "cpu_time_s": point.cpu_time_s + extra_cpu,
                "iterations": point.iterations + extra_iter,
            }
            if best is None:
                changes["message"] = (
                    f"{point.message}; re-solved from a neighbour, not more extreme"
                )
            else:
                v, sol, source = best
                changes |= {
                    "v_nd": v,
                    "message": f"{sol.status}; refined: the start from x_nd = {source:g} "
                    f"was more extreme than {point.v_nd:.4f}",
                    "duration_s": sol.duration_s,
                    "max_defect": nlp.constraint_report(sol).state_defect,
                    "trajectory": sol,
                }
                solved[point.x_nd] = sol
                improved = True
            points[mine[k]] = replace(point, **changes)
        if not improved:
            return


def _initial_v_nd(problem: FSRProblem, sol: CollocationSolution) -> float:
    q0, qd0 = sol.x[0, :NQ], sol.x[0, NQ : 2 * NQ]
    base0 = np.asarray(ca.evalf(base_expression(problem.perturbation, 0.0)), dtype=float).ravel()
    out = problem.dynamics.points(q=q0, qd=qd0, base=base0)
    v = float(np.asarray(out["com_vel_minus_toe_lab"]).ravel()[0])
    return v / problem.velocity_scale_m_s


def solve_boundary_point(
    problem: FSRProblem,
    x_nd: float,
    n_intervals: int = DEFAULT_N_INTERVALS,
    options: SolverOptions | None = None,
    start: CollocationSolution | None = None,
    nlp: PointNLP | None = None,
) -> FSRPoint:
    """One boundary point (no reach pre-check): from ``start`` if given, else guesses."""
    solver = nlp or build_nlp(problem.build(), n_intervals, options)
    point, _ = _solve_point(solver, problem, float(x_nd), start)
    return point


def solve_boundary_point_seeded(
    problem: FSRProblem,
    x_nd: float,
    seed: CollocationSolution,
    n_intervals: int = DEFAULT_N_INTERVALS,
    options: SolverOptions | None = None,
    nlp: PointNLP | None = None,
) -> tuple[FSRPoint, str]:
    """One boundary point solved twice, keeping the more extreme swing: from ``seed`` (the
    solution of a related problem, e.g. the unperturbed one at the same x_nd and limit)
    and from the heuristic guesses, as a point without a neighbour is.

    The problem is not convex and the two starts can end up to 0.14 v_nd apart either way
    (docs/sweeps.md, "Anchors"), so neither replaces the other. Returns the point (time
    and iterations of both solves) and which start it came from: ``"seed"`` or
    ``"guesses"``. Where neither solves, the guesses' status and message stand.
    """
    solver = nlp or build_nlp(problem.build(), n_intervals, options)
    x = float(x_nd)
    seeded, _ = _solve_point(solver, problem, x, seed, guesses=False)
    guessed, _ = _solve_point(solver, problem, x, None)
    chosen, origin = guessed, "guesses"
    if seeded.status is PointStatus.SOLVED and seeded.v_nd is not None:
        if (
            guessed.status is not PointStatus.SOLVED
            or guessed.v_nd is None
            or more_extreme(seeded.v_nd, guessed.v_nd, problem.limit)
        ):
            chosen, origin = seeded, "seed"
    point = replace(
        chosen,
        solve_time_s=seeded.solve_time_s + guessed.solve_time_s,
        cpu_time_s=seeded.cpu_time_s + guessed.cpu_time_s,
        iterations=seeded.iterations + guessed.iterations,
    )
    return point, origin


ProgressCallback = Callable[[FSRPoint], None]


def compute_fsr(
    body: BodyParameters,
    perturbation: Perturbation,
    positions: Sequence[float] | FloatArray = DEFAULT_POSITIONS_ND,
    limits: Sequence[Limit] = (Limit.LOWER, Limit.UPPER),
    formulation: FSRFormulation | None = None,
    n_intervals: int = DEFAULT_N_INTERVALS,
    solver: SolverOptions | None = None,
    model: tuple[SwingDynamics, JointActuators] | None = None,
    progress: ProgressCallback | None = None,
    refine: bool = True,
    seed_anchors: bool = True,
    workers: int = 1,
) -> FSRResult:
    """Solve both FSR limits at every position and fit Eq. 3.5 (thesis §3.3.1).

    ``positions`` are x_nd values (foot lengths from the stance toe, glossary);
    ``model`` overrides the body model (any pair satisfying :mod:`gaitfsr.fsr.protocols`);
    ``progress`` is called after each point. Positions outside what a toe-off posture
    can reach, and perturbations whose downward acceleration exceeds g (with the hard
    reaction constraint), come back as ``infeasible`` points with the reason.
    ``refine``: re-solve each point that looks like a poorer local optimum than its
    neighbours (:func:`gaitfsr.fsr.audit.suspect_points`) from each solved neighbour, and
    keep the most extreme swing found (up to :data:`REFINE_ROUNDS` rounds; a smooth region
    costs nothing extra; in grids of three or four positions, interior points are judged by
    the chord of their neighbours).
    ``seed_anchors``: under a perturbation, the first position of each limit is solved
    both from the guesses and from the unperturbed problem's solution there (strict
    contact, same body), keeping the more extreme swing, as a sweep does
    (:func:`solve_boundary_point_seeded`; not with a custom ``model``).
    ``workers``: with 2, the two limits are solved in two processes at once (their chains
    are independent; the answers are the same as in one process). A custom ``model``
    always runs in this process.
    """
    form = formulation or FSRFormulation()
    xs = [float(v) for v in np.atleast_1d(np.asarray(positions, dtype=float))]
    if not xs or not all(math.isfinite(v) for v in xs):
        raise InputError(f"positions must be finite x_nd values, got {positions!r}")
    if len(set(xs)) != len(xs):
        raise InputError("positions must not repeat a value")
    lims = [Limit.parse(v) for v in limits]
    if not lims:
        raise InputError("limits must name at least one of 'lower', 'upper'")
    options = solver or SolverOptions()
    # a perturbed problem's first points also start from the unperturbed solution
    seeding = seed_anchors and model is None and perturbation.kind is not PerturbationKind.NONE
    if not (isinstance(workers, int) and workers >= 1):
        raise InputError(f"workers must be an integer >= 1, got {workers!r}")
    job = _LimitJob(body, perturbation, form, tuple(xs), n_intervals, options, seeding, refine)
    built = model if model is not None else body_model(body, perturbation, form)
    if workers > 1 and len(lims) > 1 and model is None:
        points = _limits_in_processes(job, lims, progress)
    else:
        points = [p for limit in lims for p in job.solve(limit, built, progress)]
    fits: dict[Limit, LimitFit | None] = {}
    partial = FSRResult(tuple(points), {}, {})
    for limit in lims:
        x, v = partial.solved(limit)
        fits[limit] = fit_region_limit(limit, x, v) if x.size >= 3 else None
    inputs = {
        "body": body.to_dict(),
        "normalization": body.normalization().to_dict(),
        "perturbation": perturbation.to_dict(),
        "positions_nd": xs,
        "limits": [v.value for v in lims],
        "formulation": form.to_dict(),
        "n_intervals": n_intervals,
        "refine": refine,
        "seed_anchors": seeding,
        "solver": {
            "tol": options.tol,
            "max_iter": options.max_iter,
            "jit": options.jit,
            "nlp_solver": options.nlp_solver,
        },
        "actuators": built[1].source,
        "toe_reaction": form.toe_reaction.value,
        "n_joints": N_JOINTS,
    }
    return FSRResult(tuple(points), fits, inputs)


@dataclass(frozen=True, slots=True)
class _LimitJob:
    """Everything one limit's chain of points depends on, besides the limit itself
    (picklable, so that a worker process can solve it)."""

    body: BodyParameters
    perturbation: Perturbation
    form: FSRFormulation
    xs: tuple[float, ...]
    n_intervals: int
    options: SolverOptions
    seeding: bool
    refine: bool

    def solve(
        self,
        limit: Limit,
        model: tuple[SwingDynamics, JointActuators] | None = None,
        progress: ProgressCallback | None = None,
    ) -> list[FSRPoint]:
        """One limit's points in sweep order: the chain, its seeded anchor, refinement."""
        body, perturbation, form, xs = self.body, self.perturbation, self.form, list(self.xs)
        n_intervals, options, seeding = self.n_intervals, self.options, self.seeding
        dyn, act = model if model is not None else body_model(body, perturbation, form)
        points: list[FSRPoint] = []
        problem = FSRProblem(body, perturbation, limit, dyn, act, form)
        reason = _gravity_reason(problem)
        reach = (-math.inf, math.inf) if reason else reachable_range_nd(problem)
        nlp = build_nlp(problem.build(), n_intervals, options)
        solved: dict[float, CollocationSolution] = {}
        tried: set[tuple[float, int]] = set()  # (x_nd, id(start)) solved to an end
        order = sweep_order(xs)
        seed: CollocationSolution | None = None
        if seeding and reason is None and reach[0] <= xs[order[0]] <= reach[1]:
            seed = _unperturbed_anchor(body, limit, form, xs[order[0]], n_intervals, options)
        for i in order:
            x_nd = xs[i]
            t0 = time.perf_counter()
            if reason is not None:
                point = FSRPoint(x_nd, limit, PointStatus.INFEASIBLE, reason)
            elif not (reach[0] <= x_nd <= reach[1]):
                point = FSRPoint(
                    x_nd,
                    limit,
                    PointStatus.INFEASIBLE,
                    f"x_nd = {x_nd:g} is outside [{reach[0]:.2f}, {reach[1]:.2f}], the COM "
                    "positions a toe-off posture within the posture box can reach",
                    solve_time_s=time.perf_counter() - t0,
                )
            else:
                # warm start from the nearest solved position (the sweep walks outward
                # on both sides, so the last solution may lie on the other side)
                near = min(solved, key=lambda v: abs(v - x_nd), default=None)
                start = solved[near] if near is not None else None
                if start is None and seed is not None:
                    point, origin = solve_boundary_point_seeded(problem, x_nd, seed, nlp=nlp)
                    point = replace(point, message=point.message + ANCHOR_NOTES[origin])
                    sol = point.trajectory if point.status is PointStatus.SOLVED else None
                    seed = None
                else:
                    attempts: list[tuple[Any, CollocationSolution]] = []
                    point, sol = _solve_point(nlp, problem, x_nd, start, attempts=attempts)
                    # a neighbour's start that ended short of its budget cap is one the
                    # refinement would only repeat
                    tried |= {
                        (x_nd, id(s0))
                        for s0, out in attempts
                        if s0 is start and out.status != MAX_ITER_STATUS
                    }
                if sol is not None:
                    solved[x_nd] = sol
            points.append(point)
            if progress is not None:
                progress(point)
        if self.refine:
            _refine_suspects(nlp, problem, points, solved, tried)
        return points


def _solve_limit_in_worker(job: _LimitJob, limit: Limit, queue: Any) -> list[FSRPoint]:
    """A worker process's share of :func:`compute_fsr`: one limit, each finished point
    reported on ``queue`` (without its trajectory) for the caller's progress bar."""

    def report(point: FSRPoint) -> None:
        queue.put(replace(point, trajectory=None))

    return job.solve(limit, progress=report)


def _limits_in_processes(
    job: _LimitJob, lims: list[Limit], progress: ProgressCallback | None
) -> list[FSRPoint]:
    """Each limit's chain in its own worker process; points in the order of ``lims``.

    One single-worker pool per limit, so that a worker that dies (a native crash, the
    out-of-memory killer) costs only its own unfinished points: those it had reported
    stand (without their trajectories), the rest come back ``failed`` with the reason,
    and the other limit's points are kept. The workers ignore Ctrl-C; on an interrupt here
    they are terminated (:mod:`gaitfsr.interrupts`) and nothing is returned."""
    import concurrent.futures as cf
    import contextlib
    import queue as queue_module
    from concurrent.futures.process import BrokenProcessPool

    from gaitfsr.fsr.executors import process_context

    context = process_context()
    reported: dict[Limit, list[FSRPoint]] = {limit: [] for limit in lims}
    with contextlib.ExitStack() as stack:
        done_points = stack.enter_context(context.Manager()).Queue()
        pools = [
            stack.enter_context(cf.ProcessPoolExecutor(1, context, initializer=ignore_sigint))
            for _ in lims
        ]
        futures = [
            pool.submit(_solve_limit_in_worker, job, limit, done_points)
            for pool, limit in zip(pools, lims, strict=True)
        ]
        pending = set(futures)

        def drain() -> None:
            while True:
                try:
                    point = done_points.get_nowait()
                except queue_module.Empty:
                    return
                reported[point.limit].append(point)
                if progress is not None:
                    progress(point)

        try:
            while pending:  # the last pass drains what a finished worker put before returning
                _, pending = cf.wait(pending, timeout=0.2)
                drain()
        except KeyboardInterrupt:
            for pool in pools:  # else leaving the pools would wait for both chains
                terminate_workers(pool)
            raise
        out: list[FSRPoint] = []
        for limit, future in zip(lims, futures, strict=True):
            try:
                out += future.result()
            except BrokenProcessPool as exc:
                out += _points_of_a_dead_worker(job, limit, reported[limit], exc)
        return out


def _points_of_a_dead_worker(
    job: _LimitJob, limit: Limit, finished: list[FSRPoint], exc: BaseException
) -> list[FSRPoint]:
    """A limit whose worker process died: its reported points, the others ``failed``."""
    done = {p.x_nd for p in finished}
    reason = (
        f"the worker process solving the {limit.value} limit died ({exc}); the points it "
        "had finished are kept. Rerun with workers=1 (--workers 1) to see the error"
    )
    warnings.warn(reason, RuntimeWarning, stacklevel=3)
    lost = [
        FSRPoint(float(x), limit, PointStatus.FAILED, reason)
        for x in (job.xs[i] for i in sweep_order(job.xs))
        if x not in done
    ]
    return finished + lost


#: What a perturbed region's first point says about its two starts (``points.csv`` too).
ANCHOR_NOTES = {
    "seed": "; first point: from the unperturbed solution (more extreme than from the guesses)",
    "guesses": "; first point: from the guesses (the unperturbed solution's start was not "
    "more extreme)",
}


def _unperturbed_anchor(
    body: BodyParameters,
    limit: Limit,
    form: FSRFormulation,
    x_nd: float,
    n_intervals: int,
    options: SolverOptions,
) -> CollocationSolution | None:
    """The unperturbed, strict-contact solution at ``x_nd``: the seed of a perturbed
    problem's first point (None where it does not solve)."""
    strict = form.with_(toe_reaction=ReactionConstraint.HARD)
    dyn, act = body_model(body, NO_PERTURBATION, strict)
    problem = FSRProblem(body, NO_PERTURBATION, limit, dyn, act, strict)
    point = solve_boundary_point(problem, x_nd, n_intervals, options)
    return point.trajectory if point.status is PointStatus.SOLVED else None


@dataclass(frozen=True, slots=True)
class ReplayReport:
    """Open-loop replay of a solution's controls by forward integration.

    ``max_angle_error_rad``: largest |q_replayed - q_collocated| over the swing and the
    segments; ``final_v_nd_error``: COM velocity error (v_nd) at the end.
    """

    max_angle_error_rad: float
    final_v_nd_error: float
    n_steps: int
    error_by_segment_rad: tuple[float, ...] = ()


def replay_open_loop(
    problem: FSRProblem,
    solution: CollocationSolution,
    rtol: float = 1e-8,
    heel_stiffness_n_m: float = 1e6,
    horizon_s: float | None = None,
) -> ReplayReport:
    """Integrate the body model forward (implicit Radau, fine steps) from the solution's
    initial state under its excitations (Hermite-Simpson interpolant), and compare with
    the collocated trajectory.

    The forward dynamics are the same implicit equations solved for ``qdd``
    (``M qdd = -r(q, qd, 0, ...)``). A rigid heel cannot be replayed open loop (its force
    is whatever holds the heel on the ground), so the replay gives the stance heel a
    stiff unilateral spring-damper (``heel_stiffness_n_m``, critically damped for the
    body mass): contact on, penetration ~ weight / stiffness. ``horizon_s`` replays only
    the start of the swing (None: all of it); ``final_v_nd_error`` is then at the horizon.
    """
    from scipy.integrate import solve_ivp

    x, _, u, t, _ = problem._symbols()
    qd_sym = x[NQ : 2 * NQ]
    zero_qdd = ca.SX.zeros(NQ)
    probe = problem._parts(x, zero_qdd, u, t)
    heel_y = probe["heel_toe"][1, 0]
    heel_vy = ca.mtimes(ca.jacobian(heel_y, x[:NQ]), qd_sym)
    damping = 2.0 * math.sqrt(heel_stiffness_n_m * problem.dynamics.total_mass_kg)
    width = 1e-4
    press = _softplus(-heel_y, width)
    gate = 0.5 * (1 - ca.tanh(heel_y / width))
    heel_force = ca.fmax(heel_stiffness_n_m * press - damping * heel_vy * gate, 0.0)
    u_spring = ca.vertcat(u[:N_JOINTS], heel_force / problem.weight_n)
    if not problem.uses_heel_force:
        u_spring = u
    parts = problem._parts(x, zero_qdd, u_spring, t)
    qdd_sym = ca.SX.sym("qdd", NQ)
    full = problem._parts(x, qdd_sym, u_spring, t)
    mass = ca.jacobian(full["residual"], qdd_sym)
    qdd = -ca.solve(mass, parts["residual"])
    rate = problem.actuators.activation_rate(u[:N_JOINTS], x[2 * NQ :])
    xdot = ca.vertcat(qd_sym, qdd, rate)
    rhs = ca.Function("replay_rhs", [t, x, u], [xdot])
    jac = ca.Function("replay_jac", [t, x, u], [ca.jacobian(xdot, x)])

    def f(time_s: float, state: FloatArray) -> FloatArray:
        _, ctrl = solution.sample(time_s)
        return np.asarray(rhs(time_s, state, ctrl[0]), dtype=float).ravel()

    def jf(time_s: float, state: FloatArray) -> FloatArray:
        _, ctrl = solution.sample(time_s)
        return np.asarray(jac(time_s, state, ctrl[0]), dtype=float)

    end = solution.duration_s if horizon_s is None else min(horizon_s, solution.duration_s)
    t_eval = solution.time_s[solution.time_s <= end + 1e-12]
    out = solve_ivp(
        f,
        (0.0, float(t_eval[-1])),
        solution.x[0],
        method="Radau",
        jac=jf,
        rtol=rtol,
        atol=rtol * 1e-2,
        t_eval=t_eval,
        max_step=solution.duration_s / (4 * solution.n_intervals),
    )
    replayed = out.y.T
    seg_err = np.max(np.abs(replayed[:, :NQ] - solution.x[: replayed.shape[0], :NQ]), axis=0)
    err = float(np.max(seg_err))
    pts = problem.dynamics.points
    base_t = np.asarray(
        ca.evalf(ca.substitute(base_expression(problem.perturbation, t), t, float(out.t[-1]))),
        dtype=float,
    ).ravel()

    def v_end(state: FloatArray) -> float:
        o = pts(q=state[:NQ], qd=state[NQ : 2 * NQ], base=base_t)
        return float(np.asarray(o["com_vel_minus_toe_lab"]).ravel()[0])

    last = replayed.shape[0] - 1
    dv = abs(v_end(replayed[last]) - v_end(solution.x[last])) / problem.velocity_scale_m_s
    return ReplayReport(err, dv, int(out.t.size), tuple(float(e) for e in seg_err))
