"""Boundary points that look like a poorer local optimum than their neighbours.

The boundary-point problem is not convex: a solve reports the most extreme velocity it
found from its start, and another start can find a more extreme one (docs/sweeps.md:
median 0.0013 v_nd, up to 0.34 between cold and warm-started sweeps). The physical limit
varies smoothly with x_nd (thesis Eq. 3.5 is a quadratic), so a point that sits on the
*less extreme* side of the quadratic through the other points, by more than a tolerance,
is suspect: a more extreme swing probably exists there. :func:`suspect_points` finds
them; :func:`gaitfsr.fsr.region.compute_fsr` re-solves them from their neighbours. A grid
too short for a leave-one-out quadratic (three or four positions) has its interior points
judged by the chord of their neighbours instead.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from gaitfsr.errors import InputError
from gaitfsr.fsr.ocp.problem import Limit
from gaitfsr.types import BoolArray, FloatArray

#: Default tolerance, v_nd: the 90th percentile of the start dependence measured over the
#: thesis sweep (0.029, docs/sweeps.md), rounded up.
SUSPECT_TOLERANCE_ND = 0.03
#: Fewest other points the leave-one-out quadratic is fitted to.
MIN_OTHERS = 4
#: Curvature a short grid's chord test allows for, v_nd per x_nd^2: the thesis's Table 1
#: fits have |a1| <= 0.152, rounded up. A quadratic with curvature a1 departs from the
#: chord of x_l, x_r by a1 (x - x_l)(x_r - x).
CHORD_CURVATURE_ND = 0.2


def leave_one_out_residuals(x_nd: npt.ArrayLike, v_nd: npt.ArrayLike) -> FloatArray:
    """``v_i`` minus the free Eq. 3.5 quadratic through all other points, at ``x_i``.

    NaN where fewer than :data:`MIN_OTHERS` other points exist.
    """
    x = np.asarray(x_nd, dtype=float).ravel()
    v = np.asarray(v_nd, dtype=float).ravel()
    if x.shape != v.shape:
        raise InputError(f"x_nd and v_nd must have the same length, got {x.size} and {v.size}")
    out = np.full(x.size, np.nan)
    if x.size - 1 < MIN_OTHERS:
        return out
    design = np.column_stack([x**2, x, np.ones_like(x)])
    for i in range(x.size):
        keep = np.arange(x.size) != i
        coef, *_ = np.linalg.lstsq(design[keep], v[keep], rcond=None)
        out[i] = v[i] - float(design[i] @ coef)
    return out


def chord_shortfalls(x_nd: npt.ArrayLike, v_nd: npt.ArrayLike, limit: Limit) -> FloatArray:
    """How far each interior point falls short of the chord of its two neighbours (by x),
    on the less extreme side, beyond what a curvature of :data:`CHORD_CURVATURE_ND` allows;
    NaN at the two ends (an end point would be judged by an extrapolation)."""
    x = np.asarray(x_nd, dtype=float).ravel()
    v = np.asarray(v_nd, dtype=float).ravel()
    if x.shape != v.shape:
        raise InputError(f"x_nd and v_nd must have the same length, got {x.size} and {v.size}")
    sign = 1.0 if Limit.parse(limit) is Limit.LOWER else -1.0
    order = np.argsort(x)
    xs, vs = x[order], v[order]
    out_sorted = np.full(x.size, np.nan)
    for i in range(1, x.size - 1):
        left, right = xs[i] - xs[i - 1], xs[i + 1] - xs[i]
        chord = vs[i - 1] + (vs[i + 1] - vs[i - 1]) * left / (left + right)
        out_sorted[i] = sign * (vs[i] - chord) - CHORD_CURVATURE_ND * left * right
    out = np.empty_like(out_sorted)
    out[order] = out_sorted
    return out


def suspect_points(
    x_nd: npt.ArrayLike,
    v_nd: npt.ArrayLike,
    limit: Limit,
    tolerance_nd: float = SUSPECT_TOLERANCE_ND,
) -> BoolArray:
    """Which points lie on the less extreme side of their neighbours' quadratic.

    Less extreme: above it for the lower limit (a minimum velocity), below it for the
    upper limit (a maximum). Points more extreme than the curve are never suspect: any
    solved swing is a valid one. The worst point is flagged first and left out of the
    curves the others are judged by, then the next (so one far-off point does not bend
    its neighbours' curves and get them flagged too). Grids of three or four positions
    have their interior points judged by :func:`chord_shortfalls` instead; shorter grids
    flag nothing.
    """
    if not (np.isfinite(tolerance_nd) and tolerance_nd > 0):
        raise InputError(f"tolerance_nd must be a positive number, got {tolerance_nd!r}")
    x = np.asarray(x_nd, dtype=float).ravel()
    v = np.asarray(v_nd, dtype=float).ravel()
    sign = 1.0 if Limit.parse(limit) is Limit.LOWER else -1.0
    flags = np.zeros(x.size, dtype=bool)
    active = np.arange(x.size)
    short_grid = x.size <= MIN_OTHERS
    while active.size > (2 if short_grid else MIN_OTHERS):
        if short_grid:
            shortfall = np.nan_to_num(chord_shortfalls(x[active], v[active], limit), nan=0.0)
        else:
            residual = leave_one_out_residuals(x[active], v[active])
            shortfall = np.nan_to_num(sign * residual, nan=0.0)
        worst = int(np.argmax(shortfall))
        if shortfall[worst] <= tolerance_nd:
            break
        flags[active[worst]] = True
        active = np.delete(active, worst)
    return flags


def more_extreme(v_nd: float, than_nd: float, limit: Limit, margin_nd: float = 1e-9) -> bool:
    """Whether ``v_nd`` is a more extreme limit than ``than_nd`` (lower for the lower
    limit, higher for the upper), by more than ``margin_nd`` (so that a re-solve that
    lands on the same optimum does not count as an improvement)."""
    sign = 1.0 if Limit.parse(limit) is Limit.LOWER else -1.0
    return sign * v_nd < sign * than_nd - margin_nd
