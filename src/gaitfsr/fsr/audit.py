"""Boundary points that look like a poorer local optimum than their neighbours.

The boundary-point problem is not convex: a solve reports the most extreme velocity it
found from its start, and another start can find a more extreme one (docs/sweeps.md:
median 0.0013 v_nd, up to 0.34 between cold and warm-started sweeps). The physical limit
varies smoothly with x_nd (thesis Eq. 3.5 is a quadratic), so a point that sits on the
*less extreme* side of the quadratic through the other points, by more than a tolerance,
is suspect: a more extreme swing probably exists there. :func:`suspect_points` finds
them; :func:`gaitfsr.fsr.region.compute_fsr` re-solves them from their neighbours. A grid
too short for a leave-one-out quadratic (three or four positions) is judged by the
straight line through the other points instead.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from gaitfsr.errors import InputError
from gaitfsr.fsr.problem import Limit

FloatArray = npt.NDArray[np.float64]
BoolArray = npt.NDArray[np.bool_]

#: Default tolerance, v_nd: the 90th percentile of the start dependence measured over the
#: thesis sweep (0.029, docs/sweeps.md), rounded up.
SUSPECT_TOLERANCE_ND = 0.03
#: Fewest other points the leave-one-out quadratic is fitted to.
MIN_OTHERS = 4
#: Fewest other points the straight line of a short grid is fitted to. Over a few grid
#: steps the limits are nearly straight: Table 1's curvatures (|a1| <= 0.2) bend a chord
#: over two steps of 0.25 by at most 0.013, under :data:`SUSPECT_TOLERANCE_ND`.
MIN_OTHERS_LINE = 2


def leave_one_out_residuals(
    x_nd: npt.ArrayLike, v_nd: npt.ArrayLike, degree: int = 2
) -> FloatArray:
    """``v_i`` minus the free polynomial (Eq. 3.5's quadratic by default, or a straight
    line with ``degree=1``) through all other points, at ``x_i``.

    NaN where fewer than :data:`MIN_OTHERS` (quadratic) or :data:`MIN_OTHERS_LINE` (line)
    other points exist.
    """
    if degree not in (1, 2):
        raise InputError(f"degree must be 1 (a line) or 2 (Eq. 3.5), got {degree!r}")
    x = np.asarray(x_nd, dtype=float).ravel()
    v = np.asarray(v_nd, dtype=float).ravel()
    if x.shape != v.shape:
        raise InputError(f"x_nd and v_nd must have the same length, got {x.size} and {v.size}")
    out = np.full(x.size, np.nan)
    if x.size - 1 < (MIN_OTHERS if degree == 2 else MIN_OTHERS_LINE):
        return out
    design = np.column_stack([x**k for k in range(degree, -1, -1)])
    for i in range(x.size):
        keep = np.arange(x.size) != i
        coef, *_ = np.linalg.lstsq(design[keep], v[keep], rcond=None)
        out[i] = v[i] - float(design[i] @ coef)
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
    its neighbours' curves and get them flagged too). Grids of three or four positions use
    the straight line through the others (of three, only the middle is judged: by the chord
    of the ends); shorter ones flag nothing.
    """
    if not (np.isfinite(tolerance_nd) and tolerance_nd > 0):
        raise InputError(f"tolerance_nd must be a positive number, got {tolerance_nd!r}")
    x = np.asarray(x_nd, dtype=float).ravel()
    v = np.asarray(v_nd, dtype=float).ravel()
    sign = 1.0 if Limit.parse(limit) is Limit.LOWER else -1.0
    flags = np.zeros(x.size, dtype=bool)
    active = np.arange(x.size)
    degree, fewest = (2, MIN_OTHERS) if x.size > MIN_OTHERS else (1, MIN_OTHERS_LINE)
    while active.size > fewest:
        residual = leave_one_out_residuals(x[active], v[active], degree)
        if degree == 1 and active.size == MIN_OTHERS_LINE + 1:
            # of three points, a short end and a long other end look alike: judge the
            # middle only (by the chord of the ends)
            order = np.argsort(x[active])
            residual[order[[0, -1]]] = np.nan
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
