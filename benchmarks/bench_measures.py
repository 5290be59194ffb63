"""All stability measures of a 100-step trial at 100 Hz, and the exact distance against a
naive reference, same run.

- ``trial measures``: :func:`compute_trial_measures` on 100 steps of ~0.55 s at 100 Hz
  (ExFSR M_L/M_U with exact distances, toe-off inclusion, XCOM b_min, GCT/SPP
  variability). Target: well under 50 ms.
- ``exact distance``: the vectorized closed-form cubic roots of ``gaitfsr.fsr.published.limits``
  against a naive per-sample reference (numpy's companion-matrix ``np.roots`` for each
  sample), both giving M_L and M_U of the same trial; the two must agree.
"""

from __future__ import annotations

import math

import numpy as np

from benchmarks.common import Result, best_of
from gaitfsr.fsr.published.limits import PolynomialLimit
from gaitfsr.fsr.published.tables import fsr_limits
from gaitfsr.measures.exfsr import exfsr_measures
from gaitfsr.measures.trial_measures import compute_trial_measures
from gaitfsr.mocap.states import Side, StepState, StepStates
from gaitfsr.model.perturbation import PerturbationKind
from gaitfsr.model.perturbation_condition import PerturbationCondition
from gaitfsr.units import Normalization

N_STEPS = 100
RATE_HZ = 100.0
CONDITION = PerturbationCondition(PerturbationKind.VERTICAL, 1.0, amplitude_m=0.01)


def synthetic_trial(n_steps: int = N_STEPS, rate_hz: float = RATE_HZ, seed: int = 7) -> StepStates:
    rng = np.random.default_rng(seed)
    steps, t0 = [], 0.0
    for n in range(n_steps):
        k = round(rng.uniform(0.5, 0.6) * rate_hz) + 1
        s = np.linspace(0.0, 1.0, k)
        t = t0 + np.arange(k) / rate_hz
        gap = rng.uniform(0.8, 1.2)
        steps.append(
            StepState(
                index=n,
                stance_side=Side.RIGHT if n % 2 == 0 else Side.LEFT,
                time_s=t,
                x_nd=-1.2 + 1.8 * s + 0.05 * rng.standard_normal(),
                v_nd=0.2 + 0.03 * np.sin(2 * np.pi * s) + 0.03 * rng.standard_normal(),
                bos_front_nd=np.where(s < 0.7, 0.0, gap + 1.0),
                toe_off_time_s=float(t[0]),
                heel_strike_time_s=float(t[0] + 0.7 * (t[-1] - t[0])),
                end_time_s=float(t[-1]),
                gap_nd=gap,
                condition=CONDITION,
            )
        )
        t0 = float(t[-1])
    return StepStates(tuple(steps), Normalization(1.8, 0.27), 0.95, source="synthetic")


def _naive_distance(curve: PolynomialLimit, p: float, q: float) -> float:
    a, b, c = curve.coefficients
    cubic = [2 * a * a, 3 * a * b, b * b + 2 * a * (c - q) + 1, b * (c - q) - p]
    roots = [r.real for r in np.roots(cubic) if abs(r.imag) < 1e-9]
    return min(math.hypot(x - p, (a * x + b) * x + c - q) for x in roots)


def _naive_margins(states: StepStates) -> tuple[np.ndarray, np.ndarray]:
    lim = fsr_limits("vertical", 1.0, amplitude_m=0.01)
    assert isinstance(lim.lower, PolynomialLimit) and isinstance(lim.upper, PolynomialLimit)
    m_lo, m_up = [], []
    for step in states.steps:
        upper = lim.upper.shifted(step.gap_nd + 1.0)
        lo, up = math.inf, math.inf
        for p, q in zip(step.x_nd.tolist(), step.v_nd.tolist(), strict=True):
            s_lo = math.copysign(_naive_distance(lim.lower, p, q), q - float(lim.lower.value(p)))
            s_up = math.copysign(_naive_distance(upper, p, q), float(upper.value(p)) - q)
            lo, up = min(lo, s_lo), min(up, s_up)
        m_lo.append(lo)
        m_up.append(up)
    return np.array(m_lo), np.array(m_up)


def run() -> list[Result]:
    states = synthetic_trial()
    n_samples = sum(s.time_s.size for s in states.steps)
    lim = fsr_limits("vertical", 1.0, amplitude_m=0.01)
    compute_trial_measures(states)  # warm-up (table loading, imports)
    t_all = best_of(lambda: compute_trial_measures(states), repeats=5)
    t_fast = best_of(lambda: exfsr_measures(states, lim), repeats=5)
    t_naive = best_of(lambda: _naive_margins(states), repeats=1)
    fast = exfsr_measures(states, lim)
    naive_lo, naive_up = _naive_margins(states)
    err = max(
        float(np.max(np.abs(fast.m_lower - naive_lo))),
        float(np.max(np.abs(fast.m_upper - naive_up))),
    )
    print(
        f"bench_measures: {N_STEPS} steps, {n_samples} samples; all measures "
        f"{1e3 * t_all:.2f} ms; M_L/M_U exact vectorized {1e3 * t_fast:.2f} ms vs naive "
        f"per-sample np.roots {1e3 * t_naive:.1f} ms (speed-up {t_naive / t_fast:.0f}x, "
        f"max |difference| {err:.1e})"
    )
    if err > 1e-9:
        raise AssertionError(f"vectorized and naive M_L/M_U differ by {err:g}")
    return [
        Result("all measures, 100-step trial at 100 Hz", 1e3 * t_all, "ms", 50.0, False),
        Result(
            "ExFSR M_L/M_U exact distance, vectorized",
            1e3 * t_fast,
            "ms",
            50.0,
            False,
            reference=1e3 * t_naive,
            reference_name="naive per-sample np.roots",
        ),
    ]
