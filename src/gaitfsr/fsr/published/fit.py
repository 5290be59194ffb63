"""Polynomial models of the FSR limits (thesis Eq. 3.5 and Eq. 3.6).

Eq. 3.5: each limit is a second-order polynomial of the normalized COM position,
``v_nd = a1 * x_nd**2 + a2 * x_nd + a3`` (coefficients in the thesis's order). The upper
limit is fitted through the origin (``a3 = 0``), as in the thesis's Table 1. The lower
limit is fitted non-increasing from its first point on (``nonincreasing=True``): a COM
further forward at the same velocity is never nearer a backward loss of balance, every
lower limit of the thesis's Table 1 and of Yang et al. (2008) falls with x_nd, and the
ExFSR extends the polynomial over the whole step (to x_nd ~ +1.5), where a convex fit of
a region computed on [-2.25, 0] would turn back up. Either way the free fit's residual is
reported beside it, so that a reader sees what the constraint costs.

Eq. 3.6: each coefficient is modelled over perturbation frequency f (Hz) and amplitude A
(m or rad) as ``a_i = b1 * f + b2 * A + b3 * f * A + b4`` by least squares (used by the
sweep over conditions).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from gaitfsr.errors import InputError
from gaitfsr.fsr.ocp.limit import Limit
from gaitfsr.types import FloatArray


@dataclass(frozen=True, slots=True)
class LimitFit:
    """A fitted Eq. 3.5 polynomial ``v_nd = a1 x_nd^2 + a2 x_nd + a3`` and its residuals.

    ``rms_residual_nd`` and ``max_abs_residual_nd`` are over the fitted points (v_nd
    units). ``through_origin`` says whether ``a3`` was fixed at 0; then
    ``free_rms_residual_nd`` is the RMS residual of the unconstrained fit to the same
    points (else it equals ``rms_residual_nd``).
    """

    a1: float
    a2: float
    a3: float
    rms_residual_nd: float
    max_abs_residual_nd: float
    n_points: int
    through_origin: bool
    free_rms_residual_nd: float
    nonincreasing: bool = False

    @property
    def coefficients(self) -> tuple[float, float, float]:
        """(a1, a2, a3) in the thesis's order."""
        return (self.a1, self.a2, self.a3)

    def __call__(self, x_nd: npt.ArrayLike) -> FloatArray:
        x = np.asarray(x_nd, dtype=float)
        return np.asarray(self.a1 * x**2 + self.a2 * x + self.a3, dtype=float)

    def to_dict(self) -> dict[str, object]:
        return {
            "coefficients": list(self.coefficients),
            "rms_residual_nd": self.rms_residual_nd,
            "max_abs_residual_nd": self.max_abs_residual_nd,
            "n_points": self.n_points,
            "through_origin": self.through_origin,
            "nonincreasing": self.nonincreasing,
            "free_rms_residual_nd": self.free_rms_residual_nd,
        }


def _clean_points(x_nd: npt.ArrayLike, v_nd: npt.ArrayLike) -> tuple[FloatArray, FloatArray]:
    x = np.asarray(x_nd, dtype=float).ravel()
    v = np.asarray(v_nd, dtype=float).ravel()
    if x.shape != v.shape:
        raise InputError(f"fit: x_nd and v_nd must have the same length, got {x.size} and {v.size}")
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(v))):
        raise InputError("fit: x_nd and v_nd must be finite; leave unsolved points out of the fit")
    return x, v


def _lstsq(design: FloatArray, v: FloatArray) -> tuple[FloatArray, FloatArray]:
    coef, *_ = np.linalg.lstsq(design, v, rcond=None)
    return np.asarray(coef, dtype=float), np.asarray(v - design @ coef, dtype=float)


def _rms(r: FloatArray) -> float:
    return float(np.sqrt(np.mean(r**2))) if r.size else float("nan")


def _nonincreasing(x: FloatArray, v: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Least squares ``a1 x^2 + a2 x + a3`` with ``v'(x) <= 0`` for every ``x >= min(x)``:
    ``a1 <= 0`` and ``2 a1 min(x) + a2 <= 0`` (two linear inequalities of a convex problem:
    its optimum is the best feasible solution among its active sets)."""
    x0 = float(np.min(x))
    ones = np.ones_like(x)
    candidates: list[FloatArray] = []
    free, _ = _lstsq(np.column_stack([x**2, x, ones]), v)
    candidates.append(free)
    lin, _ = _lstsq(np.column_stack([x, ones]), v)  # a1 = 0
    candidates.append(np.array([0.0, lin[0], lin[1]]))
    flat, _ = _lstsq(np.column_stack([x**2 - 2 * x0 * x, ones]), v)  # slope 0 at x0
    candidates.append(np.array([flat[0], -2 * x0 * flat[0], flat[1]]))
    candidates.append(np.array([0.0, 0.0, float(np.mean(v))]))  # both active
    tol = 1e-12
    feasible = [c for c in candidates if c[0] <= tol and 2 * c[0] * x0 + c[1] <= tol]
    design = np.column_stack([x**2, x, ones])
    best = min(feasible, key=lambda c: float(np.sum((v - design @ c) ** 2)))
    return best, np.asarray(v - design @ best, dtype=float)


def fit_limit(
    x_nd: npt.ArrayLike,
    v_nd: npt.ArrayLike,
    through_origin: bool = False,
    nonincreasing: bool = False,
) -> LimitFit:
    """Least-squares Eq. 3.5 fit of one FSR limit.

    ``through_origin=True`` fixes ``a3 = 0`` (the thesis's upper limit, Table 1) and
    needs at least 2 points; the free fit needs at least 3 distinct positions.
    ``nonincreasing=True`` (the lower limit; module docstring) keeps the polynomial
    non-increasing from the first point on.
    """
    if through_origin and nonincreasing:
        raise InputError("fit: a limit is fitted through the origin or non-increasing, not both")
    x, v = _clean_points(x_nd, v_nd)
    needed = 2 if through_origin else 3
    if np.unique(x).size < needed:
        raise InputError(
            f"fit: an Eq. 3.5 fit {'through the origin ' if through_origin else ''}needs at "
            f"least {needed} distinct positions, got {np.unique(x).size}; solve more points"
        )
    free_coef, free_res = (
        _lstsq(np.column_stack([x**2, x, np.ones_like(x)]), v)
        if np.unique(x).size >= 3
        else (np.full(3, np.nan), np.full(x.size, np.nan))
    )
    if through_origin:
        coef2, res = _lstsq(np.column_stack([x**2, x]), v)
        coef = np.array([coef2[0], coef2[1], 0.0])
    elif nonincreasing:
        coef, res = _nonincreasing(x, v)
    else:
        coef, res = free_coef, free_res
    return LimitFit(
        a1=float(coef[0]),
        a2=float(coef[1]),
        a3=float(coef[2]),
        rms_residual_nd=_rms(res),
        max_abs_residual_nd=float(np.max(np.abs(res))),
        n_points=int(x.size),
        through_origin=through_origin,
        free_rms_residual_nd=_rms(free_res),
        nonincreasing=nonincreasing,
    )


def fit_region_limit(limit: Limit, x_nd: npt.ArrayLike, v_nd: npt.ArrayLike) -> LimitFit:
    """One limit of a region as the package fits it: the upper through the origin, the
    lower non-increasing (module docstring)."""
    upper = limit is Limit.UPPER
    return fit_limit(x_nd, v_nd, through_origin=upper, nonincreasing=not upper)


@dataclass(frozen=True, slots=True)
class ConditionFit:
    """Eq. 3.6: ``a_i = b1 f + b2 A + b3 f A + b4`` for one coefficient, with residuals."""

    b1: float
    b2: float
    b3: float
    b4: float
    rms_residual: float
    max_abs_residual: float
    n_conditions: int

    @property
    def coefficients(self) -> tuple[float, float, float, float]:
        return (self.b1, self.b2, self.b3, self.b4)

    def __call__(self, frequency_hz: npt.ArrayLike, amplitude: npt.ArrayLike) -> FloatArray:
        f = np.asarray(frequency_hz, dtype=float)
        a = np.asarray(amplitude, dtype=float)
        return np.asarray(self.b1 * f + self.b2 * a + self.b3 * f * a + self.b4, dtype=float)

    def to_dict(self) -> dict[str, object]:
        return {
            "coefficients": list(self.coefficients),
            "rms_residual": self.rms_residual,
            "max_abs_residual": self.max_abs_residual,
            "n_conditions": self.n_conditions,
        }


def fit_condition_model(
    frequency_hz: Sequence[float] | FloatArray,
    amplitude: Sequence[float] | FloatArray,
    coefficient: Sequence[float] | FloatArray,
) -> ConditionFit:
    """Least-squares Eq. 3.6 model of one polynomial coefficient over conditions (f, A).

    ``amplitude`` is metres (vertical) or radians (rotation), as in Table 2. Needs at
    least 4 conditions whose design matrix [f, A, f A, 1] has full rank (e.g. two
    frequencies by two amplitudes); otherwise an :class:`InputError` says so.
    """
    f = np.asarray(frequency_hz, dtype=float).ravel()
    a = np.asarray(amplitude, dtype=float).ravel()
    c = np.asarray(coefficient, dtype=float).ravel()
    if not (f.shape == a.shape == c.shape):
        raise InputError(
            "fit_condition_model: frequency_hz, amplitude and coefficient must have one "
            f"length, got {f.size}, {a.size}, {c.size}"
        )
    if not (np.all(np.isfinite(f)) and np.all(np.isfinite(a)) and np.all(np.isfinite(c))):
        raise InputError("fit_condition_model: all values must be finite")
    design = np.column_stack([f, a, f * a, np.ones_like(f)])
    if f.size < 4 or np.linalg.matrix_rank(design) < 4:
        raise InputError(
            "fit_condition_model: Eq. 3.6 needs conditions spanning at least two frequencies "
            f"and two amplitudes (a rank-4 design), got {f.size} conditions"
        )
    coef, res = _lstsq(design, c)
    return ConditionFit(
        b1=float(coef[0]),
        b2=float(coef[1]),
        b3=float(coef[2]),
        b4=float(coef[3]),
        rms_residual=_rms(res),
        max_abs_residual=float(np.max(np.abs(res))),
        n_conditions=int(f.size),
    )
