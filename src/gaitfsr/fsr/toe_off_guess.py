"""A first guess whose start is the toe-off state the formulation boxes (thesis Fig. 5).

:meth:`FSRProblem.guess <gaitfsr.fsr.problem.FSRProblem.guess>` interpolates the segment
angles linearly from a toe-off posture to a landing posture, so its rates are constant
over the swing and its activations zero. Where the formulation also boxes the joint rates
and moments at toe-off (the grounded default), that start lies outside the box the
solution must begin in: the swing knee's rate, for instance, must start near 5.4 rad/s
(docs/fsr.md). :func:`toe_off_consistent` keeps the guess's postures and duration and
changes its start so that it satisfies those boundary rows:

- the angles follow a cubic Hermite curve from the same start posture, leaving it with
  the segment rates of the box's centre and arriving at the same landing posture with
  the linear guess's rate (the segment rates follow from the joint rates with the HAT at
  rest and the stance foot flat, ``model/joints.py``);
- the activations start where the actuators' torque equals the centre of the moment box
  (Eq. 3.1 solved for ``a`` joint by joint, by bisection: the torque increases with
  ``a``) and fall linearly to zero at landing; each excitation equals its activation.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import casadi as ca
import numpy as np
import numpy.typing as npt

from gaitfsr.fsr.collocation import InitialGuess
from gaitfsr.model.indices import N_COORDINATES, Joint, Segment
from gaitfsr.model.indices import N_JOINTS as NJ
from gaitfsr.model.joints import JOINT_MATRIX, JOINT_OFFSET

if TYPE_CHECKING:
    from gaitfsr.fsr.problem import FSRProblem

FloatArray = npt.NDArray[np.float64]

#: The state is 7 segment angles, 7 segment rates, 6 activations.
_NQ = N_COORDINATES


def segment_rates(joint_rates: FloatArray, hat_rate: float = 0.0) -> FloatArray:
    """Segment angular rates (7,) for joint rates (6,), the HAT at ``hat_rate`` and the
    stance (right) foot flat: the inverse of ``phid = JOINT_MATRIX @ qd`` on that choice
    (the stance ankle's rate then follows from the others)."""
    phid = np.asarray(joint_rates, dtype=float)
    qd = np.zeros(_NQ)
    qd[Segment.HAT] = hat_rate
    qd[Segment.RIGHT_THIGH] = hat_rate + phid[Joint.RIGHT_HIP]
    qd[Segment.LEFT_THIGH] = hat_rate + phid[Joint.LEFT_HIP]
    qd[Segment.RIGHT_SHANK] = qd[Segment.RIGHT_THIGH] - phid[Joint.RIGHT_KNEE]
    qd[Segment.LEFT_SHANK] = qd[Segment.LEFT_THIGH] - phid[Joint.LEFT_KNEE]
    qd[Segment.LEFT_FOOT] = qd[Segment.LEFT_SHANK] + phid[Joint.LEFT_ANKLE]
    qd[Segment.RIGHT_FOOT] = 0.0
    return qd


def activations_for_moments(
    problem: FSRProblem, q: FloatArray, qd: FloatArray, moments_n_m: FloatArray
) -> FloatArray:
    """Activations (6,) in [-1, 1] whose torque (Eq. 3.1, the solver's smoothed curves)
    equals ``moments_n_m`` at the posture ``q`` and rates ``qd``, joint by joint (the
    nearest end of [-1, 1] where the moment is out of reach)."""
    a = ca.SX.sym("a", NJ)
    phi = JOINT_MATRIX @ np.asarray(q, dtype=float) + JOINT_OFFSET
    phid = JOINT_MATRIX @ np.asarray(qd, dtype=float)
    torque = ca.Function("torque", [a], [problem.actuators.torque(a, ca.DM(phi), ca.DM(phid))])
    lo, hi = -np.ones(NJ), np.ones(NJ)
    target = np.asarray(moments_n_m, dtype=float)
    for _ in range(40):  # each joint's torque depends on its own activation only
        mid = 0.5 * (lo + hi)
        above = np.asarray(torque(mid), dtype=float).ravel() > target
        hi = np.where(above, mid, hi)
        lo = np.where(above, lo, mid)
    return 0.5 * (lo + hi)


def toe_off_consistent(problem: FSRProblem, guess: InitialGuess) -> InitialGuess:
    """``guess`` with its start moved onto the centre of the formulation's toe-off rate
    and moment boxes (module docstring); unchanged when neither box is set."""
    state = problem.formulation.toe_off
    rates = state.rate_bounds()
    moments = state.moment_bounds_n_m(problem.body.mass_kg)
    if rates is None and moments is None:
        return guess
    t = np.asarray(guess.time_s, dtype=float)
    T = float(guess.duration_s)
    s = ((t - t[0]) / (t[-1] - t[0]))[:, None]
    x = np.array(guess.x, dtype=float)
    q0, q1 = x[0, :_NQ], x[-1, :_NQ]
    slope = (q1 - q0) / T
    qd0 = slope.copy()
    if rates is not None:
        free = ~(np.isfinite(rates[0]) & np.isfinite(rates[1]))
        # a free joint keeps the guess's rate
        centre = np.where(free, JOINT_MATRIX @ slope, np.asarray(state.joint_rates_rad_s))
        qd0 = segment_rates(centre)
    # cubic Hermite basis on s in [0, 1], rates scaled by T
    h00, h10 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s
    h01, h11 = -2 * s**3 + 3 * s**2, s**3 - s**2
    q = h00 * q0 + h10 * T * qd0 + h01 * q1 + h11 * T * slope
    dh00, dh10 = 6 * s**2 - 6 * s, 3 * s**2 - 4 * s + 1
    dh01, dh11 = -6 * s**2 + 6 * s, 3 * s**2 - 2 * s
    qd = (dh00 * q0 + dh01 * q1) / T + dh10 * qd0 + dh11 * slope
    x[:, :_NQ], x[:, _NQ : 2 * _NQ] = q, qd
    u = np.array(guess.u, dtype=float)
    if moments is not None:
        free = ~(np.isfinite(moments[0]) & np.isfinite(moments[1]))
        mass = problem.body.mass_kg
        centre_m = np.where(free, 0.0, np.asarray(state.joint_moments_n_m_kg) * mass)
        a0 = activations_for_moments(problem, q[0], qd[0], centre_m)
        a = (1 - s) * a0
        x[:, 2 * _NQ :] = a
        u[:, :NJ] = a
    return InitialGuess(t, x, u, T)
