"""How far the FSR limits move with the perturbation's phase at toe-off, and a worst-phase FSR.

The thesis does not state the phase of its sinusoidal BOS motion at the toe-off instant
that starts each simulated swing (§3.3.1). A swing lasts about one period at 1 Hz and
more at 3 Hz, so the phase can matter: a platform that starts by falling unloads the
stance foot, one that starts by rising loads it. This module runs one condition at
several phases (each an ordinary sweep condition, cached like any other point) and
reports

* the *phase sensitivity*: at each x_nd and limit, the spread (max - min over phases) of
  the boundary velocity v_nd, with its mean and maximum over the grid;
* a *worst-phase FSR*: the intersection over phases, the highest lower limit and the
  lowest upper limit at each x_nd. A point where any phase is infeasible is infeasible
  in the worst case. It is given both point-wise (with its own Eq. 3.5 fit) and as the
  envelope of the per-phase Eq. 3.5 polynomials (an :class:`~gaitfsr.fsr.published.limits.FSRLimits`
  usable wherever limits are).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np
import numpy.typing as npt

from gaitfsr.errors import InputError
from gaitfsr.fsr.ocp.problem import Limit
from gaitfsr.fsr.points.status import PointStatus
from gaitfsr.fsr.published.fit import LimitFit, fit_region_limit
from gaitfsr.fsr.published.limits import EnvelopeLimit, EnvelopeMode, FSRLimits, PolynomialLimit
from gaitfsr.fsr.sweep.cache import PointCache
from gaitfsr.fsr.sweep.conditions import Condition
from gaitfsr.fsr.sweep.engine import (
    ConditionLimitFit,
    PointRow,
    SweepSettings,
    condition_fits,
    run_sweep,
    solve_point,
)
from gaitfsr.fsr.sweep.executors import TaskExecutor, TaskFunction
from gaitfsr.model.perturbation import PerturbationKind
from gaitfsr.types import FloatArray

#: Default phases at toe-off, degrees: eight, 45 degrees apart.
DEFAULT_PHASES_DEG: tuple[float, ...] = tuple(float(p) for p in range(0, 360, 45))


def phase_conditions(base: Condition, phases_deg: Sequence[float]) -> tuple[Condition, ...]:
    """``base`` at each phase (degrees at toe-off), named ``<base>@<phase>deg``."""
    if base.kind in (PerturbationKind.NONE, PerturbationKind.RECORDED):
        raise InputError(
            f"condition {base.name!r} is {base.kind.value}: a phase needs a sinusoidal "
            "perturbation (vertical, rotation or combined)"
        )
    if not phases_deg:
        raise InputError("give at least one phase (degrees)")
    seen: set[float] = set()
    out = []
    for p in phases_deg:
        value = float(p)
        if not math.isfinite(value):
            raise InputError(f"phase {p!r} must be a finite number of degrees")
        wrapped = value % 360.0
        if wrapped in seen:
            raise InputError(f"phase {value:g} deg repeats another phase (mod 360)")
        seen.add(wrapped)
        out.append(replace(base, name=f"{base.name}@{value:g}deg", phase_rad=math.radians(value)))
    return tuple(out)


@dataclass(frozen=True, slots=True)
class LimitPhaseSpread:
    """One limit over phases: ``v_nd[phase, position]`` (NaN where not solved)."""

    limit: Limit
    positions_nd: FloatArray
    v_nd: FloatArray
    feasible_in_all: npt.NDArray[np.bool_]

    @property
    def spread_nd(self) -> FloatArray:
        """max - min over phases at each position (NaN where some phase has no value)."""
        out = np.full(self.positions_nd.shape, np.nan)
        ok = self.feasible_in_all
        if ok.any():
            out[ok] = np.nanmax(self.v_nd[:, ok], axis=0) - np.nanmin(self.v_nd[:, ok], axis=0)
        return out

    @property
    def worst_nd(self) -> FloatArray:
        """The worst phase at each position: the highest lower / lowest upper limit."""
        out = np.full(self.positions_nd.shape, np.nan)
        ok = self.feasible_in_all
        if ok.any():
            values = self.v_nd[:, ok]
            out[ok] = values.max(axis=0) if self.limit is Limit.LOWER else values.min(axis=0)
        return out

    def summary(self, x_range_nd: tuple[float, float] = (-2.0, 0.0)) -> dict[str, float]:
        """Mean and max spread over positions within ``x_range_nd`` (feasible in all)."""
        inside = (self.positions_nd >= x_range_nd[0]) & (self.positions_nd <= x_range_nd[1])
        spread = self.spread_nd[inside]
        spread = spread[np.isfinite(spread)]
        return {
            "mean_spread_nd": float(spread.mean()) if spread.size else math.nan,
            "max_spread_nd": float(spread.max()) if spread.size else math.nan,
            "n_positions": int(spread.size),
        }


@dataclass(frozen=True, slots=True)
class PhaseStudy:
    """A condition at several toe-off phases: per-phase fits, spreads, the worst phase."""

    base: Condition
    phases_deg: tuple[float, ...]
    fits: tuple[ConditionLimitFit, ...]
    spreads: dict[Limit, LimitPhaseSpread]
    worst_fits: dict[Limit, LimitFit | None]

    def worst_limits(self) -> FSRLimits:
        """The intersection over phases of the per-phase Eq. 3.5 limits, as FSRLimits."""
        curves: dict[Limit, list[PolynomialLimit]] = {Limit.LOWER: [], Limit.UPPER: []}
        for f in self.fits:
            if f.fit is None:
                raise InputError(
                    f"phase condition {f.condition.name} has no {f.limit.value} fit "
                    f"({f.note}); the worst-phase region is empty there"
                )
            curves[f.limit].append(
                PolynomialLimit(f.fit.a1, f.fit.a2, f.fit.a3, source=f"{f.condition.name}")
            )
        condition: dict[str, float | str] = {
            "kind": self.base.kind.value,
            "frequency_hz": self.base.frequency_hz,
            "amplitude_m": self.base.amplitude_m,
            "amplitude_rad": self.base.amplitude_rad,
            "phases_deg": ",".join(f"{p:g}" for p in self.phases_deg),
        }
        return FSRLimits(
            EnvelopeLimit(tuple(curves[Limit.LOWER]), EnvelopeMode.MAX),
            EnvelopeLimit(tuple(curves[Limit.UPPER]), EnvelopeMode.MIN),
            "worst-phase",
            condition,
            (),
        )

    def to_dict(self) -> dict[str, object]:
        return {
            "condition": self.base.name,
            "phases_deg": list(self.phases_deg),
            "limits": {
                lim.value: {
                    "positions_nd": s.positions_nd.tolist(),
                    "v_nd_by_phase": [
                        [None if not math.isfinite(v) else float(v) for v in row] for row in s.v_nd
                    ],
                    "spread_nd": [None if not math.isfinite(v) else float(v) for v in s.spread_nd],
                    "worst_nd": [None if not math.isfinite(v) else float(v) for v in s.worst_nd],
                    **s.summary(),
                    "worst_fit": None
                    if self.worst_fits[lim] is None
                    else self.worst_fits[lim].to_dict(),  # type: ignore[union-attr]
                }
                for lim, s in self.spreads.items()
            },
        }


def analyse_phases(
    base: Condition, conditions: Sequence[Condition], rows: Sequence[PointRow]
) -> PhaseStudy:
    """Spreads and the worst phase from a finished sweep over ``conditions``."""
    phases = tuple(math.degrees(c.phase_rad) for c in conditions)
    fits = condition_fits(conditions, rows)
    spreads: dict[Limit, LimitPhaseSpread] = {}
    worst_fits: dict[Limit, LimitFit | None] = {}
    for limit in Limit:
        mine = [r for r in rows if r.limit is limit]
        if not mine:
            continue
        positions = np.array(sorted({r.x_nd for r in mine}))
        v = np.full((len(conditions), positions.size), np.nan)
        index = {c.name: i for i, c in enumerate(conditions)}
        for r in mine:
            if r.condition in index and r.status is PointStatus.SOLVED:
                v[index[r.condition], int(np.searchsorted(positions, r.x_nd))] = r.v_nd
        spread = LimitPhaseSpread(limit, positions, v, np.all(np.isfinite(v), axis=0))
        spreads[limit] = spread
        worst = spread.worst_nd
        ok = np.isfinite(worst)
        try:
            worst_fits[limit] = fit_region_limit(limit, positions[ok], worst[ok])
        except InputError:
            worst_fits[limit] = None
    return PhaseStudy(base, phases, tuple(fits), spreads, worst_fits)


def phase_study(
    base: Condition,
    settings: SweepSettings,
    cache: PointCache,
    executor: TaskExecutor,
    phases_deg: Sequence[float] = DEFAULT_PHASES_DEG,
    progress: bool = True,
    point_function: TaskFunction = solve_point,
    retry_failed: bool = False,
) -> PhaseStudy:
    """Solve ``base`` at every phase (cached points) and analyse the phase sensitivity."""
    conditions = phase_conditions(base, phases_deg)
    result = run_sweep(
        conditions,
        settings,
        cache,
        executor,
        retry_failed=retry_failed,
        progress=progress,
        point_function=point_function,
    )
    return analyse_phases(base, conditions, result.rows)
