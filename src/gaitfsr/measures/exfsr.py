"""ExFSR per step, M_L(n) and M_U(n), their trial aggregates (thesis §4.3.1, Table 3),
and FSR inclusion at toe-off (thesis §3.4).

Glossary (architecture doc), in the standing foot's x_nd:

- ExFSR lower limit L(x): the standing foot's FSR lower limit;
- ExFSR upper limit U_ex(x) = U(x - (D + FL)/FL) = U(x - (gap_nd + 1)): the anterior
  foot's FSR upper limit, whose toe lies (D + FL)/FL ahead;
- s(t): signed Euclidean distance in the (x_nd, v_nd) plane from the state to a limit,
  positive on the feasible side (above L, below U_ex); M(n) = min over the step of s(t).

The distance is exact (``gaitfsr.fsr.published.limits``); a whole trial is solved in one
vectorized pass, each sample carrying its own step's shifted upper limit.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np
import numpy.typing as npt

from gaitfsr.errors import InputError
from gaitfsr.fsr.published.limits import (
    EnvelopeLimit,
    EnvelopeMode,
    FSRLimits,
    PolynomialLimit,
    envelope_distance,
    quadratic_distance,
)
from gaitfsr.mocap.states import (
    ExcludedStep,
    StepStates,
    segment_min,
    split_usable,
)
from gaitfsr.model.perturbation_condition import PerturbationCondition
from gaitfsr.types import FloatArray

Curve = PolynomialLimit | EnvelopeLimit
LimitsFor = FSRLimits | Callable[[PerturbationCondition], FSRLimits]


@dataclass(frozen=True, slots=True)
class ExFSR:
    """The extended FSR of one step (thesis §4.3.1, Fig. 11; glossary)."""

    lower: Curve
    upper: Curve
    gap_nd: float

    @property
    def upper_shift_nd(self) -> float:
        """(D + FL) / FL: where the anterior toe lies in the standing foot's x_nd."""
        return self.gap_nd + 1.0


def extended_fsr(standing: FSRLimits, gap_nd: float, anterior: FSRLimits | None = None) -> ExFSR:
    """ExFSR from the standing foot's FSR and the anterior foot's (the same by default).

    ``gap_nd`` = D / FL, D from the standing toe to the anterior heel at heel strike.
    """
    if not np.isfinite(gap_nd):
        raise InputError(f"gap_nd (D/FL) must be finite, got {gap_nd!r}")
    front = standing if anterior is None else anterior
    return ExFSR(standing.lower, front.upper.shifted(gap_nd + 1.0), float(gap_nd))


def signed_distance_lower(curve: Curve, x_nd: npt.ArrayLike, v_nd: npt.ArrayLike) -> FloatArray:
    """s(t) to a lower limit: +distance above it (feasible), -distance below."""
    x = np.asarray(x_nd, dtype=float)
    v = np.asarray(v_nd, dtype=float)
    return np.asarray(np.sign(v - curve.value(x)) * curve.distance(x, v), dtype=float)


def signed_distance_upper(curve: Curve, x_nd: npt.ArrayLike, v_nd: npt.ArrayLike) -> FloatArray:
    """s(t) to an upper limit: +distance below it (feasible), -distance above."""
    x = np.asarray(x_nd, dtype=float)
    v = np.asarray(v_nd, dtype=float)
    return np.asarray(np.sign(curve.value(x) - v) * curve.distance(x, v), dtype=float)


#: A COM state or a limit's point in the (x_nd, v_nd) plane.
PhasePoint = tuple[float, float]


@dataclass(frozen=True, slots=True)
class StepMargin:
    """M_L(n), M_U(n) of one step and the times at which the minima occur.

    Located (:func:`locate_margins`), it also holds the COM states at those times and,
    for a single-polynomial limit, the limit's points nearest to them: the two ends of
    the distance M_L(n) or M_U(n) measures (§4.3.1, Fig. 11). None: not located, or the
    limit is an envelope.
    """

    m_lower: float
    m_upper: float
    t_lower_s: float
    t_upper_s: float
    lower_state: PhasePoint | None = None
    upper_state: PhasePoint | None = None
    lower_nearest: PhasePoint | None = None
    upper_nearest: PhasePoint | None = None


def nearest_limit_point(curve: Curve, x_nd: float, v_nd: float) -> PhasePoint | None:
    """The point of a single-polynomial limit nearest to (x_nd, v_nd), whose distance is
    the state's margin to it; None for an envelope (its nearest point may lie on any of
    its curves)."""
    if not isinstance(curve, PolynomialLimit):
        return None
    _, foot = quadratic_distance(curve.a1, curve.a2, curve.a3, np.array([x_nd]), np.array([v_nd]))
    x_foot = float(foot[0])
    return x_foot, float(curve.value(np.array([x_foot]))[0])


def locate_margins(
    ex: ExFSR, time_s: FloatArray, x_nd: FloatArray, v_nd: FloatArray, margin: StepMargin
) -> StepMargin:
    """``margin`` with the step's COM states at its two times (the samples nearest
    ``t_lower_s`` and ``t_upper_s``) and their nearest points on L(x) and U_ex(x)."""
    located: list[tuple[PhasePoint, PhasePoint | None]] = []
    for t_min, curve in ((margin.t_lower_s, ex.lower), (margin.t_upper_s, ex.upper)):
        i = int(np.argmin(np.abs(time_s - t_min)))
        state = (float(x_nd[i]), float(v_nd[i]))
        located.append((state, nearest_limit_point(curve, *state)))
    (lower, lower_near), (upper, upper_near) = located
    return replace(
        margin,
        lower_state=lower,
        upper_state=upper,
        lower_nearest=lower_near,
        upper_nearest=upper_near,
    )


def step_margin(ex: ExFSR, time_s: FloatArray, x_nd: FloatArray, v_nd: FloatArray) -> StepMargin:
    """M_L(n), M_U(n) = min over the step of the signed distances (§4.3.1), located
    (:func:`locate_margins`)."""
    if x_nd.size == 0:
        raise InputError("a step needs at least one sample to compute M_L and M_U")
    s_lo = signed_distance_lower(ex.lower, x_nd, v_nd)
    s_up = signed_distance_upper(ex.upper, x_nd, v_nd)
    i, j = int(np.argmin(s_lo)), int(np.argmin(s_up))
    margin = StepMargin(float(s_lo[i]), float(s_up[j]), float(time_s[i]), float(time_s[j]))
    return locate_margins(ex, time_s, x_nd, v_nd, margin)


@dataclass(frozen=True, slots=True, eq=False)
class ExFSRMeasures:
    """Per-step M_L(n), M_U(n) and the Table 3 aggregates of one trial.

    Per-step arrays are ``(n_evaluated,)`` in the order of ``step_index``. The ``_pct``
    aggregates are percentages of the evaluated steps. ``toe_off_inside`` says whether
    each step's toe-off state lies inside the standing foot's FSR (§3.4).
    """

    step_index: tuple[int, ...]
    m_lower: FloatArray
    m_upper: FloatArray
    t_lower_s: FloatArray
    t_upper_s: FloatArray
    toe_off_inside: npt.NDArray[np.bool_]
    excluded: tuple[ExcludedStep, ...]
    warnings: tuple[str, ...]

    @property
    def n_steps(self) -> int:
        return len(self.step_index)

    @property
    def m_l_avg(self) -> float:
        """M_L,avg: mean of M_L(n) over the steps (Table 3)."""
        return float(np.mean(self.m_lower))

    @property
    def m_u_avg(self) -> float:
        """M_U,avg: mean of M_U(n) over the steps (Table 3)."""
        return float(np.mean(self.m_upper))

    @property
    def m_l_neg_pct(self) -> float:
        """M_L,neg: share of steps with M_L(n) < 0, % (Table 3)."""
        return float(100.0 * np.mean(self.m_lower < 0.0))

    @property
    def m_u_neg_pct(self) -> float:
        """M_U,neg: share of steps with M_U(n) < 0, % (Table 3)."""
        return float(100.0 * np.mean(self.m_upper < 0.0))

    @property
    def m_neg_pct(self) -> float:
        """M_neg: share of steps with M_L(n) < 0 or M_U(n) < 0, % (Table 3)."""
        return float(100.0 * np.mean((self.m_lower < 0.0) | (self.m_upper < 0.0)))

    @property
    def toe_off_inside_pct(self) -> float:
        """Share of toe-off states inside the standing FSR, % (§3.4: 89.5 / 71.4)."""
        return float(100.0 * np.mean(self.toe_off_inside))

    def aggregates(self) -> dict[str, float]:
        return {
            "M_L_avg": self.m_l_avg,
            "M_U_avg": self.m_u_avg,
            "M_L_neg_pct": self.m_l_neg_pct,
            "M_U_neg_pct": self.m_u_neg_pct,
            "M_neg_pct": self.m_neg_pct,
            "toe_off_inside_pct": self.toe_off_inside_pct,
        }


def _limits_resolver(limits: LimitsFor) -> Callable[[PerturbationCondition], FSRLimits]:
    if isinstance(limits, FSRLimits):
        fixed = limits
        return lambda _condition: fixed
    cache: dict[PerturbationCondition, FSRLimits] = {}

    def resolve(condition: PerturbationCondition) -> FSRLimits:
        if condition not in cache:
            cache[condition] = limits(condition)
        return cache[condition]

    return resolve


def _per_sample_coefficients(
    curve: Curve, shift: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """(K, n) coefficients of ``curve`` shifted by ``shift`` (n,) per sample."""
    curves = (curve,) if isinstance(curve, PolynomialLimit) else curve.curves
    a = np.array([c.a1 for c in curves])[:, None]
    b = np.array([c.a2 for c in curves])[:, None]
    c = np.array([c.a3 for c in curves])[:, None]
    s = shift[None, :]
    return a + 0.0 * s, b - 2.0 * a * s, (a * s - b) * s + c


def _batched_signed_distance(
    curve: Curve, shift: FloatArray, x: FloatArray, v: FloatArray, lower: bool
) -> FloatArray:
    a, b, c = _per_sample_coefficients(curve, shift)
    if isinstance(curve, PolynomialLimit):
        dist, _ = quadratic_distance(a[0], b[0], c[0], x, v)
        value = (a[0] * x + b[0]) * x + c[0]
    else:
        dist = envelope_distance(a, b, c, curve.mode, x, v)
        vals = (a * x + b) * x + c
        value = vals.max(axis=0) if curve.mode is EnvelopeMode.MAX else vals.min(axis=0)
    side = v - value if lower else value - v
    return np.asarray(np.sign(side) * dist, dtype=float)


def exfsr_measures(states: StepStates, limits: LimitsFor) -> ExFSRMeasures:
    """M_L(n), M_U(n) of every valid step of a trial, and the Table 3 aggregates.

    ``limits``: one FSRLimits for all steps, or a function of the step's
    :class:`PerturbationCondition` (e.g. ``lambda c: fsr_limits(c.kind, ...)``).
    Steps that are invalid or fail :meth:`StepState.check` are listed in ``excluded``
    with their reason. Raises :class:`InputError` when no step is usable.
    """
    resolve = _limits_resolver(limits)
    usable, excluded = split_usable(states.steps)
    if not usable:
        reasons = "; ".join(f"step {e.index}: {e.reason}" for e in excluded) or "no steps"
        raise InputError(f"no valid step to compute M_L/M_U from ({reasons})")

    groups: dict[int, list[int]] = {}
    limits_of: dict[int, FSRLimits] = {}
    for i, step in enumerate(usable):
        lim = resolve(step.condition)
        groups.setdefault(id(lim), []).append(i)
        limits_of[id(lim)] = lim

    n = len(usable)
    m_lo, m_up = np.empty(n), np.empty(n)
    t_lo, t_up = np.empty(n), np.empty(n)
    inside = np.zeros(n, dtype=bool)
    warnings: list[str] = []
    for key, members in groups.items():
        lim = limits_of[key]
        for w in lim.warnings:
            if w not in warnings:
                warnings.append(w)
        steps = [usable[i] for i in members]
        sizes = np.array([s.time_s.size for s in steps])
        offsets = np.concatenate([[0], np.cumsum(sizes)[:-1]])
        x = np.concatenate([s.x_nd for s in steps])
        v = np.concatenate([s.v_nd for s in steps])
        t = np.concatenate([s.time_s for s in steps])
        shifts = np.repeat(np.array([s.gap_nd + 1.0 for s in steps]), sizes)
        s_lo = _batched_signed_distance(lim.lower, np.zeros_like(x), x, v, lower=True)
        s_up = _batched_signed_distance(lim.upper, shifts, x, v, lower=False)
        lo_min, lo_at = segment_min(s_lo, offsets)
        up_min, up_at = segment_min(s_up, offsets)
        rows = np.array(members)
        m_lo[rows], m_up[rows] = lo_min, up_min
        t_lo[rows], t_up[rows] = t[lo_at], t[up_at]
        inside[rows] = lim.contains(x[offsets], v[offsets])
    return ExFSRMeasures(
        step_index=tuple(s.index for s in usable),
        m_lower=m_lo,
        m_upper=m_up,
        t_lower_s=t_lo,
        t_upper_s=t_up,
        toe_off_inside=inside,
        excluded=tuple(excluded),
        warnings=tuple(warnings),
    )


def toe_off_inclusion_pct(limits: FSRLimits, x0_nd: npt.ArrayLike, v0_nd: npt.ArrayLike) -> float:
    """Share (%) of toe-off states (x0_nd, v0_nd) inside the FSR (thesis §3.4)."""
    x0, v0 = np.asarray(x0_nd, dtype=float), np.asarray(v0_nd, dtype=float)
    if x0.size == 0 or not (np.all(np.isfinite(x0)) and np.all(np.isfinite(v0))):
        raise InputError("toe-off states must be a non-empty set of finite (x_nd, v_nd)")
    return float(100.0 * np.mean(limits.contains(x0, v0)))
