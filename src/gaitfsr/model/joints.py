"""Generalized coordinates and anatomical joint angles (one definition for the whole model).

Generalized coordinates ``q`` (shape ``(7,)``, order :class:`~gaitfsr.model.indices.Segment`)
are absolute segment angles, radians, measured counter-clockwise from the BOS (platform)
frame's +x axis (walking direction), each along a fixed segment axis:

- foot: heel -> toe along the sole (0 when the foot is flat on the BOS);
- shank: ankle -> knee; thigh: knee -> hip; HAT: hip -> shoulder (pi/2 when upright).

Anatomical joint angles (shape ``(6,)``, order :class:`~gaitfsr.model.indices.Joint`),
0 in upright standing with flat feet:

- hip flexion      = q_thigh - q_hat          (thigh forward of the trunk: > 0)
- knee flexion     = q_thigh - q_shank        (shank behind the thigh: > 0)
- ankle dorsiflexion = pi/2 - (q_shank - q_foot)  (shank leaning over the foot: > 0)

A joint torque ``tau_j`` is positive when it acts to *increase* its joint angle (flexion,
dorsiflexion), applied equal and opposite on the two segments. Because joint angles are
``phi = B q + c``, the generalized forces are ``Q = B^T tau`` (virtual work).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import numpy.typing as npt

from gaitfsr.model.indices import N_COORDINATES, N_JOINTS, Joint, Segment
from gaitfsr.types import FloatArray


def _joint_matrix() -> tuple[FloatArray, FloatArray]:
    b = np.zeros((N_JOINTS, N_COORDINATES))
    c = np.zeros(N_JOINTS)
    for thigh, hip in (
        (Segment.RIGHT_THIGH, Joint.RIGHT_HIP),
        (Segment.LEFT_THIGH, Joint.LEFT_HIP),
    ):
        b[hip, thigh], b[hip, Segment.HAT] = 1.0, -1.0
    for thigh, shank, knee in (
        (Segment.RIGHT_THIGH, Segment.RIGHT_SHANK, Joint.RIGHT_KNEE),
        (Segment.LEFT_THIGH, Segment.LEFT_SHANK, Joint.LEFT_KNEE),
    ):
        b[knee, thigh], b[knee, shank] = 1.0, -1.0
    for shank, foot, ankle in (
        (Segment.RIGHT_SHANK, Segment.RIGHT_FOOT, Joint.RIGHT_ANKLE),
        (Segment.LEFT_SHANK, Segment.LEFT_FOOT, Joint.LEFT_ANKLE),
    ):
        b[ankle, shank], b[ankle, foot] = -1.0, 1.0
        c[ankle] = math.pi / 2
    return b, c


#: ``phi = JOINT_MATRIX @ q + JOINT_OFFSET`` (joint angles from segment angles).
JOINT_MATRIX, JOINT_OFFSET = _joint_matrix()


def joint_angles(q: Any) -> Any:
    """Anatomical joint angles (6,) from segment angles (7,); numpy or CasADi."""
    return JOINT_MATRIX @ q + JOINT_OFFSET


def joint_velocities(qd: Any) -> Any:
    """Joint angular velocities (6,) from segment angular velocities (7,)."""
    return JOINT_MATRIX @ qd


def generalized_forces(tau: Any) -> Any:
    """Generalized forces (7,) of joint torques (6,): Q = B^T tau."""
    return JOINT_MATRIX.T @ tau


def segment_angles(
    stance_foot_rad: float,
    joint_rad: npt.ArrayLike,
    swing_foot_rad: float | None = None,
    hat_rad: float = math.pi / 2,
) -> FloatArray:
    """Segment angles from a HAT angle and joint angles (the inverse map, for postures).

    ``joint_rad`` is ordered by :class:`Joint`; ``stance_foot_rad`` is returned as given
    and is consistent with the right ankle angle only if the caller chose it so; the left
    foot follows from the left ankle unless ``swing_foot_rad`` is given.
    """
    phi = np.asarray(joint_rad, dtype=float)
    q = np.zeros(N_COORDINATES)
    q[Segment.HAT] = hat_rad
    q[Segment.RIGHT_THIGH] = hat_rad + phi[Joint.RIGHT_HIP]
    q[Segment.LEFT_THIGH] = hat_rad + phi[Joint.LEFT_HIP]
    q[Segment.RIGHT_SHANK] = q[Segment.RIGHT_THIGH] - phi[Joint.RIGHT_KNEE]
    q[Segment.LEFT_SHANK] = q[Segment.LEFT_THIGH] - phi[Joint.LEFT_KNEE]
    q[Segment.LEFT_FOOT] = (
        q[Segment.LEFT_SHANK] - math.pi / 2 + phi[Joint.LEFT_ANKLE]
        if swing_foot_rad is None
        else swing_foot_rad
    )
    q[Segment.RIGHT_FOOT] = stance_foot_rad
    return q
