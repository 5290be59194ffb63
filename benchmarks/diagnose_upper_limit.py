"""Why a real toe-off state lies above its subject's computed upper limit (issue 14).

Usage: ``python -m benchmarks.diagnose_upper_limit [RECORDING ...]`` (names under
``../shared/data``; default: the two recordings whose steps start outside their FSR), or
``--sensitivity [RECORDING ...] [--only NAME ...]``: the same point with one choice
changed at a time (trunk limits, swing-duration bounds, the recording's own swing times).
docs/fsr.md, "The upper limit at a real toe-off", gives the figures.

For each recording: the per-step toe-off states (x_nd, v_nd) as ``assess`` computes them,
checked against the glossary's definition recomputed from the step's own COM and toe
tracks; the subject's upper-limit boundary point solved at the mean toe-off x_nd with the
trial's own measured toe-off state (the formulation ``assess --fsr subject`` uses); and
what is active at that optimum: toe-off bounds, HAT tilt and rate bounds, friction cone,
torque (activation) limits, range of motion, joint speeds, the swing-duration bounds and
the terminal inequalities. Also the Eq. 3.5 fit's value at the same x beside the solved
point (the cached subject FSR's points).
"""

from __future__ import annotations

import math
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from gaitfsr.fsr.ocp.problem import NQ, FSRFormulation, FSRProblem, Limit, StanceHeel
from gaitfsr.model.indices import N_JOINTS, Joint, Segment

ROOT = Path(__file__).resolve().parents[1]
SHARED = ROOT.parent / "shared" / "data"
DEFAULT = ("overground/PiG_Motion-FlatFoot-Full.c3d", "overground/walkNorm_NP1004a05.c3d")
#: A constraint counts as active within this much of its bound (its own units).
ACTIVE_TOL = 1e-4


def _rows_path(problem: FSRProblem) -> list[str]:
    """Labels of the path rows, in the order ``FSRProblem.build`` writes them."""
    form = problem.formulation
    rows = ["swing heel height", "swing toe height", "stance toe normal reaction"]
    if form.friction_coefficient is not None:
        rows += ["friction cone (backward)", "friction cone (forward)"]
    if form.stance_heel is StanceHeel.RIGID:
        rows += ["stance heel height", "stance heel complementarity"]
    for j in Joint:
        name = j.name.lower().replace("_", " ")
        rows += [f"{name} range of motion", f"{name} speed limit"]
    return rows


def _rows_boundary(problem: FSRProblem, n_toe_off_rows: int) -> list[str]:
    form = problem.formulation
    rows = [
        "x_nd (equality)",
        "swing toe on ground at start (equality)",
        "swing heel on ground at end (equality)",
        "swing heel ahead of stance toe (term 9)",
    ]
    rest = form.terminal_rest.value
    rows += {
        "com-horizontal": ["COM horizontal rest (term 2)"],
        "com-velocity": ["COM horizontal rest (term 2)", "COM vertical rest"],
        "all-velocities": [f"segment {s.name.lower()} rest" for s in Segment],
    }[rest]
    rows.append(
        "COM ahead of stance heel (term 7)"
        if problem.limit is Limit.LOWER
        else "COM behind stance toe (term 7)"
    )
    rows += [f"toe-off box row {k}" for k in range(n_toe_off_rows)]
    if form.initial_com_vertical_speed_max_m_s is not None:
        rows.append("initial COM vertical speed")
    if form.initial_hat_rate_max_rad_s is not None:
        rows.append("initial HAT rate")
    rows.append("HAT COM height change (term 10)")
    return rows


def active_constraints(problem: FSRProblem, sol: Any) -> list[str]:
    """Every inequality of the point's NLP that its optimum sits on (within ACTIVE_TOL)."""
    ocp = problem.build()
    found: list[str] = []
    assert ocp.path is not None and ocp.path_bounds is not None
    labels = _rows_path(problem)
    lo, hi = ocp.path_bounds
    z = sol.z if sol.z is not None else sol.xdot[:, NQ : 2 * NQ]
    hits: dict[str, list[float]] = {}
    for k in range(sol.x.shape[0]):
        g = np.asarray(
            ocp.path(sol.x[k], z[k], sol.u[k], sol.time_s[k], sol.p), dtype=float
        ).ravel()
        for i, lab in enumerate(labels):
            if lab == "stance heel complementarity":
                continue  # active whenever the heel is down (by design)
            for side, bound in (("lower", lo[i]), ("upper", hi[i])):
                if math.isfinite(bound) and abs(g[i] - bound) <= ACTIVE_TOL * max(1, abs(bound)):
                    hits.setdefault(f"{lab} ({side})", []).append(float(sol.time_s[k]))
    for lab, ts in hits.items():
        found.append(f"path: {lab} at {len(ts)} nodes, t = {min(ts):.3f}-{max(ts):.3f} s")
    # activations: the torque limits (Eq. 3.1: |a| <= 1 is full strength)
    a = sol.x[:, 2 * NQ :]
    for j in Joint:
        n_sat = int(np.sum(np.abs(a[:, j]) >= 1.0 - 1e-3))
        if n_sat:
            found.append(f"torque limit: {j.name.lower()} activation at |a| = 1 at {n_sat} nodes")
    exc = sol.u[:, :N_JOINTS]
    for j in Joint:
        n_sat = int(np.sum(np.abs(exc[:, j]) >= 1.0 - 1e-3))
        if n_sat:
            found.append(f"excitation bound: {j.name.lower()} at {n_sat} nodes")
    # boundary rows
    assert ocp.boundary is not None and ocp.boundary_bounds is not None
    gb = np.asarray(ocp.boundary(sol.x[0], sol.x[-1], sol.duration_s, sol.p), dtype=float).ravel()
    blo, bhi = ocp.boundary_bounds
    n_fixed = len(_rows_boundary(problem, 0))
    blabels = _rows_boundary(problem, gb.size - n_fixed)
    for i, lab in enumerate(blabels):
        if "equality" in lab or "rest" in lab or "toe-off box" in lab:
            continue  # equalities, and the toe-off box named by active_toe_off_bounds
        for side, bound in (("lower", blo[i]), ("upper", bhi[i])):
            if math.isfinite(bound) and abs(gb[i] - bound) <= ACTIVE_TOL * max(1, abs(bound)):
                found.append(f"boundary: {lab} ({side}), value {gb[i]:.4g}")
    # the initial segment-angle box (HAT tilt, stance-foot rise) and the state box
    assert ocp.x0_bounds is not None
    x0lo, x0hi = ocp.x0_bounds
    for s in Segment:
        for side, bound in (("lower", x0lo[s]), ("upper", x0hi[s])):
            if math.isfinite(bound) and abs(sol.x[0, s] - bound) <= ACTIVE_TOL:
                found.append(f"initial {s.name.lower()} angle box ({side}) {bound:.4f} rad")
    hat = int(Segment.HAT)
    xlo, xhi = ocp.x_bounds
    n_tilt = int(
        np.sum((sol.x[:, hat] <= xlo[hat] + ACTIVE_TOL) | (sol.x[:, hat] >= xhi[hat] - ACTIVE_TOL))
    )
    if n_tilt:
        found.append(f"HAT tilt bound during the swing at {n_tilt} nodes")
    d_lo, d_hi = problem.formulation.duration_bounds_s
    if abs(sol.duration_s - d_lo) <= 1e-3 or abs(sol.duration_s - d_hi) <= 1e-3:
        found.append(f"swing duration at its bound: {sol.duration_s:.3f} s in [{d_lo}, {d_hi}]")
    found += [f"toe-off bound: {b}" for b in problem.active_toe_off_bounds(sol)]
    return found


def glossary_check(trial: Any, states: Any) -> tuple[float, float, float]:
    """The steps' toe-off (x_nd, v_nd) against the glossary's definition recomputed here:
    x = (COM - standing toe) along the progression direction, over FL; v = its time
    derivative, over sqrt(g H). Returns the largest |diff| of x_nd and of v_nd at the
    step's first sample, and the largest |diff| of v_nd against the value interpolated
    at the exact toe-off time (the first sample lies up to one frame after it)."""
    from gaitfsr.mocap.steps import trial_kinematics
    from gaitfsr.units import G

    kin = trial_kinematics(trial)
    norm = states.normalization
    t = kin.time_s
    dx = dv = dv_exact = 0.0
    for st in states.steps:
        if not st.valid:
            continue
        toe = kin.toe_m[st.stance_side.value]
        x = (kin.com_m - toe) @ kin.forward
        v = np.gradient(x, t)
        k = int(np.searchsorted(t, st.time_s[0]))
        dx = max(dx, abs(x[k] / norm.foot_length_m - st.x_nd[0]))
        dv = max(dv, abs(v[k] / math.sqrt(G * norm.body_height_m) - st.v_nd[0]))
        v_to = float(np.interp(st.toe_off_time_s, t, v)) / math.sqrt(G * norm.body_height_m)
        dv_exact = max(dv_exact, abs(v_to - st.v_nd[0]))
    return dx, dv, dv_exact


def diagnose(
    rec: str, formulation: FSRFormulation | None = None, verbose: bool = True
) -> dict[str, Any]:
    import json

    from gaitfsr.fsr.ocp.collocation import HermiteSimpson, SolverOptions
    from gaitfsr.fsr.points.body_model import body_model
    from gaitfsr.fsr.points.policy import DEFAULT_N_INTERVALS, _initial_v_nd, _solve_point
    from gaitfsr.fsr.published.fit import fit_region_limit
    from gaitfsr.mocap.steps import step_states
    from gaitfsr.model.anthropometry import winter
    from gaitfsr.model.perturbation import NO_PERTURBATION
    from gaitfsr.pipeline.assess import _read, measure_trials_toe_off, steps_toe_offs
    from gaitfsr.pipeline.subject_fsr import _cache_dir

    path = SHARED / rec
    trial, _ = _read(path, None, None)
    states = step_states(trial, height_m=trial.subject.height_m)
    valid = [s for s in states.steps if s.valid]
    tos = np.array([s.toe_off_state for s in valid])
    state, notes = measure_trials_toe_off([trial], events=[steps_toe_offs(states)])
    assert state is not None, notes
    height, mass = trial.subject.height_m, trial.subject.mass_kg
    assert height is not None and mass is not None
    body = winter(height, mass, "young-male")
    form = (formulation or FSRFormulation()).with_(toe_off=state)
    print(f"\n== {path.name}: {height} m, {mass} kg, FL {states.normalization.foot_length_m:.3f} m")
    print(f"   toe-off states (x_nd, v_nd): {np.round(tos, 3).tolist()}")
    dx, dv, dv_exact = glossary_check(trial, states)
    print(
        f"   glossary recompute: largest |diff| x_nd {dx:.2e}, v_nd {dv:.2e}; v_nd at the "
        f"exact toe-off time vs first sample {dv_exact:.4f} (rate {trial.rate_hz:g} Hz)"
    )
    print(f"   measured box: {state.source}")
    for j in Joint:
        rb = state.rate_bounds()
        print(
            f"   {j.name.lower():12s} angle {math.degrees(state.joint_angles_rad[j]):7.1f} "
            f"+/- {math.degrees(state.angle_tolerance_rad[j]):6.1f} deg; rate "
            f"{state.joint_rates_rad_s[j] if state.joint_rates_rad_s else math.nan:6.2f} +/- "
            f"{(rb[1][j] - rb[0][j]) / 2 if rb else math.nan:5.2f} rad/s"
        )
    x_to = float(np.mean(tos[:, 0]))
    model = body_model(body, NO_PERTURBATION, form)
    problem = FSRProblem(body, NO_PERTURBATION, Limit.UPPER, *model, formulation=form)
    nlp = HermiteSimpson(problem.build(), DEFAULT_N_INTERVALS, SolverOptions())
    point, sol = _solve_point(nlp, problem, x_to, None)
    print(f"   upper limit solved at x_nd {x_to:.3f}: v_nd {point.v_nd}, {point.message}")
    out: dict[str, Any] = {"x_nd": x_to, "v_nd_upper": point.v_nd, "toe_offs": tos.tolist()}
    if sol is not None and verbose:
        print(f"   duration {sol.duration_s:.3f} s, v0 check {_initial_v_nd(problem, sol):.4f}")
        for line in active_constraints(problem, sol):
            print(f"   ACTIVE {line}")
        q0 = sol.x[0]
        lean_deg = math.degrees(q0[Segment.HAT] - math.pi / 2)
        print(
            f"   initial HAT angle from vertical {lean_deg:.2f} deg, "
            f"HAT rate {q0[NQ + Segment.HAT]:.3f} rad/s"
        )
    # the cached subject FSR's fit at the same x (the region assess uses)
    import hashlib

    from gaitfsr.jsonio import to_json
    from gaitfsr.pipeline.subject_fsr import subject_fsr_key

    key = subject_fsr_key(body.to_dict(), NO_PERTURBATION, form, state)
    cache = _cache_dir() / f"{hashlib.sha256(to_json(key).encode()).hexdigest()[:20]}.json"
    if cache.is_file() and verbose:
        pts = np.asarray(json.loads(cache.read_text())["points"]["upper"], dtype=float)
        fit = fit_region_limit(Limit.UPPER, pts[:, 0], pts[:, 1])
        for x, v in pts:
            print(f"   cached upper point x_nd {x:6.2f}: solved {v:.4f}, fit {float(fit(x)):.4f}")
        print(f"   fit at the toe-off x_nd {x_to:.3f}: {float(fit(x_to)):.4f}")
    return out


def main(argv: list[str]) -> int:
    import os

    os.environ.setdefault("GAITFSR_CACHE_DIR", str(ROOT / "benchmarks" / "out" / "subject-fsr"))
    if argv[:1] == ["--sensitivity"]:
        # --sensitivity [RECORDING ...] [--only NAME ...]
        rest = argv[1:]
        only = rest[rest.index("--only") + 1 :] if "--only" in rest else []
        recs = rest[: rest.index("--only")] if "--only" in rest else rest
        for rec in recs or DEFAULT:
            sensitivity(rec, only)
        return 0
    for rec in argv or DEFAULT:
        diagnose(rec)
    return 0


def own_swing_window_s(rec: str) -> tuple[float, float]:
    """The recording's own swing times (toe-off to heel strike of the valid steps):
    mean +/- 2 SD, s."""
    from gaitfsr.mocap.steps import step_states
    from gaitfsr.pipeline.assess import _read

    trial, _ = _read(SHARED / rec, None, None)
    states = step_states(trial, height_m=trial.subject.height_m)
    swing = np.array([s.heel_strike_time_s - s.toe_off_time_s for s in states.steps if s.valid])
    mean, sd = float(np.mean(swing)), float(np.std(swing, ddof=1))
    return max(0.05, mean - 2 * sd), mean + 2 * sd


def sensitivity(rec: str, which: Sequence[str] = ()) -> None:
    """The upper limit at the mean toe-off x_nd with one choice changed at a time
    (``which``: the variants' names to run; all when empty)."""
    base = FSRFormulation()
    window = own_swing_window_s(rec)
    variants = {
        "as assess": {},
        "HAT rate free": {"initial_hat_rate_max_rad_s": None},
        "HAT rate <= 1 rad/s": {"initial_hat_rate_max_rad_s": 1.0},
        "HAT tilt <= 15 deg": {"hat_tilt_max_rad": math.radians(15.0)},
        "swing <= 1.2 s": {"duration_bounds_s": (0.3, 1.2)},
        "swing 0.3-0.5 s": {"duration_bounds_s": (0.3, 0.5)},
        f"own swing window {window[0]:.2f}-{window[1]:.2f} s": {"duration_bounds_s": window},
    }
    for name, change in variants.items():
        if which and not any(name.startswith(w) for w in which):
            continue
        print(f"-- {name}")
        diagnose(rec, base.with_(**change), verbose=False)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
