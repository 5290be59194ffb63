"""Foot-ground contact: Eq. A1-A2 spring-damper elements along each sole, with friction.

Each sole carries ``n`` elements, equally spaced from heel to toe (thesis Appendix A,
Fig. A1). Element ``i`` at height ``p`` (m) above the moving BOS surface, with velocity
``(v_t, v_n)`` relative to it (BOS frame: +x walking direction along the surface, +y its
normal), feels the normal force of Eq. A1-A2,

    F_raw = A e^{-1150 (p - y0)} - 100 v_n g(p),   g(p) = 1 / (1 + 10 e^{500 (p - g0)}),

with y0 = 0.0065905 m and g0 = 0.02 m, made non-negative by a smooth clamp (below), and a
Brown & McPhee (2016) regularized Coulomb-Stribeck friction force along the surface.
Every constant, the scaling of ``A`` with the element count and the clamp are documented,
with sources, in ``docs/contact.md``.

The functions take ``xp`` (:data:`gaitfsr.model.backend.NUMPY` or ``CASADI``) so that the
simulators and the optimizer evaluate the same equations on arrays or symbols.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from gaitfsr.choices import Choice
from gaitfsr.errors import InputError, require_finite_positive, require_in_range
from gaitfsr.model.anthropometry import BodyParameters, FootGeometry
from gaitfsr.model.backend import NUMPY, Ops
from gaitfsr.types import FloatArray
from gaitfsr.units import G

#: Eq. A1: exponent of the spring term, 1/m (thesis Appendix A).
THESIS_DECAY_PER_M = 1150.0
#: Eq. A1: height at which one element's spring force equals A, m (thesis Appendix A).
THESIS_OFFSET_M = 0.0065905
#: Eq. A1: damping coefficient of one element, N s/m (thesis Appendix A).
THESIS_DAMPING_N_S_PER_M = 100.0
#: Eq. A2: height at which damping "starts", m (thesis Appendix A).
THESIS_DAMPING_ONSET_M = 0.02
#: Eq. A2: steepness of the damping gate, 1/m (thesis Appendix A).
THESIS_DAMPING_STEEPNESS_PER_M = 500.0
#: Eq. A2: the factor 10 in the gate's denominator (thesis Appendix A).
THESIS_DAMPING_GATE_FACTOR = 10.0

#: Per-element A of the exponential spring, N: the default ``d1`` of F. C. Anderson's
#: exponential contact spring (Simbody ``ExponentialSpringParameters``, after Anderson &
#: Pandy 1999), which shares the thesis's 1150 /m and y0 = 0.0065905 m and matches its
#: remark that the force becomes significant (> 0.5 N) below y0.
ANDERSON_ELEMENT_AMPLITUDE_N = 0.5336
#: Number of elements per sole for which :data:`ANDERSON_ELEMENT_AMPLITUDE_N` is used per
#: element; it fixes the total law ``A_total = 10 * 0.5336 N`` (docs/contact.md).
DEFAULT_N_ELEMENTS = 10
#: Total spring amplitude of one sole, N; each element gets ``A_total / n``.
DEFAULT_TOTAL_AMPLITUDE_N = DEFAULT_N_ELEMENTS * ANDERSON_ELEMENT_AMPLITUDE_N
#: Normal force of one sole (all elements together) above which each element's exponential
#: continues linearly (C1), N: Simbody's default maximum normal force of one exponential
#: spring (100 kN) times :data:`DEFAULT_N_ELEMENTS`, shared out like A (count-invariant).
DEFAULT_TOTAL_FORCE_CAP_N = DEFAULT_N_ELEMENTS * 1.0e5
#: Force scale added to the spring force in the exponential clamp's exponent, N. Without
#: it the clamp's curvature in the normal velocity, (100 g(p))^2 / S(p), grows without
#: bound as S -> 0 (e^{150 p}: 1e46 at 0.6 m), and CasADi's Hessians of a foot well above
#: the ground were NaN (0 x inf), which stopped IPOPT with ``StanceHeel.BODY_MODEL``. With
#: it the curvature stays below (100 g)^2 / floor and a separating element may pull by at
#: most this much (~1e-9 body weights): nothing a simulation or a cost can notice.
CLAMP_FLOOR_N = 1e-6

#: Brown & McPhee (2016) friction: static and dynamic coefficients (Simbody/OpenSim
#: exponential-spring defaults by F. C. Anderson: mu_s = 0.7, mu_k = 0.5).
DEFAULT_MU_STATIC = 0.7
DEFAULT_MU_DYNAMIC = 0.5
#: Brown & McPhee (2016) transition (Stribeck) velocity, m/s.
DEFAULT_TRANSITION_VELOCITY_M_S = 0.01

_MAX_ELEMENTS = 200


class NormalClamp(Choice, what="clamp"):
    """How the non-physical pulling force of Eq. A1's damping term is handled."""

    #: With ``S`` the spring term and ``D`` the damping term of Eq. A1: ``F = S + D`` when
    #: ``D >= 0`` (approaching or at rest: Eq. A1 exactly), ``F = S + S'(e^{D/S'} - 1)``
    #: with ``S' = S + CLAMP_FLOOR_N`` when ``D < 0`` (separating): never below
    #: ``-CLAMP_FLOOR_N``, C1 in the velocity, still dissipative, and -> 0 in the air.
    EXPONENTIAL = "exponential"
    #: Eq. A1 verbatim: the damping term may pull the foot toward the ground.
    NONE = "none"


class FrictionModel(Choice, what="friction"):
    """Horizontal (tangential) force model of an element."""

    #: Brown & McPhee (2016, J Comput Nonlinear Dyn 11:054502), dry part:
    #: ``f_t = -F_n [mu_d tanh(4 r) + (mu_s - mu_d) r / (r^2/4 + 3/4)^2]``, ``r = v_t/v_s``.
    BROWN_MCPHEE = "brown-mcphee"
    #: No tangential force (frictionless surface).
    NONE = "none"


@dataclass(frozen=True, slots=True)
class ContactParameters:
    """Constants of the sole elements of one foot (thesis Eq. A1-A2 and a friction law).

    ``element_amplitude_n`` is A of Eq. A1 for *one* element: ``total_amplitude_n /
    n_elements``, so that a flat foot's total force law does not depend on the count.
    """

    n_elements: int
    total_amplitude_n: float
    decay_per_m: float
    offset_m: float
    damping_n_s_per_m: float
    damping_onset_m: float
    damping_steepness_per_m: float
    damping_gate_factor: float
    total_force_cap_n: float
    clamp: NormalClamp
    friction: FrictionModel
    mu_static: float
    mu_dynamic: float
    transition_velocity_m_s: float
    source: str

    @property
    def element_amplitude_n(self) -> float:
        """A of Eq. A1 for one element, N."""
        return self.total_amplitude_n / self.n_elements

    @property
    def element_force_cap_n(self) -> float:
        """Spring force of one element where its exponential turns linear, N."""
        return self.total_force_cap_n / self.n_elements

    @property
    def cap_exponent(self) -> float:
        """Exponent ``z`` above which ``A e^z`` continues linearly (``A e^z = cap``)."""
        return math.log(self.total_force_cap_n / self.total_amplitude_n)

    def static_height_m(self, load_n: float) -> float:
        """Height at which a flat, resting sole carries ``load_n`` on its n elements.

        The analytic inversion of Eq. A1 with v = 0: ``p = y0 - ln(load / A_total) / k``.
        """
        load = require_finite_positive("load_n", load_n, "N")
        z = math.log(load / self.total_amplitude_n)
        if z > self.cap_exponent:
            raise InputError(
                f"load_n={load_n!r} N exceeds the elements' force cap "
                f"({self.total_force_cap_n:g} N for the sole)"
            )
        return self.offset_m - z / self.decay_per_m

    def to_dict(self) -> dict[str, object]:
        """JSON-ready record of every constant."""
        return {
            "n_elements": self.n_elements,
            "total_amplitude_n": self.total_amplitude_n,
            "element_amplitude_n": self.element_amplitude_n,
            "decay_per_m": self.decay_per_m,
            "offset_m": self.offset_m,
            "damping_n_s_per_m": self.damping_n_s_per_m,
            "damping_onset_m": self.damping_onset_m,
            "damping_steepness_per_m": self.damping_steepness_per_m,
            "damping_gate_factor": self.damping_gate_factor,
            "total_force_cap_n": self.total_force_cap_n,
            "clamp": self.clamp.value,
            "friction": self.friction.value,
            "mu_static": self.mu_static,
            "mu_dynamic": self.mu_dynamic,
            "transition_velocity_m_s": self.transition_velocity_m_s,
            "source": self.source,
        }


def contact_parameters(
    body: BodyParameters,
    n_elements: int = DEFAULT_N_ELEMENTS,
    *,
    total_amplitude_n: float = DEFAULT_TOTAL_AMPLITUDE_N,
    clamp: NormalClamp | str = NormalClamp.EXPONENTIAL,
    friction: FrictionModel | str = FrictionModel.BROWN_MCPHEE,
    mu_static: float = DEFAULT_MU_STATIC,
    mu_dynamic: float = DEFAULT_MU_DYNAMIC,
    transition_velocity_m_s: float = DEFAULT_TRANSITION_VELOCITY_M_S,
) -> ContactParameters:
    """The thesis's contact constants (Eq. A1-A2) for ``n_elements`` elements per sole.

    ``A`` per element is ``total_amplitude_n / n_elements`` (docs/contact.md). ``body`` is
    checked for consistency: the default elements must be able to carry the body's weight
    below their force cap.
    """
    if isinstance(n_elements, bool) or not isinstance(n_elements, int | np.integer):
        raise InputError(f"n_elements must be an integer, got {n_elements!r}")
    if not 2 <= int(n_elements) <= _MAX_ELEMENTS:
        raise InputError(
            f"n_elements must lie in [2, {_MAX_ELEMENTS}] (heel and toe at least), "
            f"got {n_elements!r}"
        )
    total = require_finite_positive("total_amplitude_n", total_amplitude_n, "N")
    mu_s = float(require_in_range("mu_static", mu_static, 0.0, 3.0))
    mu_d = float(require_in_range("mu_dynamic", mu_dynamic, 0.0, 3.0))
    if mu_d > mu_s:
        raise InputError(
            f"mu_dynamic ({mu_d:g}) must not exceed mu_static ({mu_s:g}); "
            "set them equal for plain Coulomb friction"
        )
    v_s = require_finite_positive("transition_velocity_m_s", transition_velocity_m_s, "m/s")
    clamp_kind = NormalClamp.parse(clamp)
    friction_kind = FrictionModel.parse(friction)
    params = ContactParameters(
        n_elements=int(n_elements),
        total_amplitude_n=total,
        decay_per_m=THESIS_DECAY_PER_M,
        offset_m=THESIS_OFFSET_M,
        damping_n_s_per_m=THESIS_DAMPING_N_S_PER_M,
        damping_onset_m=THESIS_DAMPING_ONSET_M,
        damping_steepness_per_m=THESIS_DAMPING_STEEPNESS_PER_M,
        damping_gate_factor=THESIS_DAMPING_GATE_FACTOR,
        total_force_cap_n=DEFAULT_TOTAL_FORCE_CAP_N,
        clamp=clamp_kind,
        friction=friction_kind,
        mu_static=mu_s,
        mu_dynamic=mu_d,
        transition_velocity_m_s=v_s,
        source=(
            "thesis Eq. A1-A2 (Anderson & Pandy 1999 form); A_total = 10 x 0.5336 N "
            "(Anderson's exponential spring, Simbody); friction Brown & McPhee 2016"
        ),
    )
    weight_n = body.mass_kg * G
    if math.log(weight_n / params.total_amplitude_n) > params.cap_exponent:
        raise InputError(
            f"total_amplitude_n={total:g} N is too small to carry the body's weight "
            f"({weight_n:.0f} N) below the element force cap; use a larger value"
        )
    return params


def element_points_in_foot(foot: FootGeometry, n_elements: int) -> FloatArray:
    """Element positions (n, 2) in the foot frame, equally spaced heel -> toe (Fig. A1).

    The foot frame is that of :class:`FootGeometry`: origin at the ankle, x along the
    sole toward the toe, y up; every element lies on the sole (y = -ankle height), the
    first at the heel point and the last at the toe point.
    """
    if isinstance(n_elements, bool) or not isinstance(n_elements, int | np.integer):
        raise InputError(f"n_elements must be an integer, got {n_elements!r}")
    if not 2 <= int(n_elements) <= _MAX_ELEMENTS:
        raise InputError(f"n_elements must lie in [2, {_MAX_ELEMENTS}], got {n_elements!r}")
    points = np.empty((int(n_elements), 2))
    points[:, 0] = np.linspace(foot.heel_x_m, foot.toe_x_m, int(n_elements))
    points[:, 1] = -foot.ankle_height_m
    return points


def damping_gate(height_m: Any, params: ContactParameters, xp: Ops = NUMPY) -> Any:
    """Eq. A2: g(p) = 1 / (1 + 10 e^{500 (p - g0)}).

    Evaluated as ``1 / (1 + e^z)`` with ``z = 500 (p - g0) + ln 10`` clipped at 700, which
    only matters above ~1.4 m where g < 1e-300 either way (no overflow).
    """
    z = params.damping_steepness_per_m * (height_m - params.damping_onset_m) + math.log(
        params.damping_gate_factor
    )
    return 1.0 / (1.0 + xp.exp(xp.fmin(z, 700.0)))


def spring_force(height_m: Any, params: ContactParameters, xp: Ops = NUMPY) -> Any:
    """Eq. A1's spring term ``A e^{-k (p - y0)}`` of one element, N (> 0).

    Above :attr:`ContactParameters.element_force_cap_n` the exponential continues along
    its tangent (C1 and monotone), so deep penetrations stay finite.
    """
    z = -params.decay_per_m * (height_m - params.offset_m)
    z_cap = params.cap_exponent
    excess = xp.fmax(z - z_cap, 0.0)
    return params.element_amplitude_n * xp.exp(xp.fmin(z, z_cap)) * (1.0 + excess)


def spring_energy_j(height_m: Any, params: ContactParameters, xp: Ops = NUMPY) -> Any:
    """Potential energy of one element's spring term, J: ``U(p) = int_p^inf S dp'``.

    ``-dU/dp = spring_force``; U -> 0 far above the surface. Used for energy balances.
    """
    z = -params.decay_per_m * (height_m - params.offset_m)
    z_cap = params.cap_exponent
    excess = xp.fmax(z - z_cap, 0.0)
    scale = params.element_amplitude_n / params.decay_per_m
    return scale * xp.exp(xp.fmin(z, z_cap)) * (1.0 + excess + 0.5 * excess * excess)


def normal_force(
    height_m: Any, normal_velocity_m_s: Any, params: ContactParameters, xp: Ops = NUMPY
) -> Any:
    """Normal force on the foot (+y of the BOS) of each element, N (Eq. A1-A2 + clamp)."""
    spring = spring_force(height_m, params, xp)
    damping = -params.damping_n_s_per_m * normal_velocity_m_s * damping_gate(height_m, params, xp)
    if params.clamp is NormalClamp.NONE:
        return spring + damping
    scale = spring + CLAMP_FLOOR_N
    pulling = xp.fmin(damping, 0.0) / scale
    return spring + xp.fmax(damping, 0.0) + scale * (xp.exp(pulling) - 1.0)


def friction_coefficient(
    tangential_velocity_m_s: Any, params: ContactParameters, xp: Ops = NUMPY
) -> Any:
    """Signed friction coefficient mu(v_t): the tangential force is ``-mu(v_t) F_n``.

    Brown & McPhee (2016), dry part: ``mu_d tanh(4 r) + (mu_s - mu_d) r / (r^2/4 +
    3/4)^2`` with ``r = v_t / v_s``; it is odd in ``v_t``, peaks at mu_s for ``|v_t| =
    v_s`` and tends to mu_d when sliding fast.
    """
    if params.friction is FrictionModel.NONE:
        return 0.0 * tangential_velocity_m_s
    r = tangential_velocity_m_s / params.transition_velocity_m_s
    stribeck = r / (0.25 * r * r + 0.75) ** 2
    return params.mu_dynamic * xp.tanh(4.0 * r) + (params.mu_static - params.mu_dynamic) * stribeck


def element_forces(
    height_m: Any,
    normal_velocity_m_s: Any,
    tangential_velocity_m_s: Any,
    params: ContactParameters,
    xp: Ops = NUMPY,
) -> tuple[Any, Any]:
    """Forces on the foot of each element, ``(f_t, f_n)``, in the BOS frame, N.

    Elementwise over arrays (any shape) or CasADi SX column vectors. ``height_m`` is the
    element's height above the (moving) BOS surface, the velocities are relative to the
    surface, all in BOS components (+x along the surface in the walking direction, +y
    its normal). ``f_n`` (along +y) follows Eq. A1-A2 with the clamp of ``params``;
    ``f_t`` (along +x) is the friction force ``-mu(v_t) f_n``.
    """
    f_n = normal_force(height_m, normal_velocity_m_s, params, xp)
    f_t = -friction_coefficient(tangential_velocity_m_s, params, xp) * f_n
    return f_t, f_n
