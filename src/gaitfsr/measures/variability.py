"""Inter-stride variability: GCT and SPP per stride; MAD, nMAD%, CV% (thesis §2.7.1,
§4.3.3 and the footnotes of Table 3).

- GCT (gait cycle time) of a foot: time from one of its heel strikes to the next.
- SPP (swing phase percentage): 100 x (that foot's swing time in the cycle) / GCT,
  swing time = heel strike - the toe-off that precedes it.
- MAD(X) = med(|X - med(X)|), unscaled (footnote 3, Hampel's definition, no 1.4826).
- nMAD% = 100 x MAD / med (footnote 5).
- CV% = 100 x SD / mean with the sample SD (ddof = 1).

With fewer than 3 valid strides the statistics raise :class:`InputError`; a trial
summary records the measure as unavailable with that message and goes on.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from gaitfsr.errors import InputError
from gaitfsr.mocap.states import ExcludedStep, Side, StepStates, split_usable
from gaitfsr.types import FloatArray

#: The fewest strides a variability statistic is computed from.
MIN_STRIDES = 3


def _sample(values: npt.ArrayLike, name: str) -> FloatArray:
    x = np.asarray(values, dtype=float).ravel()
    if not np.all(np.isfinite(x)):
        raise InputError(
            f"{name}: {int(np.sum(~np.isfinite(x)))} of {x.size} values are not finite; "
            "drop invalid strides (and report them) before computing variability"
        )
    if x.size < MIN_STRIDES:
        raise InputError(
            f"{name}: {x.size} valid stride(s), need at least {MIN_STRIDES} for a "
            "variability measure"
        )
    return x


def mad(values: npt.ArrayLike, name: str = "values") -> float:
    """MAD(X) = med(|X - med(X)|) (Table 3, footnote 3), in the unit of X."""
    x = _sample(values, name)
    return float(np.median(np.abs(x - np.median(x))))


def nmad_pct(values: npt.ArrayLike, name: str = "values") -> float:
    """nMAD% = 100 x MAD / med (Table 3, footnote 5)."""
    x = _sample(values, name)
    med = float(np.median(x))
    if med == 0.0:
        raise InputError(f"{name}: the median is 0, nMAD% = 100 MAD/median is undefined")
    return 100.0 * mad(x, name) / med


def cv_pct(values: npt.ArrayLike, name: str = "values") -> float:
    """CV% = 100 x SD / mean, sample SD (ddof = 1)."""
    x = _sample(values, name)
    mean = float(np.mean(x))
    if mean == 0.0:
        raise InputError(f"{name}: the mean is 0, CV% = 100 SD/mean is undefined")
    return 100.0 * float(np.std(x, ddof=1)) / mean


def gait_cycle_times_s(heel_strike_s: npt.ArrayLike) -> FloatArray:
    """GCT of one foot: differences of its successive heel-strike times, ``(n - 1,)``."""
    hs = np.asarray(heel_strike_s, dtype=float)
    if hs.ndim != 1 or np.any(np.diff(hs) <= 0):
        raise InputError("heel_strike_s must be one foot's increasing heel-strike times (s)")
    return np.diff(hs)


def swing_phase_pct(heel_strike_s: npt.ArrayLike, toe_off_s: npt.ArrayLike) -> FloatArray:
    """SPP of one foot per cycle [hs_i, hs_i+1]: 100 (hs_i+1 - to) / GCT, ``(n - 1,)``.

    ``toe_off_s`` holds that foot's toe-offs; each cycle uses the one inside it.
    """
    hs = np.asarray(heel_strike_s, dtype=float)
    to = np.sort(np.asarray(toe_off_s, dtype=float))
    gct = gait_cycle_times_s(hs)
    k = np.searchsorted(to, hs[1:], side="left") - 1
    ok = k >= 0
    chosen = to[np.clip(k, 0, max(to.size - 1, 0))] if to.size else np.full(k.shape, np.nan)
    ok &= chosen > hs[:-1]
    if not np.all(ok):
        bad = ", ".join(f"{h:g} s" for h in hs[1:][~ok])
        raise InputError(
            f"no toe-off of the foot inside its gait cycle ending at {bad}; "
            "check the event detection"
        )
    return np.asarray(100.0 * (hs[1:] - chosen) / gct)


@dataclass(frozen=True, slots=True, eq=False)
class Strides:
    """GCT (s) and SPP (%) per stride, ``(n_strides,)``; ``side`` is the stride's foot."""

    side: tuple[Side, ...]
    start_s: FloatArray
    gct_s: FloatArray
    spp_pct: FloatArray
    excluded: tuple[ExcludedStep, ...]

    @property
    def n_strides(self) -> int:
        return len(self.side)


def strides_from_steps(states: StepStates) -> Strides:
    """Strides of each foot from consecutive steps in which it swings.

    In step n the swing foot lifts off at the step's start and lands at
    ``heel_strike_time_s``; it swings again in step n + 2. The stride of that foot runs
    from the heel strike in step n to the heel strike in step n + 2, with the swing of
    step n + 2 (toe-off at its start). Both steps must be valid; excluded steps are
    listed with their reasons.
    """
    usable, excluded = split_usable(states.steps)
    by_index = {s.index: s for s in usable}
    side: list[Side] = []
    start: list[float] = []
    gct: list[float] = []
    spp: list[float] = []
    for step in usable:
        nxt = by_index.get(step.index + 2)
        if nxt is None or nxt.stance_side is not step.stance_side:
            continue
        cycle = nxt.heel_strike_time_s - step.heel_strike_time_s
        swing = nxt.heel_strike_time_s - nxt.toe_off_time_s
        if not (np.isfinite(cycle) and cycle > 0 and 0 < swing < cycle):
            excluded = (
                *excluded,
                ExcludedStep(nxt.index, "inconsistent heel-strike/toe-off times for a stride"),
            )
            continue
        side.append(step.stance_side.other)
        start.append(step.heel_strike_time_s)
        gct.append(cycle)
        spp.append(100.0 * swing / cycle)
    return Strides(tuple(side), np.array(start), np.array(gct), np.array(spp), excluded)


@dataclass(frozen=True, slots=True)
class VariabilitySummary:
    """Table 3's variability measures of one trial (GCT in s, SPP in %)."""

    n_strides: int
    gct_mad_s: float
    gct_nmad_pct: float
    gct_cv_pct: float
    spp_mad_pct: float
    spp_nmad_pct: float
    spp_cv_pct: float

    def to_dict(self) -> dict[str, float | int]:
        return {
            "n_strides": self.n_strides,
            "GCT_MAD_s": self.gct_mad_s,
            "GCT_nMAD_pct": self.gct_nmad_pct,
            "GCT_CV_pct": self.gct_cv_pct,
            "SPP_MAD_pct": self.spp_mad_pct,
            "SPP_nMAD_pct": self.spp_nmad_pct,
            "SPP_CV_pct": self.spp_cv_pct,
        }


def variability_summary(gct_s: npt.ArrayLike, spp_pct: npt.ArrayLike) -> VariabilitySummary:
    """MAD, nMAD% and CV% of GCT and SPP; InputError with fewer than 3 strides."""
    g = _sample(gct_s, "GCT")
    s = _sample(spp_pct, "SPP")
    return VariabilitySummary(
        n_strides=int(g.size),
        gct_mad_s=mad(g, "GCT"),
        gct_nmad_pct=nmad_pct(g, "GCT"),
        gct_cv_pct=cv_pct(g, "GCT"),
        spp_mad_pct=mad(s, "SPP"),
        spp_nmad_pct=nmad_pct(s, "SPP"),
        spp_cv_pct=cv_pct(s, "SPP"),
    )
