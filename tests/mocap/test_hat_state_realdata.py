"""The HAT at toe-off (``mocap/hat_state.py``) against the recordings' own Plug-in-Gait
pelvis outputs (``L/RPelvisAngles`` X: anterior tilt, deg), read with ezc3d and low-passed
as our markers are (``test_toe_off_state_realdata.pig_sagittal``).

- Our pelvic tilt, the PSIS -> ASIS line in the progression plane, follows Plug-in-Gait's
  3-D tilt at every toe-off (angle and rate).
- The pooled HAT rate box (trunk axis, mean +/- 2 SD, floor 0.5 rad/s) holds the rate of
  the file's own pelvis at the toe-offs: the model's HAT is one rigid segment, pelvis
  included, so the two must agree within the box (the trunk and pelvis are not rigid in
  life: their rates differ by up to ~0.5 rad/s at a toe-off).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from test_toe_off_state_realdata import ADULTS, CHILDREN, pig_sagittal

from gaitfsr.mocap.io.c3d import read_trial
from gaitfsr.mocap.toe_off_state import pool_toe_off_states, toe_off_samples

pytestmark = pytest.mark.realdata

#: (largest |difference| at a toe-off about the recording's mean difference, largest
#: |mean difference| of a recording), deg. Reached: 0.92 and 0.71 (FunctionalWalk,
#: NP1001); the tilt rate 0.088 rad/s (NP1004).
TILT_PINS_DEG = (1.2, 1.0)
TILT_RATE_PIN_RAD_S = 0.12
#: Share of toe-offs whose Plug-in-Gait pelvis rate lies in the pooled HAT rate box
#: (reached: all of them in every recording).
RATE_BOX_HOLDS = 1.0


def _pelvis(path: Path) -> tuple[object, np.ndarray, np.ndarray]:
    trial = read_trial(path)
    samples = toe_off_samples(trial)
    tilt = pig_sagittal(path, trial.time_s, trial.rate_hz)["LPelvisAngles"]
    rate = np.gradient(np.radians(tilt), trial.time_s)
    at = np.interp(samples.time_s, trial.time_s, tilt)
    at_rate = np.interp(samples.time_s, trial.time_s, rate)
    return samples, at, at_rate


@pytest.fixture(scope="module")
def pelvis(shared_data: Path) -> dict[str, tuple[object, np.ndarray, np.ndarray]]:
    out = {n: _pelvis(shared_data / n) for n in ADULTS + CHILDREN if (shared_data / n).is_file()}
    if not out:
        pytest.skip("no Plug-in-Gait recording in the shared data")
    return out


def test_pelvic_tilt_follows_the_files_pelvis_angles(
    pelvis: dict[str, tuple[object, np.ndarray, np.ndarray]],
) -> None:
    worst, bias = TILT_PINS_DEG
    for name, (samples, pig_deg, pig_rate) in pelvis.items():
        ours = np.degrees(samples.pelvic_tilt_rad)  # type: ignore[attr-defined]
        diff = ours - pig_deg
        assert diff.size >= 6, name
        assert abs(float(np.mean(diff))) <= bias, f"{name}: mean {np.mean(diff):.2f} deg"
        centred = diff - np.mean(diff)
        assert np.max(np.abs(centred)) <= worst, f"{name}: {np.round(diff, 2)}"
        rate_diff = samples.pelvic_tilt_rate_rad_s - pig_rate  # type: ignore[attr-defined]
        assert np.max(np.abs(rate_diff)) <= TILT_RATE_PIN_RAD_S, f"{name}: {np.round(rate_diff, 2)}"


def test_the_hat_rate_box_holds_the_files_pelvis_rate(
    pelvis: dict[str, tuple[object, np.ndarray, np.ndarray]],
) -> None:
    for name, (samples, _, pig_rate) in pelvis.items():
        state = pool_toe_off_states([samples])  # type: ignore[list-item]
        assert state is not None, name
        box = state.hat_rate_bounds()
        assert box is not None, name
        # anterior tilt is a forward (clockwise) HAT rotation: the sign flips
        hat_rate = -pig_rate
        inside = (hat_rate >= box[0]) & (hat_rate <= box[1])
        assert inside.mean() >= RATE_BOX_HOLDS, f"{name}: {np.round(hat_rate, 2)} vs {box}"
        if "FunctionalWalk" not in name:  # trunk seen: the lean is held too, near upright
            lean = state.hat_lean_bounds()
            assert lean is not None, name
            assert abs(state.hat_lean_rad or 0.0) < math.radians(10), name
