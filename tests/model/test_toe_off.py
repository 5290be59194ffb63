"""ToeOffState: boxes, the free stance ankle of a measured state, and its dict codec."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from gaitfsr.errors import InputError
from gaitfsr.model.indices import Joint
from gaitfsr.model.toe_off import HatState, ToeOffState

ANGLES = (0.0, 0.2, 0.4, -0.1, 0.6, -0.2)


def test_posture_boxes_every_joint_and_leaves_rates_free() -> None:
    state = ToeOffState.posture(ANGLES, math.radians(20), "test")
    lo, hi = state.angle_bounds()
    assert np.allclose(hi - lo, 2 * math.radians(20))
    assert state.rate_bounds() is None
    assert state.moment_bounds_n_m(70.0) is None


def test_measured_state_leaves_the_stance_ankle_free() -> None:
    state = ToeOffState.measured(ANGLES, [0.1] * 6, [1.0] * 6, [0.5] * 6, "lab", n_toe_offs=4)
    lo, hi = state.angle_bounds()
    assert lo[Joint.RIGHT_ANKLE] == -math.inf and hi[Joint.RIGHT_ANKLE] == math.inf
    assert np.isfinite(lo[1:]).all()
    rates = state.rate_bounds()
    assert rates is not None
    assert rates[1][Joint.RIGHT_ANKLE] == math.inf
    assert rates[0][Joint.LEFT_KNEE] == pytest.approx(0.5)


@given(
    st.lists(st.floats(-1.5, 1.5), min_size=6, max_size=6),
    st.lists(st.floats(0.0, 1.0), min_size=6, max_size=6),
    st.lists(st.floats(-8.0, 8.0), min_size=6, max_size=6),
)
def test_dict_round_trip(angles: list[float], tol: list[float], rates: list[float]) -> None:
    state = ToeOffState.measured(angles, tol, rates, [0.5] * 6, "round trip", n_toe_offs=3)
    back = ToeOffState.from_dict(state.to_dict())
    assert back == state


@pytest.mark.parametrize(
    "kwargs",
    [
        {"joint_angles_rad": (0.0,) * 5},
        {"angle_tolerance_rad": (-0.1,) * 6},
        {"joint_rates_rad_s": (0.0,) * 6},  # rates without their tolerances
        {"source": ""},
    ],
)
def test_bad_states_are_input_errors(kwargs: dict[str, object]) -> None:
    base: dict[str, object] = {
        "joint_angles_rad": ANGLES,
        "angle_tolerance_rad": (0.1,) * 6,
        "source": "test",
    }
    base.update(kwargs)
    with pytest.raises(InputError):
        ToeOffState(**base)  # type: ignore[arg-type]


def test_the_hat_box_is_absent_unless_given_and_round_trips() -> None:
    plain = ToeOffState.measured(ANGLES, [0.1] * 6, [1.0] * 6, [0.5] * 6, "lab")
    assert plain.hat_lean_bounds() is None and plain.hat_rate_bounds() is None
    hat = HatState(
        lean_rad=-0.07, lean_tolerance_rad=0.05, rate_rad_s=0.2, rate_tolerance_rad_s=0.5
    )
    state = ToeOffState.measured(ANGLES, [0.1] * 6, [1.0] * 6, [0.5] * 6, "lab", hat=hat)
    assert state.hat_lean_bounds() == pytest.approx((-0.12, -0.02))
    assert state.hat_rate_bounds() == pytest.approx((-0.3, 0.7))
    assert ToeOffState.from_dict(state.to_dict()) == state
    rate_only = HatState(None, None, 0.2, 0.5)
    state = ToeOffState.measured(ANGLES, [0.1] * 6, None, None, "pelvis", hat=rate_only)
    assert state.hat_lean_bounds() is None and state.hat_rate_bounds() == pytest.approx((-0.3, 0.7))
    assert ToeOffState.from_dict(state.to_dict()) == state


@pytest.mark.parametrize(
    "hat",
    [
        {"hat_lean_rad": 0.1},  # without its tolerance
        {"hat_rate_rad_s": 0.1, "hat_rate_tolerance_rad_s": -0.5},
        {"hat_lean_rad": math.nan, "hat_lean_tolerance_rad": 0.1},
    ],
)
def test_bad_hat_boxes_are_input_errors(hat: dict[str, float]) -> None:
    with pytest.raises(InputError, match="HAT"):
        ToeOffState(ANGLES, (0.1,) * 6, "test", **hat)  # type: ignore[arg-type]
