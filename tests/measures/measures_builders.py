"""Builders of synthetic step states for the measures tests (imported, not a test)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from gaitfsr.mocap.states import Side, StepState, StepStates
from gaitfsr.model.perturbation_condition import PerturbationCondition
from gaitfsr.units import Normalization


def make_step(
    index: int,
    x_nd: Sequence[float] | np.ndarray,
    v_nd: Sequence[float] | np.ndarray,
    *,
    t0_s: float = 0.0,
    rate_hz: float = 100.0,
    gap_nd: float = 0.3,
    bos_front_nd: Sequence[float] | np.ndarray | None = None,
    condition: PerturbationCondition | None = None,
    heel_strike_fraction: float = 0.7,
) -> StepState:
    x = np.asarray(x_nd, dtype=float)
    v = np.asarray(v_nd, dtype=float)
    t = t0_s + np.arange(x.size) / rate_hz
    bos = np.zeros_like(x) if bos_front_nd is None else np.asarray(bos_front_nd, dtype=float)
    hs = t0_s + heel_strike_fraction * (x.size - 1) / rate_hz
    return StepState(
        index=index,
        stance_side=Side.RIGHT if index % 2 == 0 else Side.LEFT,
        time_s=t,
        x_nd=x,
        v_nd=v,
        bos_front_nd=bos,
        toe_off_time_s=float(t[0]),
        heel_strike_time_s=float(hs),
        end_time_s=float(t[-1]),
        gap_nd=gap_nd,
        condition=condition or PerturbationCondition(),
    )


def make_states(
    steps: Sequence[StepState],
    *,
    height_m: float = 1.8,
    foot_length_m: float = 0.27,
    leg_length_m: float = 0.95,
) -> StepStates:
    return StepStates(tuple(steps), Normalization(height_m, foot_length_m), leg_length_m)


def walking_trial(n_steps: int = 20, rate_hz: float = 100.0, seed: int = 1) -> StepStates:
    """Steps of plausible shape: COM from behind the standing toe to past it."""
    rng = np.random.default_rng(seed)
    steps = []
    t0 = 0.0
    for n in range(n_steps):
        duration = rng.uniform(0.5, 0.6)
        k = round(duration * rate_hz) + 1
        s = np.linspace(0.0, 1.0, k)
        x = -1.2 + 1.8 * s + 0.05 * rng.standard_normal()
        v = 0.2 + 0.03 * np.sin(2 * np.pi * s) + 0.03 * rng.standard_normal()
        gap = rng.uniform(0.8, 1.2)
        bos = np.where(s < 0.7, 0.0, gap + 1.0)
        steps.append(make_step(n, x, v, t0_s=t0, rate_hz=rate_hz, gap_nd=gap, bos_front_nd=bos))
        t0 += (k - 1) / rate_hz
    return make_states(steps)
