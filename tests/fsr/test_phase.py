"""Phase sensitivity and the worst-phase FSR (fake point solver with a known phase effect)."""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from gaitfsr.errors import InputError
from gaitfsr.fsr.ocp.problem import Limit
from gaitfsr.fsr.points.status import PointStatus
from gaitfsr.fsr.sweep.cache import PointCache
from gaitfsr.fsr.sweep.conditions import Condition, perturbation_from_spec
from gaitfsr.fsr.sweep.engine import SweepSettings
from gaitfsr.fsr.sweep.executors import Outcome, SerialExecutor
from gaitfsr.fsr.sweep.phase import phase_conditions, phase_study
from gaitfsr.model.perturbation import PerturbationKind

EFFECT_ND = 0.04  # the lower limit moves by EFFECT_ND * sin(phase)
UPPER_GAIN = 0.1  # the upper limit is scaled by 1 - UPPER_GAIN * sin(phase) (through 0)


def lower_base(x: float) -> float:
    return -0.05 * x * x - 0.35 * x - 0.3


def upper_base(x: float) -> float:
    return -0.02 * x * x - 0.24 * x


def phased_point(spec: Mapping[str, Any]) -> Outcome:
    s = perturbation_from_spec(spec["perturbation"]).sinusoids[0]
    x = float(spec["x_nd"])
    if math.isclose(s.phase_rad, math.radians(270.0)) and x < -1.9:
        return Outcome(PointStatus.INFEASIBLE, {}, "phase 270 deg: no swing from here")
    shift = EFFECT_ND * math.sin(s.phase_rad)
    gain = 1.0 - UPPER_GAIN * math.sin(s.phase_rad)
    v = lower_base(x) + shift if spec["limit"] == "lower" else upper_base(x) * gain
    return Outcome(PointStatus.SOLVED, {"v_nd": v})


BASE = Condition("rot-1Hz-5deg", PerturbationKind.ROTATION, 1.0, amplitude_rad=math.radians(5))


def test_phase_conditions() -> None:
    got = phase_conditions(BASE, (0, 90, 180))
    assert [c.name for c in got] == [
        "rot-1Hz-5deg@0deg",
        "rot-1Hz-5deg@90deg",
        "rot-1Hz-5deg@180deg",
    ]
    assert got[1].perturbation().sinusoids[0].phase_rad == pytest.approx(math.pi / 2)
    with pytest.raises(InputError, match="repeats"):
        phase_conditions(BASE, (0, 360))
    with pytest.raises(InputError, match="sinusoidal"):
        phase_conditions(Condition("none", PerturbationKind.NONE), (0,))


def test_spread_and_worst_phase(tmp_path: Path) -> None:
    positions = (-2.0, -1.5, -1.0, -0.5, 0.0)
    study = phase_study(
        BASE,
        SweepSettings(positions_nd=positions),
        PointCache(tmp_path),
        SerialExecutor(),
        phases_deg=(0, 90, 180, 270),
        progress=False,
        point_function=phased_point,
    )
    lower = study.spreads[Limit.LOWER]
    upper = study.spreads[Limit.UPPER]
    # phase 270 is infeasible at x = -2: the worst case is infeasible there
    assert not lower.feasible_in_all[0] and np.isnan(lower.worst_nd[0])
    np.testing.assert_allclose(lower.spread_nd[1:], 2 * EFFECT_ND, atol=1e-12)
    np.testing.assert_allclose(
        upper.spread_nd[1:], 2 * UPPER_GAIN * upper_base(np.array(positions[1:])), atol=1e-12
    )
    x = np.array(positions[1:])
    np.testing.assert_allclose(lower.worst_nd[1:], lower_base(x) + EFFECT_ND, atol=1e-12)
    np.testing.assert_allclose(upper.worst_nd[1:], upper_base(x) * (1 - UPPER_GAIN), atol=1e-12)
    summary = lower.summary()
    assert summary["max_spread_nd"] == pytest.approx(2 * EFFECT_ND)
    assert summary["n_positions"] == 4
    # worst-phase Eq. 3.5 fit of the point-wise worst case: lower + EFFECT exactly
    fit = study.worst_fits[Limit.LOWER]
    assert fit is not None
    np.testing.assert_allclose(fit.coefficients, (-0.05, -0.35, -0.3 + EFFECT_ND), atol=1e-9)
    # the envelope of per-phase polynomials: the worst phase (90 deg) everywhere
    limits = study.worst_limits()
    xs = np.linspace(-1.5, 0, 7)
    np.testing.assert_allclose(limits.lower.value(xs), lower_base(xs) + EFFECT_ND, atol=1e-9)
    np.testing.assert_allclose(limits.upper.value(xs), upper_base(xs) * (1 - UPPER_GAIN), atol=1e-9)
    assert limits.contains(
        np.array([-1.0]), np.array([lower_base(-1.0) + EFFECT_ND / 2])
    ).tolist() == [False]
    assert study.to_dict()["limits"]["lower"]["max_spread_nd"] == pytest.approx(2 * EFFECT_ND)  # type: ignore[index]
