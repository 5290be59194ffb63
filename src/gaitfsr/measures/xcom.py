"""Extrapolated COM and the margin of stability (thesis Eq. 2.9-2.11 and Eq. 4.1).

    XCOM = P_COM + V_COM / omega0,  omega0 = sqrt(g / l)        (Eq. 2.9 / 4.1)
    b    = BOS - XCOM                                           (Eq. 2.10)
    b_tau = b / V_COM                                           (Eq. 2.11)

along the walking direction, with l the trochanteric (leg) length and BOS the most
anterior toe point in contact (glossary). Positions and velocities are relative to the
standing toe, as in :class:`~gaitfsr.mocap.states.StepState`: on a treadmill or a
moving platform the inverted pendulum of Hof et al. pivots on the foot, which moves
with the belt, so the COM velocity that extrapolates toward the BOS boundary is the one
relative to the foot, not to the lab (docs/measures.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from gaitfsr.errors import InputError, require_finite_positive
from gaitfsr.mocap.states import (
    ExcludedStep,
    StepState,
    StepStates,
    segment_min,
    split_usable,
)
from gaitfsr.types import FloatArray
from gaitfsr.units import G, Normalization

#: Greater-trochanter height as a fraction of body height (Winter 2009, Fig. 4.1).
TROCHANTER_HEIGHT_FRACTION = 0.530


def leg_length_from_height_m(height_m: float) -> float:
    """Trochanteric length estimated as 0.530 x body height (Winter 2009, Fig. 4.1)."""
    return TROCHANTER_HEIGHT_FRACTION * require_finite_positive("height_m", height_m, "m")


def omega0_rad_s(leg_length_m: float, gravity_m_s2: float = G) -> float:
    """omega0 = sqrt(g / l) of the inverted pendulum (Eq. 2.9 / 4.1), 1/s."""
    l_m = require_finite_positive("leg_length_m", leg_length_m, "m")
    g = require_finite_positive("gravity_m_s2", gravity_m_s2, "m/s^2")
    return math.sqrt(g / l_m)


def extrapolated_com_m(x_m: npt.ArrayLike, v_m_s: npt.ArrayLike, omega0: float) -> FloatArray:
    """XCOM = x + v / omega0 (Eq. 2.9), same frame and shape as ``x_m``."""
    return np.asarray(np.asarray(x_m, dtype=float) + np.asarray(v_m_s, dtype=float) / omega0)


def margin_of_stability_m(bos_m: npt.ArrayLike, xcom_m: npt.ArrayLike) -> FloatArray:
    """b = BOS - XCOM (Eq. 2.10): positive while the XCOM is behind the boundary."""
    return np.asarray(np.asarray(bos_m, dtype=float) - np.asarray(xcom_m, dtype=float))


def time_to_boundary_s(b_m: npt.ArrayLike, v_m_s: npt.ArrayLike) -> FloatArray:
    """b_tau = b / V_COM (Eq. 2.11), s; NaN where the COM does not move forward (v <= 0)."""
    b = np.asarray(b_m, dtype=float)
    v = np.asarray(v_m_s, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.asarray(np.where(v > 0.0, b / np.where(v > 0.0, v, 1.0), np.nan))


def step_margin_m(step: StepState, normalization: Normalization, leg_length_m: float) -> FloatArray:
    """b(t) of one step in metres, ``(n_samples,)`` (Eq. 2.9-2.10)."""
    w0 = omega0_rad_s(leg_length_m, normalization.gravity_m_s2)
    x_m = normalization.position_from_nd(step.x_nd)
    v_m_s = normalization.velocity_from_nd(step.v_nd)
    bos_m = normalization.position_from_nd(step.bos_front_nd)
    return margin_of_stability_m(bos_m, extrapolated_com_m(x_m, v_m_s, w0))


@dataclass(frozen=True, slots=True, eq=False)
class XCOMMeasures:
    """b_min per step and the trial's b_min,avg (§4.3.3), b_tau at each step's b_min.

    Arrays are ``(n_evaluated,)`` in the order of ``step_index``; ``b_min_nd`` is
    b_min / FL.
    """

    step_index: tuple[int, ...]
    b_min_m: FloatArray
    b_min_time_s: FloatArray
    b_tau_at_min_s: FloatArray
    foot_length_m: float
    excluded: tuple[ExcludedStep, ...]

    @property
    def b_min_nd(self) -> FloatArray:
        return np.asarray(self.b_min_m / self.foot_length_m)

    @property
    def b_min_avg_m(self) -> float:
        """b_min,avg: mean of b_min over the steps (Table 3)."""
        return float(np.mean(self.b_min_m))

    @property
    def b_min_avg_nd(self) -> float:
        return self.b_min_avg_m / self.foot_length_m

    @property
    def b_tau_avg_s(self) -> float:
        """Mean b_tau at b_min over the steps where it is defined (NaN if none)."""
        finite = self.b_tau_at_min_s[np.isfinite(self.b_tau_at_min_s)]
        return float(np.mean(finite)) if finite.size else float("nan")


def xcom_measures(states: StepStates) -> XCOMMeasures:
    """b(t), b_min per step and b_min,avg for a trial (Eq. 2.9-2.11, 4.1).

    Uses ``states.leg_length_m`` as l. Steps that are invalid or fail
    :meth:`StepState.check` are listed in ``excluded`` with the reason. Raises
    :class:`InputError` when no step is usable.
    """
    norm = states.normalization
    w0 = omega0_rad_s(states.leg_length_m, norm.gravity_m_s2)
    checked, excluded = split_usable(states.steps)
    usable = []
    for step in checked:
        if np.all(np.isfinite(step.bos_front_nd)):
            usable.append(step)
        else:
            excluded = (*excluded, ExcludedStep(step.index, "BOS boundary has NaN samples"))
    if not usable:
        reasons = "; ".join(f"step {e.index}: {e.reason}" for e in excluded) or "no steps"
        raise InputError(f"no valid step to compute the margin of stability from ({reasons})")
    sizes = np.array([s.time_s.size for s in usable])
    offsets = np.concatenate([[0], np.cumsum(sizes)[:-1]])
    v_m_s = norm.velocity_from_nd(np.concatenate([s.v_nd for s in usable]))
    x_m = norm.position_from_nd(np.concatenate([s.x_nd for s in usable]))
    bos_m = norm.position_from_nd(np.concatenate([s.bos_front_nd for s in usable]))
    b = margin_of_stability_m(bos_m, extrapolated_com_m(x_m, v_m_s, w0))
    b_min, at = segment_min(b, offsets)
    t = np.concatenate([s.time_s for s in usable])
    return XCOMMeasures(
        step_index=tuple(s.index for s in usable),
        b_min_m=b_min,
        b_min_time_s=t[at],
        b_tau_at_min_s=time_to_boundary_s(b_min, v_m_s[at]),
        foot_length_m=norm.foot_length_m,
        excluded=tuple(sorted(excluded, key=lambda e: e.index)),
    )
