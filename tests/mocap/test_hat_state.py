"""The HAT box at toe-off (mocap/hat_state.py) on hand-made numbers."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gaitfsr.mocap.hat_state import pelvic_tilt_rad, pool_hat_state

FLOORS = {"sds": 2.0, "angle_floor_rad": math.radians(3.0), "rate_floor_rad_s": 0.5}


def test_the_trunk_gives_lean_and_rate_with_the_floors() -> None:
    lean = np.radians([-4.0, -3.0, -5.0, -4.0])
    rate = np.array([0.1, 0.3, 0.2, 0.2])
    hat, source = pool_hat_state(lean, rate, [9.0] * 4, **FLOORS)
    assert hat is not None and "trunk" in source
    assert hat.lean_rad == pytest.approx(math.radians(-4.0))
    # 2 SD of the lean is 1.63 deg: the 3 deg floor holds
    assert hat.lean_tolerance_rad == pytest.approx(math.radians(3.0))
    assert hat.rate_rad_s == pytest.approx(0.2)
    assert hat.rate_tolerance_rad_s == pytest.approx(0.5)


def test_without_the_trunk_the_pelvis_gives_the_rate_sign_flipped_and_no_lean() -> None:
    nan = [math.nan] * 5
    # the pelvis tilting back (anterior tilt falling) is the HAT turning back (positive)
    tilt_rate = np.array([-0.2, -0.3, -0.1, -0.2, -0.2])
    hat, source = pool_hat_state(nan, nan, tilt_rate, **FLOORS)
    assert hat is not None and "pelvic tilt" in source
    assert hat.lean_rad is None and hat.lean_tolerance_rad is None
    assert hat.rate_rad_s == pytest.approx(0.2)


def test_too_few_toe_offs_hold_nothing() -> None:
    hat, source = pool_hat_state([0.0, 0.1], [0.0, 0.1], [0.0, 0.1], **FLOORS)
    assert hat is None and source == ""


def test_pelvic_tilt_is_positive_when_the_asis_lies_below_the_psis() -> None:
    # progression plane = lab x (forward), z (up): ASIS 10 cm ahead, 2 cm lower
    asis = np.array([[0.10, 0.0, 0.98]])
    psis = np.array([[0.00, 0.0, 1.00]])

    def sagittal(p: np.ndarray) -> np.ndarray:
        return p[:, [0, 2]]

    assert pelvic_tilt_rad(asis, psis, sagittal)[0] == pytest.approx(math.atan2(0.02, 0.10))
