"""The seven-segment body model (:mod:`gaitfsr.model`) behind the solver's protocols
(:mod:`gaitfsr.fsr.ocp.protocols`): swing dynamics, and joint actuators with smoothed
Anderson et al. (2007) torque maxima (Eq. 3.1-3.2).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from gaitfsr.fsr.ocp.problem import FSRFormulation, StanceHeel
from gaitfsr.fsr.ocp.protocols import JointActuators, SwingDynamics
from gaitfsr.model import actuators as act
from gaitfsr.model import contact as con
from gaitfsr.model.actuators import activation_rate, passive_torques
from gaitfsr.model.anthropometry import BodyParameters
from gaitfsr.model.backend import CASADI
from gaitfsr.model.dynamics import SwingModel
from gaitfsr.model.perturbation import Perturbation
from gaitfsr.types import FloatArray


@dataclass(frozen=True, slots=True)
class Smoothing:
    """Smooth stand-ins for the kinks of Eq. 3.1's torque maxima, for a Newton solver.

    Anderson et al.'s curves (``gaitfsr.model.actuators``) switch branches at zero joint
    speed, clip the angle factor at 0 and hold the eccentric factor beyond a speed; the
    switch of Eq. 3.1 at ``a = 0`` is a kink too. IPOPT needs twice-differentiable
    functions, so each switch becomes a softplus of width: ``speed_rad_s`` (branches and
    eccentric hold), ``angle_factor`` (the cosine's clip at 0), ``activation`` (a+ and a-
    as ``(a +/- sqrt(a^2 + eps^2)) / 2``). Away from the switches the torques are the
    model's to within 0.1 % (docs/fsr.md).
    """

    speed_rad_s: float = 0.05
    angle_factor: float = 0.01
    activation: float = 1e-3


def softplus(x: Any, width: float) -> Any:
    """width * log(1 + exp(x / width)), written so that it cannot overflow."""
    z = x / width
    return width * (ca.fmax(z, 0) + ca.log1p(ca.exp(-ca.fabs(z))))


@dataclass(frozen=True, slots=True, eq=False)
class ModelActuators:
    """:class:`~gaitfsr.fsr.ocp.protocols.JointActuators` over ``gaitfsr.model.actuators``:
    Anderson et al. (2007) maxima (same coefficients) with :class:`Smoothing` of their
    switches, passive moments and Eq. 3.2 activation from the model module itself."""

    params: Any
    rom: Any
    source: str
    smoothing: Smoothing = field(default_factory=Smoothing)

    def _direction(self, phi: Any, omega: Any, surface: Any) -> Any:
        sm = self.smoothing

        def c(v: Any) -> Any:
            return ca.DM(np.asarray(v, dtype=float))

        c4, c5, c6 = (
            c(surface.omega_75_rad_s),
            c(surface.omega_50_rad_s),
            c(surface.eccentric_slope_s_rad),
        )
        arg = c(surface.width) * (phi - c(surface.peak_angle_rad))
        angle = softplus(ca.cos(arg), sm.angle_factor)

        def hill(w: Any) -> Any:
            return (2 * c4 * c5 + w * (c5 - 3 * c4)) / (2 * c4 * c5 + w * (2 * c5 - 4 * c4))

        w_conc = softplus(omega, sm.speed_rad_s)
        hold_values = np.asarray(surface.eccentric_hold_rad_s, dtype=float)
        hold = c(hold_values)
        w_ecc = hold - softplus(hold - softplus(-omega, sm.speed_rad_s), sm.speed_rad_s)
        w_ecc = w_ecc * c(hold_values > 0)  # a zero hold means a constant factor of 1
        velocity = hill(w_conc) * hill(w_ecc) * (1 + c6 * w_ecc)
        return c(surface.peak_torque_nm) * angle * velocity

    def torque(self, a: Any, phi: Any, phid: Any) -> Any:

        eps = self.smoothing.activation
        a_pos = 0.5 * (a + ca.sqrt(a * a + eps * eps))
        a_neg = a_pos - a
        t_pos = self._direction(phi, phid, self.params.flexion)
        t_neg = self._direction(phi, -phid, self.params.extension)
        return a_pos * t_pos - a_neg * t_neg + passive_torques(phi, phid, self.params, xp=CASADI)

    def activation_rate(self, u: Any, a: Any) -> Any:

        return activation_rate(u, a, self.params, xp=CASADI)

    def range_of_motion_rad(self) -> tuple[FloatArray, FloatArray]:
        return np.asarray(self.rom.lower_rad, dtype=float), np.asarray(self.rom.upper_rad)

    def max_joint_speed_rad_s(self) -> FloatArray:
        return np.asarray(self.rom.max_velocity_rad_s, dtype=float)


def body_model(
    body: BodyParameters, perturbation: Perturbation, formulation: FSRFormulation
) -> tuple[SwingDynamics, JointActuators]:
    """The seven-segment model (``gaitfsr.model``) behind the solver's protocols.

    With ``StanceHeel.BODY_MODEL`` the contact elements of Eq. A1-A2 are on; with the
    rigid heel they are off (the heel's unilateral support is then part of the NLP).
    """

    params = act.actuator_parameters(body)
    contact = None
    if formulation.stance_heel is StanceHeel.BODY_MODEL:
        contact = con.contact_parameters(body)
    model = SwingModel(body, contact=contact, pivot_xy_m=perturbation.pivot_xy_m)
    rom = act.range_of_motion(body)
    return model, ModelActuators(params, rom, _source(params, rom))


def actuator_source(body: BodyParameters) -> str:
    """Where :func:`body_model`'s torque limits and range of motion come from (a
    region's inputs name it), without building the model."""
    return _source(act.actuator_parameters(body), act.range_of_motion(body))


def _source(params: act.ActuatorParameters, rom: act.RangeOfMotion) -> str:
    return f"{params.source}; range of motion: {rom.source}"
