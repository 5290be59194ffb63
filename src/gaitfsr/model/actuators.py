"""Joint-torque actuators: activation dynamics (Eq. 3.2, or Eq. 2.3 as an option), the
torque of Eq. 3.1 bounded by angle- and velocity-dependent maximum torques, passive joint
moments and physiological ranges of motion.

Maximum voluntary torques follow Anderson, Madigan & Nussbaum (2007, J Biomech 40:3105),
their Table 3 means by joint, direction, sex and age group (packaged as
``gaitfsr/data/anderson2007_strength.csv``). For one direction of one joint, with ``theta``
the joint angle (rad, flexion/dorsiflexion positive) and ``omega`` the angular velocity in
the *concentric* sense of that direction (rad/s):

    T(theta, omega) = C1 W H cos(C2 (theta - C3)) f_v(omega)
    f_v(omega) = (2 C4 C5 + omega (C5 - 3 C4)) / (2 C4 C5 + omega (2 C5 - 4 C4))   omega >= 0
    f_v(omega) = f_v(|omega|) (1 + C6 |omega|)                                        omega < 0

with W the body weight (N) and H the height (m). Where Anderson's formulas leave their
measured range the module bounds them (docs/actuators.md): the cosine argument is clipped
to [-pi/2, pi/2], the concentric factor is 0 beyond its zero crossing ``omega_max``, and
the eccentric factor is held at its first maximum, at most :data:`ECCENTRIC_CAP`.

Joint order is :class:`gaitfsr.model.indices.Joint`; joint angles and velocities are those
of :mod:`gaitfsr.model.joints`; a positive torque increases its joint angle. Every function
takes ``xp`` (numpy or CasADi) so simulators and optimizer share one set of equations.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from importlib import resources
from typing import Any

import casadi as ca
import numpy as np

from gaitfsr.choices import Choice
from gaitfsr.errors import InputError, require_finite_positive
from gaitfsr.model.anthropometry import BodyParameters, StrengthProfile
from gaitfsr.model.backend import NUMPY, Ops
from gaitfsr.model.indices import Joint
from gaitfsr.types import FloatArray

#: Gravity of Anderson et al.'s normalization of C1 (torque / (m g H)), m/s^2.
ANDERSON_GRAVITY_M_S2 = 9.81
#: Upper bound of the eccentric torque-velocity factor: the asymptotic eccentric/isometric
#: ratio 1.4 of Yeadon, King & Wilson (2006, J Biomech 39:476) and the upper eccentric
#: multiplier of Millard et al.'s fit of Anderson 2007 (RBDL torque muscles).
ECCENTRIC_CAP = 1.4
#: Eq. 3.2 time constant, s: the activation time constant of Thelen (2003, J Biomech Eng
#: 125:70), 15 ms.
THELEN_ACTIVATION_S = 0.015
#: Eq. 2.3 option: rise and fall (deactivation) time constants of Thelen (2003), s.
THELEN_RISE_S = 0.015
THELEN_FALL_S = 0.050

_STRENGTH_FILE = "anderson2007_strength.csv"
_LIMITS_FILE = "joint_limits.csv"
_JOINT_NAME: dict[Joint, str] = {
    Joint.RIGHT_ANKLE: "ankle",
    Joint.RIGHT_KNEE: "knee",
    Joint.RIGHT_HIP: "hip",
    Joint.LEFT_HIP: "hip",
    Joint.LEFT_KNEE: "knee",
    Joint.LEFT_ANKLE: "ankle",
}
_PROFILE_ROW: dict[StrengthProfile, tuple[str, str]] = {
    StrengthProfile.YOUNG_MALE: ("male", "young"),
    StrengthProfile.YOUNG_FEMALE: ("female", "young"),
    StrengthProfile.MIDDLE_MALE: ("male", "middle"),
    StrengthProfile.MIDDLE_FEMALE: ("female", "middle"),
    StrengthProfile.OLDER_MALE: ("male", "older"),
    StrengthProfile.OLDER_FEMALE: ("female", "older"),
}
_COEFFICIENTS = ("c1", "c2", "c3", "c4", "c5", "c6", "b1", "k1", "b2", "k2")


class ActivationModel(Choice, what="activation model"):
    """Which first-order activation law drives ``a`` from the excitation ``u``."""

    #: Eq. 3.2 (the model of thesis ch. 3): ``da/dt = (u - a) / t_act``.
    LINEAR = "eq-3.2"
    #: Eq. 2.3, read as Anderson & Pandy's rise/fall law (docs/actuators.md):
    #: ``da/dt = (u - a) (|u| / tau_rise + 1 / tau_fall)``.
    RISE_FALL = "eq-2.3"


@dataclass(frozen=True, slots=True)
class TorqueSurface:
    """Anderson et al. (2007) coefficients for one direction of the six joints, arrays (6,).

    ``peak_torque_nm`` is C1 W H times the strength scale; ``omega_max_rad_s`` is the
    concentric zero crossing (``inf`` when the curve has none); ``eccentric_hold_rad_s``
    is the eccentric speed beyond which the eccentric factor is held constant.
    """

    peak_torque_nm: FloatArray
    width: FloatArray
    peak_angle_rad: FloatArray
    omega_75_rad_s: FloatArray
    omega_50_rad_s: FloatArray
    eccentric_slope_s_rad: FloatArray
    omega_max_rad_s: FloatArray
    eccentric_hold_rad_s: FloatArray


@dataclass(frozen=True, slots=True)
class ActuatorParameters:
    """Everything Eq. 3.1-3.2 and the passive moments need, joint order :class:`Joint`.

    ``flexion`` acts in the +phi direction (flexion, dorsiflexion), ``extension`` in -phi.
    Passive moments: ``b1 e^{k1 phi} + b2 e^{k2 phi}`` (+phi positive, Anderson et al.'s
    flexion rows) minus ``passive_damping_nms_per_rad * phid``.
    """

    strength: StrengthProfile
    strength_scale: float
    flexion: TorqueSurface
    extension: TorqueSurface
    passive_b1_nm: FloatArray
    passive_k1_per_rad: FloatArray
    passive_b2_nm: FloatArray
    passive_k2_per_rad: FloatArray
    passive_damping_nms_per_rad: float
    activation: ActivationModel
    activation_time_s: float
    rise_time_s: float
    fall_time_s: float
    source: str


@dataclass(frozen=True, slots=True)
class RangeOfMotion:
    """Physiological joint limits, arrays (6,) in :class:`Joint` order."""

    lower_rad: FloatArray
    upper_rad: FloatArray
    max_velocity_rad_s: FloatArray
    source: str


def _data_rows(name: str) -> list[dict[str, str]]:
    text = resources.files("gaitfsr").joinpath("data", name).read_text(encoding="utf-8")
    lines = [line for line in text.splitlines() if line and not line.startswith("#")]
    return list(csv.DictReader(lines))


def anderson2007_table() -> dict[tuple[str, str, str, str], dict[str, float]]:
    """The packaged Table 3: ``{(joint, direction, sex, age_group): {"c1": ..., ...}}``."""
    table: dict[tuple[str, str, str, str], dict[str, float]] = {}
    for row in _data_rows(_STRENGTH_FILE):
        key = (row["joint"], row["direction"], row["sex"], row["age_group"])
        table.setdefault(key, {})[row["parameter"]] = float(row["value"])
    for key, values in table.items():
        missing = set(_COEFFICIENTS) - set(values)
        if missing:
            raise InputError(f"{_STRENGTH_FILE}: row {key} lacks {sorted(missing)}")
    return table


def _velocity_factor_concentric(w: FloatArray, c4: FloatArray, c5: FloatArray) -> FloatArray:
    num = 2 * c4 * c5 + w * (c5 - 3 * c4)
    den = 2 * c4 * c5 + w * (2 * c5 - 4 * c4)
    return np.asarray(num / den, dtype=float)


def _omega_max(c4: float, c5: float) -> float:
    return 2 * c4 * c5 / (3 * c4 - c5) if 3 * c4 > c5 else math.inf


def _eccentric_hold(c4: float, c5: float, c6: float) -> float:
    """First maximum of ``f_v(w) (1 + C6 w)`` for w >= 0, or where it reaches the cap."""
    w_end = min(_omega_max(c4, c5), 60.0)
    w = np.linspace(0.0, w_end, 60_001)
    h = _velocity_factor_concentric(w, np.array(c4), np.array(c5)) * (1 + c6 * w)
    falling = np.nonzero(np.diff(h) <= 0)[0]
    capped = np.nonzero(h >= ECCENTRIC_CAP)[0]
    first = min(
        int(falling[0]) if falling.size else len(w) - 1,
        int(capped[0]) if capped.size else len(w) - 1,
    )
    return float(w[first])


def _surface(
    table: dict[tuple[str, str, str, str], dict[str, float]],
    direction: str,
    sex: str,
    age: str,
    torque_scale_nm: float,
) -> TorqueSurface:
    rows = [table[(_JOINT_NAME[j], direction, sex, age)] for j in Joint]

    def col(name: str) -> FloatArray:
        return np.array([r[name] for r in rows], dtype=float)

    c4, c5, c6 = col("c4"), col("c5"), col("c6")
    return TorqueSurface(
        peak_torque_nm=col("c1") * torque_scale_nm,
        width=col("c2"),
        peak_angle_rad=col("c3"),
        omega_75_rad_s=c4,
        omega_50_rad_s=c5,
        eccentric_slope_s_rad=c6,
        omega_max_rad_s=np.array([_omega_max(a, b) for a, b in zip(c4, c5, strict=True)]),
        eccentric_hold_rad_s=np.array(
            [_eccentric_hold(a, b, c) for a, b, c in zip(c4, c5, c6, strict=True)]
        ),
    )


def actuator_parameters(
    body: BodyParameters,
    *,
    activation: ActivationModel | str = ActivationModel.LINEAR,
    activation_time_s: float = THELEN_ACTIVATION_S,
    rise_time_s: float = THELEN_RISE_S,
    fall_time_s: float = THELEN_FALL_S,
    passive_damping_nms_per_rad: float = 0.0,
) -> ActuatorParameters:
    """Actuators of ``body``: Anderson et al. (2007) torques for ``body.strength``, scaled
    by the body's weight, height and ``body.strength_scale`` (Eq. 3.1), with the chosen
    activation law (Eq. 3.2 by default; Eq. 2.3 as ``activation="eq-2.3"``).

    ``passive_damping_nms_per_rad`` adds viscous joint damping; Anderson et al.'s passive
    moments are purely elastic, hence the default 0 (docs/actuators.md).
    """
    model = ActivationModel.parse(activation)
    t_act = require_finite_positive("activation_time_s", activation_time_s, "s")
    t_rise = require_finite_positive("rise_time_s", rise_time_s, "s")
    t_fall = require_finite_positive("fall_time_s", fall_time_s, "s")
    damping = float(passive_damping_nms_per_rad)
    if not (damping >= 0.0 and math.isfinite(damping)):
        raise InputError(
            f"passive_damping_nms_per_rad must be a finite number >= 0 N m s/rad, "
            f"got {passive_damping_nms_per_rad!r}"
        )
    sex, age = _PROFILE_ROW[body.strength]
    table = anderson2007_table()
    scale = body.mass_kg * ANDERSON_GRAVITY_M_S2 * body.height_m * body.strength_scale
    passive = [table[(_JOINT_NAME[j], "flexion", sex, age)] for j in Joint]
    return ActuatorParameters(
        strength=body.strength,
        strength_scale=body.strength_scale,
        flexion=_surface(table, "flexion", sex, age, scale),
        extension=_surface(table, "extension", sex, age, scale),
        passive_b1_nm=np.array([r["b1"] for r in passive]),
        passive_k1_per_rad=np.array([r["k1"] for r in passive]),
        passive_b2_nm=np.array([r["b2"] for r in passive]),
        passive_k2_per_rad=np.array([r["k2"] for r in passive]),
        passive_damping_nms_per_rad=damping,
        activation=model,
        activation_time_s=t_act,
        rise_time_s=t_rise,
        fall_time_s=t_fall,
        source=(
            "Anderson, Madigan & Nussbaum 2007 (Table 3) torques and passive moments; "
            f"activation {model.value} with Thelen 2003 time constants"
        ),
    )


def _const(values: FloatArray, like: Any) -> Any:
    """Per-joint constants shaped to combine with ``like``: (6,) for numpy, 6x1 for CasADi."""
    if isinstance(like, ca.SX | ca.MX | ca.DM):
        return ca.DM(np.asarray(values, dtype=float))
    return values


def _abs(x: Any, xp: Ops) -> Any:
    return xp.fmax(x, -x)


def _direction_torque(phi: Any, omega_concentric: Any, surface: TorqueSurface, xp: Ops) -> Any:
    """Anderson et al.'s T(theta, omega) >= 0 for one direction (see the module doc)."""

    def c(values: FloatArray) -> Any:
        return _const(values, phi)

    c4, c5, c6 = (
        c(surface.omega_75_rad_s),
        c(surface.omega_50_rad_s),
        c(surface.eccentric_slope_s_rad),
    )
    half_pi = math.pi / 2
    arg = c(surface.width) * (phi - c(surface.peak_angle_rad))
    angle_factor = xp.cos(xp.fmin(xp.fmax(arg, -half_pi), half_pi))
    w_max = c(np.minimum(surface.omega_max_rad_s, 1e12))
    w_conc = xp.fmin(xp.fmax(omega_concentric, 0.0), w_max)
    w_ecc = xp.fmin(xp.fmax(-omega_concentric, 0.0), c(surface.eccentric_hold_rad_s))

    def hill(w: Any) -> Any:
        return (2 * c4 * c5 + w * (c5 - 3 * c4)) / (2 * c4 * c5 + w * (2 * c5 - 4 * c4))

    eccentric = xp.fmin(hill(w_ecc) * (1 + c6 * w_ecc), ECCENTRIC_CAP)
    velocity_factor = xp.if_else(omega_concentric >= 0, hill(w_conc), eccentric)
    return c(surface.peak_torque_nm) * angle_factor * velocity_factor


def max_torques(
    phi: Any, phid: Any, params: ActuatorParameters, xp: Ops = NUMPY
) -> tuple[Any, Any]:
    """Magnitudes (>= 0, N m) of the largest torques in the +phi and -phi directions.

    ``t_pos`` (flexion/dorsiflexion) is concentric when ``phid > 0``; ``t_neg``
    (extension/plantarflexion) is concentric when ``phid < 0``. Shapes (6,), (n, 6) or
    CasADi 6x1.
    """
    t_pos = _direction_torque(phi, phid, params.flexion, xp)
    t_neg = _direction_torque(phi, -phid, params.extension, xp)
    return t_pos, t_neg


def active_torques(a: Any, phi: Any, phid: Any, params: ActuatorParameters, xp: Ops = NUMPY) -> Any:
    """Eq. 3.1: ``tau = a T^E`` for ``a >= 0`` and ``a T^I`` for ``a < 0``, N m (6,).

    ``T^E`` is the maximum torque in the +phi direction and ``T^I`` that in -phi (both
    >= 0), so ``a = 1`` is a maximal flexion/dorsiflexion effort and ``a = -1`` a maximal
    extension/plantarflexion effort.
    """
    t_pos, t_neg = max_torques(phi, phid, params, xp)
    return xp.if_else(a >= 0, a * t_pos, a * t_neg)


def passive_torques(phi: Any, phid: Any, params: ActuatorParameters, xp: Ops = NUMPY) -> Any:
    """Passive joint moments, N m (6,), positive increasing phi (Anderson et al. 2007)."""
    b1, k1 = _const(params.passive_b1_nm, phi), _const(params.passive_k1_per_rad, phi)
    b2, k2 = _const(params.passive_b2_nm, phi), _const(params.passive_k2_per_rad, phi)
    elastic = b1 * xp.exp(k1 * phi) + b2 * xp.exp(k2 * phi)
    return elastic - params.passive_damping_nms_per_rad * phid


def activation_rate(u: Any, a: Any, params: ActuatorParameters, xp: Ops = NUMPY) -> Any:
    """``da/dt`` (6,), with -1 <= u, a <= 1.

    Eq. 3.2 (default): ``(u - a) / t_act``. Eq. 2.3 option: ``(u - a) (|u| / tau_rise +
    1 / tau_fall)``, Anderson & Pandy's law extended to signed excitations through |u|
    (docs/actuators.md). Numeric excitations outside [-1, 1] raise :class:`InputError`.
    """
    if isinstance(u, np.ndarray | float | int):
        u_arr = np.asarray(u, dtype=float)
        if np.any(~np.isfinite(u_arr)) or np.any(np.abs(u_arr) > 1.0 + 1e-12):
            raise InputError(
                "excitation u must lie in [-1, 1] (Eq. 3.2); got values up to "
                f"{float(np.nanmax(np.abs(u_arr))):g}; clip the controls"
            )
    if params.activation is ActivationModel.LINEAR:
        return (u - a) / params.activation_time_s
    return (u - a) * (_abs(u, xp) / params.rise_time_s + 1.0 / params.fall_time_s)


def range_of_motion(body: BodyParameters) -> RangeOfMotion:
    """Physiological ranges of motion (AAOS norms, packaged ``joint_limits.csv``) and
    angular-velocity limits: per joint, the smallest concentric zero-torque speed
    ``omega_max`` of Anderson et al.'s curves for ``body.strength`` (docs/actuators.md).
    """
    limits = {(r["joint"], r["bound"]): r for r in _data_rows(_LIMITS_FILE)}

    def angle(joint: Joint, bound: str) -> float:
        row = limits[(_JOINT_NAME[joint], bound)]
        if row["unit"] != "deg":
            raise InputError(f"{_LIMITS_FILE}: unit of {row} must be deg")
        return math.radians(float(row["value"]))

    params = actuator_parameters(body)
    speeds = np.minimum(params.flexion.omega_max_rad_s, params.extension.omega_max_rad_s)
    if not np.all(np.isfinite(speeds)):
        raise InputError("Anderson 2007 table gives no finite maximum speed for a joint")
    return RangeOfMotion(
        lower_rad=np.array([angle(j, "lower") for j in Joint]),
        upper_rad=np.array([angle(j, "upper") for j in Joint]),
        max_velocity_rad_s=speeds,
        source=(
            "angles: AAOS 1965 (Greene & Heckman 1994); speeds: concentric zero-torque "
            "velocity of Anderson, Madigan & Nussbaum 2007"
        ),
    )


__all__ = [
    "ECCENTRIC_CAP",
    "ActivationModel",
    "ActuatorParameters",
    "RangeOfMotion",
    "TorqueSurface",
    "activation_rate",
    "active_torques",
    "actuator_parameters",
    "anderson2007_table",
    "max_torques",
    "passive_torques",
    "range_of_motion",
]
