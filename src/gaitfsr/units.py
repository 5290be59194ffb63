"""Physical constants and the normalization of COM states (thesis Fig. 7).

Normalized quantities end in ``_nd``: positions are divided by the foot length FL
(0 at the stance toe, -1 at its heel), velocities by sqrt(g * body height).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from gaitfsr.errors import require_finite_positive
from gaitfsr.types import FloatArray as FloatArray  # re-exported: model/ imports it here

#: Gravitational acceleration used throughout, m/s^2 (thesis §2.7.2.1: 9.81).
G = 9.81


@dataclass(frozen=True, slots=True)
class Normalization:
    """The scales that make COM states dimensionless (thesis Fig. 7).

    ``foot_length_source`` records where FL came from (``"model"``, ``"measured"``,
    ``"user"``), since a normalized number never travels without its scales.
    """

    body_height_m: float
    foot_length_m: float
    foot_length_source: str = "model"
    gravity_m_s2: float = G

    def __post_init__(self) -> None:
        require_finite_positive("body_height_m", self.body_height_m, "m")
        require_finite_positive("foot_length_m", self.foot_length_m, "m")
        require_finite_positive("gravity_m_s2", self.gravity_m_s2, "m/s^2")

    @property
    def velocity_scale_m_s(self) -> float:
        """sqrt(g * body height), the velocity unit of ``v_nd``."""
        return math.sqrt(self.gravity_m_s2 * self.body_height_m)

    def position_to_nd(self, x_m: npt.ArrayLike) -> FloatArray:
        """Position relative to the stance toe (m) -> x_nd (foot lengths)."""
        return np.asarray(x_m, dtype=float) / self.foot_length_m

    def velocity_to_nd(self, v_m_s: npt.ArrayLike) -> FloatArray:
        """Velocity relative to the stance toe (m/s) -> v_nd."""
        return np.asarray(v_m_s, dtype=float) / self.velocity_scale_m_s

    def position_from_nd(self, x_nd: npt.ArrayLike) -> FloatArray:
        """x_nd (foot lengths) -> metres relative to the stance toe."""
        return np.asarray(x_nd, dtype=float) * self.foot_length_m

    def velocity_from_nd(self, v_nd: npt.ArrayLike) -> FloatArray:
        """v_nd -> m/s relative to the stance toe."""
        return np.asarray(v_nd, dtype=float) * self.velocity_scale_m_s

    def to_dict(self) -> dict[str, float | str]:
        """JSON-ready record of the scales."""
        return {
            "body_height_m": self.body_height_m,
            "foot_length_m": self.foot_length_m,
            "foot_length_source": self.foot_length_source,
            "gravity_m_s2": self.gravity_m_s2,
        }
