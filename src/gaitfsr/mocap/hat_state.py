"""The HAT's lean and angular rate at toe-off, measured from Plug-in-Gait markers.

The thesis's GA set "seven initial angular velocities, and seven initial angles"
(§3.3.1; Fig. 5: the initial state "obtained from experimental data"): the seventh
segment is the HAT (head, arms and trunk), the segment the model's hips are measured
against. Two measurements of its orientation in the progression plane:

- the **trunk axis**, mid hip joint centre to the shoulders (else mid C7-CLAV), as
  :mod:`gaitfsr.mocap.toe_off_state` measures it: the model's own HAT axis, against which
  the hip angles there are taken. Its lean is ``q_HAT - pi/2`` (counter-clockwise, i.e.
  backward, positive) and its rate the time derivative of ``q_HAT``;
- the **pelvis**, the line from mid PSIS to mid ASIS: its anterior tilt (ASIS below PSIS
  positive, as Plug-in-Gait's ``PelvisAngles`` X) and the tilt's rate. The pelvis is part
  of the rigid HAT of the model, so where the trunk is not seen its tilt rate, sign
  flipped (an anterior tilt is a forward, clockwise, lean), stands for the HAT's rate. Its
  absolute tilt is not the HAT's lean (the ASIS-PSIS line sits ~10 deg off the trunk
  axis), so no lean is taken from it.

:func:`pool_hat_state` pools the toe-offs of one participant into a
:class:`~gaitfsr.model.toe_off.HatState`: mean +/- ``BOX_SDS`` SD with the joints'
floors (3 deg, 0.5 rad/s; ``mocap/toe_off_state.py``).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

from gaitfsr.model.toe_off import HatState
from gaitfsr.types import FloatArray

#: Fewest toe-offs a HAT box is pooled from (as the joints').
MIN_TOE_OFFS = 3


def pelvic_tilt_rad(
    asis_mid: FloatArray, psis_mid: FloatArray, sagittal: Callable[[FloatArray], FloatArray]
) -> FloatArray:
    """Anterior pelvic tilt (n,), rad: the angle of the PSIS -> ASIS line below the
    forward horizontal of the progression plane (``sagittal`` maps (n, 3) lab points to
    (n, 2) forward/up), as Plug-in-Gait's ``PelvisAngles`` X (anterior tilt positive)."""
    d = sagittal(asis_mid) - sagittal(psis_mid)
    return np.asarray(np.unwrap(np.arctan2(-d[:, 1], d[:, 0])), dtype=float)


def _box(values: FloatArray, sds: float, floor: float) -> tuple[float, float] | None:
    ok = values[np.isfinite(values)]
    if ok.size < MIN_TOE_OFFS:
        return None
    return float(np.mean(ok)), max(sds * float(np.std(ok, ddof=1)), floor)


def pool_hat_state(
    lean_rad: Sequence[float] | FloatArray,
    rate_rad_s: Sequence[float] | FloatArray,
    pelvic_tilt_rate_rad_s: Sequence[float] | FloatArray,
    sds: float,
    angle_floor_rad: float,
    rate_floor_rad_s: float,
) -> tuple[HatState | None, str]:
    """The HAT box from the toe-offs' trunk lean and rate (NaN where the trunk was not
    seen), with the pelvis's tilt rate standing in for the rate where the trunk is not
    seen at enough toe-offs; and a phrase saying what it came from (empty when None)."""
    lean = _box(np.asarray(lean_rad, dtype=float), sds, angle_floor_rad)
    rate = _box(np.asarray(rate_rad_s, dtype=float), sds, rate_floor_rad_s)
    where = "HAT from the trunk axis (hip centres to shoulders)"
    if rate is None:
        rate = _box(-np.asarray(pelvic_tilt_rate_rad_s, dtype=float), sds, rate_floor_rad_s)
        where = "HAT rate from the pelvic tilt (ASIS/PSIS), its lean not held"
    if lean is None and rate is None:
        return None, ""
    state = HatState(
        lean_rad=None if lean is None else lean[0],
        lean_tolerance_rad=None if lean is None else lean[1],
        rate_rad_s=None if rate is None else rate[0],
        rate_tolerance_rad_s=None if rate is None else rate[1],
    )
    parts = []
    if lean is not None:
        parts.append(f"lean {math.degrees(lean[0]):.1f} +/- {math.degrees(lean[1]):.1f} deg")
    if rate is not None:
        parts.append(f"rate {rate[0]:.2f} +/- {rate[1]:.2f} rad/s")
    return state, f"{where}: {', '.join(parts)}"
