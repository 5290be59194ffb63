"""The measured toe-off state against the recordings' own Plug-in-Gait angle outputs.

At every toe-off our sagittal angles (``mocap/toe_off_state.py``) are compared with the
file's ``L/RKneeAngles``, ``L/RAnkleAngles`` and ``L/RHipAngles`` (X component: flexion,
dorsiflexion), read with ezc3d (the package's reader skips them) and passed through the
same 6 Hz low-pass as our markers, so both sides have the same bandwidth (the swing ankle
turns at ~200 deg/s at toe-off). Plug-in-Gait's hip is the thigh relative to the pelvis,
the model's relative to the HAT (hip -> shoulder), so in the progression plane

    hip_model = hip_PiG - tilt_PiG - lean_HAT

with ``tilt_PiG`` the ``L/RPelvisAngles`` X (anterior tilt positive) and ``lean_HAT`` the
HAT axis's backward lean from the vertical (``q_HAT - pi/2``). Without trunk markers
(FunctionalWalk) the hips are free and the thigh's inclination is compared (lean 0).

The differences are geometric, not errors of either side: Plug-in-Gait's angles are 3-D
Cardan angles between joint-centre axes, ours are projections of lateral-marker axes on
the progression plane. They are largest in the children, whose lateral knee marker lies
up to ~2.5 cm ahead of Plug-in-Gait's knee centre in that plane. The pins hold the
agreement reached (small margin), per group; docs/mocap.md gives the figures.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import ezc3d
import numpy as np
import pytest

from gaitfsr.mocap.filtering import fill_gaps, lowpass
from gaitfsr.mocap.io.c3d import read_trial
from gaitfsr.mocap.toe_off_state import ToeOffSamples, toe_off_samples
from gaitfsr.model.indices import Joint

pytestmark = pytest.mark.realdata

ADULTS = (
    "overground/FunctionalWalk.c3d",
    "overground/PiG_Motion-FlatFoot-Full.c3d",
    "treadmill/treadmill_events.c3d",
)
CHILDREN = tuple(
    f"overground/walkNorm_{n}.c3d" for n in ("NP1001a16", "NP1002a07", "NP1003a09", "NP1004a05")
)
# group -> joint -> (largest |difference| at a toe-off, largest |mean difference| of a
# recording), deg, both legs together. Reached: adults knee 6.3/2.1, ankle 7.9/1.1, hip
# 3.9/2.3; children knee 10.3/7.0, ankle 9.9/4.2, hip 6.6/3.2.
ANGLE_PINS_DEG = {
    "adults": {"knee": (7.0, 2.5), "ankle": (9.0, 1.5), "hip": (4.5, 3.0)},
    "children": {"knee": (11.5, 8.0), "ankle": (11.0, 5.0), "hip": (7.5, 4.0)},
}
#: Knee and ankle rates against the derivative of the filtered Plug-in-Gait angles
#: (reached: 1.84 rad/s at one toe-off, 0.42 rad/s for the largest recording mean).
RATE_PIN_RAD_S = (2.0, 0.5)

# (model joint, standing?) -> Plug-in-Gait output of that leg
JOINTS = {
    "knee": ((Joint.RIGHT_KNEE, True), (Joint.LEFT_KNEE, False)),
    "ankle": ((Joint.RIGHT_ANKLE, True), (Joint.LEFT_ANKLE, False)),
    "hip": ((Joint.RIGHT_HIP, True), (Joint.LEFT_HIP, False)),
}
OUTPUT = {"knee": "KneeAngles", "ankle": "AnkleAngles", "hip": "HipAngles"}


@dataclass(frozen=True)
class Comparison:
    """Ours minus Plug-in-Gait at each toe-off: angles (deg) and rates (rad/s) per joint."""

    samples: ToeOffSamples
    angle_deg: dict[str, np.ndarray]
    rate_rad_s: dict[str, np.ndarray]


def pig_sagittal(path: Path, time_s: np.ndarray, rate_hz: float) -> dict[str, np.ndarray]:
    """Each ``*Angles`` output's X component (deg), gap-filled and low-passed at 6 Hz."""
    c3d = ezc3d.c3d(str(path))
    labels = list(c3d["parameters"]["POINT"]["LABELS"]["value"])
    if "LABELS2" in c3d["parameters"]["POINT"]:
        labels += list(c3d["parameters"]["POINT"]["LABELS2"]["value"])
    points = c3d["data"]["points"]
    out = {}
    for k, label in enumerate(labels):
        if label.endswith("Angles"):
            xyz = points[:3, k, :].T.astype(float)
            xyz[(xyz == 0).all(axis=1)] = np.nan
            filled, _ = fill_gaps(xyz, time_s, label)
            out[label] = lowpass(filled, rate_hz)[:, 0]
    return out


def compare(path: Path) -> Comparison:
    trial = read_trial(path)
    samples = toe_off_samples(trial)
    pig = pig_sagittal(path, trial.time_s, trial.rate_hz)
    rates = {k: np.asarray(np.gradient(np.radians(v), trial.time_s)) for k, v in pig.items()}

    def at(series: dict[str, np.ndarray], side: str, output: str) -> np.ndarray:
        return np.asarray(np.interp(samples.time_s, trial.time_s, series[side + output]))

    angle_diff: dict[str, list[np.ndarray]] = {name: [] for name in JOINTS}
    rate_diff: dict[str, list[np.ndarray]] = {name: [] for name in ("knee", "ankle")}
    stand = np.array([s[0].upper() for s in samples.standing_side])
    for name, pairs in JOINTS.items():
        for joint, standing in pairs:
            legs = stand if standing else np.where(stand == "L", "R", "L")
            pig_deg = np.array(
                [
                    float(at(pig, leg, OUTPUT[name])[k])
                    - (float(at(pig, leg, "PelvisAngles")[k]) if name == "hip" else 0.0)
                    for k, leg in enumerate(legs)
                ]
            )
            ours = samples.angles_rad[:, joint]
            if name == "hip":
                lean = np.nan_to_num(samples.hat_lean_rad)  # no trunk: relative to vertical
                pig_deg = pig_deg - np.degrees(lean)
                thigh = samples.thigh_rad[:, 0 if standing else 1]
                ours = np.where(np.isfinite(ours), ours, thigh)
            angle_diff[name].append(np.degrees(ours) - pig_deg)
            if name in rate_diff:
                pig_rate = np.array(
                    [float(at(rates, leg, OUTPUT[name])[k]) for k, leg in enumerate(legs)]
                )
                rate_diff[name].append(samples.rates_rad_s[:, joint] - pig_rate)
    return Comparison(
        samples,
        {k: np.concatenate(v) for k, v in angle_diff.items()},
        {k: np.concatenate(v) for k, v in rate_diff.items()},
    )


@pytest.fixture(scope="module")
def comparisons(shared_data: Path) -> dict[str, Comparison]:
    out = {}
    for name in ADULTS + CHILDREN:
        if (shared_data / name).is_file():
            out[name] = compare(shared_data / name)
    if not out:
        pytest.skip("no Plug-in-Gait recording in the shared data")
    return out


@pytest.mark.parametrize("group", ["adults", "children"])
@pytest.mark.parametrize("joint", ["knee", "ankle", "hip"])
def test_sagittal_angles_agree_with_the_files_plug_in_gait_outputs(
    comparisons: dict[str, Comparison], group: str, joint: str
) -> None:
    names = ADULTS if group == "adults" else CHILDREN
    worst, bias = ANGLE_PINS_DEG[group][joint]
    checked = 0
    for name in names:
        if name not in comparisons:
            continue
        diff = comparisons[name].angle_deg[joint]
        diff = diff[np.isfinite(diff)]
        assert diff.size >= 6, f"{name}: {diff.size} {joint} comparisons"
        assert np.max(np.abs(diff)) <= worst, f"{name} {joint}: {np.round(diff, 1)}"
        assert abs(float(np.mean(diff))) <= bias, f"{name} {joint}: mean {np.mean(diff):.1f}"
        checked += 1
    if not checked:
        pytest.skip(f"no {group} recording present")


def test_knee_and_ankle_rates_agree_with_the_derivative_of_the_files_angles(
    comparisons: dict[str, Comparison],
) -> None:
    worst, bias = RATE_PIN_RAD_S
    for name, comp in comparisons.items():
        for joint, diff in comp.rate_rad_s.items():
            diff = diff[np.isfinite(diff)]
            assert np.max(np.abs(diff)) <= worst, f"{name} {joint}: {np.round(diff, 2)}"
            assert abs(float(np.mean(diff))) <= bias, f"{name} {joint}"


def test_every_recording_gives_a_state_at_each_detected_toe_off(
    comparisons: dict[str, Comparison],
) -> None:
    for name, comp in comparisons.items():
        samples = comp.samples
        assert samples.n >= 6, name
        assert not samples.skipped, (name, samples.skipped)
        assert set(samples.standing_side) == {"left", "right"}
        # the hips need the trunk: FunctionalWalk has no upper-body marker with data
        has_trunk = "FunctionalWalk" not in name
        assert bool(samples.trunk_markers) == has_trunk, name
        assert np.isfinite(samples.angles_rad[:, Joint.RIGHT_HIP]).all() == has_trunk
        if (
            has_trunk
        ):  # the HAT stays within 15 deg of upright (a child starts leaning 12 deg forward)
            assert np.all(np.abs(samples.hat_lean_rad) < math.radians(15)), name
