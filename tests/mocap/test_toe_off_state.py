"""The measured toe-off state on a planar stick figure with known angles, and the pooling.

The figure walks along the lab's -y axis (z up), so nothing about the file's axes is
assumed; its knee and ankle markers sit 5 cm lateral of the joints, which the projection
on the progression plane must ignore. Real recordings: test_toe_off_state_realdata.py.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import replace

import numpy as np
import pytest

from gaitfsr.errors import InputError
from gaitfsr.mocap.com import hip_joint_centres
from gaitfsr.mocap.io.trial import Event, Trial
from gaitfsr.mocap.synthetic import SyntheticSpec, synthesize
from gaitfsr.mocap.toe_off_state import (
    ANGLE_FLOOR_RAD,
    RATE_FLOOR_RAD_S,
    ToeOffSamples,
    ToeOffWarning,
    measure_toe_off_state,
    missing_leg_markers,
    pool_toe_off_states,
    toe_off_samples,
)
from gaitfsr.model.indices import Joint, Segment
from gaitfsr.model.joints import joint_angles, joint_velocities

RATE_HZ = 200.0
DURATION_S = 2.4
SPEED_M_S = 1.2
FORWARD = np.array([0.0, -1.0, 0.0])
UP = np.array([0.0, 0.0, 1.0])
RIGHT = np.cross(FORWARD, UP)  # the walker's right
LENGTHS_M = {"thigh": 0.42, "shank": 0.41, "foot": 0.2, "hat": 0.5}
FREQ_HZ = 0.9


def _segment_angles(t: np.ndarray, side: str) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Known segment angles and rates (model axes, counter-clockwise from forward)."""
    phase = 0.0 if side == "left" else math.pi
    w = 2 * math.pi * FREQ_HZ

    def wave(mean: float, amp: float, lag: float) -> tuple[np.ndarray, np.ndarray]:
        arg = w * t + phase + lag
        return mean + amp * np.sin(arg), amp * w * np.cos(arg)

    return {
        "thigh": wave(math.pi / 2, 0.35, 0.0),
        "shank": wave(math.pi / 2 - 0.3, 0.45, -0.6),
        "foot": wave(-0.1, 0.3, -1.1),
    }


def _hat(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    w = 4 * math.pi * FREQ_HZ
    return math.pi / 2 - 0.05 + 0.04 * np.sin(w * t), 0.04 * w * np.cos(w * t)


def _lab(x: np.ndarray, y: np.ndarray, lateral: float | np.ndarray) -> np.ndarray:
    """Sagittal (x forward, y up) plus a lateral offset to lab coordinates (n, 3)."""
    side = np.broadcast_to(np.asarray(lateral, dtype=float), x.shape)
    return np.outer(x, FORWARD) + np.outer(y, UP) + np.outer(side, RIGHT)


def _unit(q: np.ndarray) -> np.ndarray:
    return np.column_stack([np.cos(q), np.sin(q)])


def stick_figure(trunk: bool = True) -> Trial:
    """Plug-in-Gait markers on a planar figure with the angles above."""
    t = np.arange(round(DURATION_S * RATE_HZ)) / RATE_HZ
    travel = SPEED_M_S * t
    mid_asis = _lab(travel, np.full_like(t, 0.95), 0.0)
    markers = {
        "LASI": mid_asis - 0.12 * RIGHT,
        "RASI": mid_asis + 0.12 * RIGHT,
        "LPSI": mid_asis - 0.15 * FORWARD + 0.04 * UP - 0.045 * RIGHT,
        "RPSI": mid_asis - 0.15 * FORWARD + 0.04 * UP + 0.045 * RIGHT,
    }
    pelvis_only = Trial("pelvis", t, dict(markers), RATE_HZ)
    hjc = dict(zip(("left", "right"), hip_joint_centres(pelvis_only), strict=True))
    for side in ("left", "right"):
        letter, sign = side[0].upper(), (-1.0 if side == "left" else 1.0)
        q = _segment_angles(t, side)
        hip = np.column_stack([hjc[side] @ FORWARD, hjc[side] @ UP])
        knee = hip - LENGTHS_M["thigh"] * _unit(q["thigh"][0])
        ankle = knee - LENGTHS_M["shank"] * _unit(q["shank"][0])
        heel = ankle + 0.06 * _unit(q["foot"][0] - 2.2)  # behind and below the ankle
        toe = heel + LENGTHS_M["foot"] * _unit(q["foot"][0])
        markers[f"{letter}KNE"] = _lab(knee[:, 0], knee[:, 1], sign * 0.05 + hjc[side] @ RIGHT)
        markers[f"{letter}ANK"] = _lab(ankle[:, 0], ankle[:, 1], sign * 0.04 + hjc[side] @ RIGHT)
        markers[f"{letter}HEE"] = _lab(heel[:, 0], heel[:, 1], hjc[side] @ RIGHT)
        markers[f"{letter}TOE"] = _lab(toe[:, 0], toe[:, 1], hjc[side] @ RIGHT)
    if trunk:
        mid = 0.5 * (hjc["left"] + hjc["right"])
        top = np.column_stack([mid @ FORWARD, mid @ UP]) + LENGTHS_M["hat"] * _unit(_hat(t)[0])
        markers["LSHO"] = _lab(top[:, 0], top[:, 1], -0.18)
        markers["RSHO"] = _lab(top[:, 0], top[:, 1], 0.18)
    return Trial("stick.c3d", t, markers, RATE_HZ)


def expected(t_s: float, standing: str) -> tuple[np.ndarray, np.ndarray]:
    """Joint angles and rates (Joint order) with ``standing`` as the model's right."""
    swinging = "left" if standing == "right" else "right"
    t = np.array([t_s])
    q, qd = np.zeros(7), np.zeros(7)
    for side, segs in (
        (standing, (Segment.RIGHT_FOOT, Segment.RIGHT_SHANK, Segment.RIGHT_THIGH)),
        (swinging, (Segment.LEFT_FOOT, Segment.LEFT_SHANK, Segment.LEFT_THIGH)),
    ):
        angles = _segment_angles(t, side)
        for seg, name in zip(segs, ("foot", "shank", "thigh"), strict=True):
            q[seg], qd[seg] = angles[name][0][0], angles[name][1][0]
    hat, hat_d = _hat(t)
    q[Segment.HAT], qd[Segment.HAT] = hat[0], hat_d[0]
    return np.asarray(joint_angles(q)), np.asarray(joint_velocities(qd))


TOE_OFFS = (
    Event("left", "toe_off", 0.62),
    Event("right", "toe_off", 1.13),
    Event("left", "toe_off", 1.671),  # between frames: interpolated
    Event("right", "toe_off", 1.90),
    Event("left", "heel_strike", 1.2),  # not a toe-off: ignored
)


def test_angles_and_rates_match_the_planar_motion_with_the_standing_leg_as_the_right() -> None:
    samples = toe_off_samples(stick_figure(), events=TOE_OFFS)
    assert samples.n == 4
    assert samples.standing_side == ("right", "left", "right", "left")
    assert samples.trunk_markers == ("LSHO", "RSHO")
    assert "pelvis displacement" in samples.progression
    for k in range(samples.n):
        angles, rates = expected(float(samples.time_s[k]), samples.standing_side[k])
        # the 6 Hz filter barely touches a 0.9-1.8 Hz motion
        assert samples.angles_rad[k] == pytest.approx(angles, abs=math.radians(0.1))
        assert samples.rates_rad_s[k] == pytest.approx(rates, abs=0.015)
        assert samples.hat_lean_rad[k] == pytest.approx(
            _hat(samples.time_s[k : k + 1])[0][0] - math.pi / 2, abs=1e-3
        )


def test_hips_are_left_out_without_trunk_markers_and_free_when_pooled() -> None:
    samples = toe_off_samples(stick_figure(trunk=False), events=TOE_OFFS)
    assert samples.trunk_markers == ()
    hips = [Joint.RIGHT_HIP, Joint.LEFT_HIP]
    assert np.isnan(samples.angles_rad[:, hips]).all()
    assert np.isfinite(samples.angles_rad[:, [Joint.RIGHT_KNEE, Joint.LEFT_ANKLE]]).all()
    state = pool_toe_off_states([samples])
    assert state is not None
    assert all(math.isinf(state.angle_tolerance_rad[j]) for j in hips)
    assert math.isfinite(state.angle_tolerance_rad[Joint.LEFT_KNEE])
    assert "free (no trunk markers)" in state.source
    # the free hips sit at the thighs' mean inclination, a usable guess
    assert state.joint_angles_rad[Joint.RIGHT_HIP] == pytest.approx(
        float(np.mean(samples.thigh_rad[:, 0]))
    )


def test_a_toe_off_in_a_long_marker_gap_is_skipped_with_the_reason() -> None:
    trial = stick_figure()
    knee = trial.markers["LKNE"].copy()
    gap = (trial.time_s > 1.0) & (trial.time_s < 1.3)  # 0.3 s > the 0.1 s that is filled
    knee[gap] = np.nan
    samples = toe_off_samples(replace(trial, markers={**trial.markers, "LKNE": knee}), TOE_OFFS)
    assert samples.n == 3
    assert any("1.130 s" in r and "long gap" in r for r in samples.skipped)


def _samples(angles: np.ndarray, rates: np.ndarray, path: str) -> ToeOffSamples:
    n = angles.shape[0]
    return ToeOffSamples(
        path=path,
        time_s=np.arange(n, dtype=float),
        standing_side=("right",) * n,
        angles_rad=angles,
        rates_rad_s=rates,
        hat_lean_rad=np.zeros(n),
        thigh_rad=np.zeros((n, 2)),
        trunk_markers=("LSHO", "RSHO"),
        progression="test",
    )


def test_pooled_box_is_mean_pm_2_sd_with_floors_and_a_free_stance_ankle(
    rng: np.random.Generator,
) -> None:
    spread_a = np.array([0.2, 0.1, 0.001, 0.08, 0.15, 0.12])  # the hip's SD is under the floor
    spread_r = np.array([1.0, 0.05, 0.6, 0.9, 1.2, 0.01])
    a = rng.normal(0.3, 1.0, (9, 6)) * spread_a
    r = rng.normal(1.0, 1.0, (9, 6)) * spread_r
    first, second = _samples(a[:5], r[:5], "/x/trial1.c3d"), _samples(a[5:], r[5:], "/x/t2.c3d")
    state = pool_toe_off_states([first, second])
    assert state is not None
    assert state.n_toe_offs == 9
    assert "9 contralateral toe-offs" in state.source
    assert "trial1.c3d, t2.c3d" in state.source
    assert np.allclose(state.joint_angles_rad, a.mean(axis=0))
    assert np.allclose(state.joint_rates_rad_s or (), r.mean(axis=0))
    tol_a = np.maximum(2 * a.std(axis=0, ddof=1), ANGLE_FLOOR_RAD)
    tol_r = np.maximum(2 * r.std(axis=0, ddof=1), RATE_FLOOR_RAD_S)
    for j in Joint:
        if j is Joint.RIGHT_ANKLE:  # the stance ankle: what x_nd and v_nd(0) set
            assert math.isinf(state.angle_tolerance_rad[j])
            assert math.isinf((state.rate_tolerance_rad_s or ())[j])
            continue
        assert state.angle_tolerance_rad[j] == pytest.approx(tol_a[j])
        assert (state.rate_tolerance_rad_s or ())[j] == pytest.approx(tol_r[j])
    assert state.angle_tolerance_rad[Joint.RIGHT_HIP] == pytest.approx(ANGLE_FLOOR_RAD)
    assert (state.rate_tolerance_rad_s or ())[Joint.LEFT_ANKLE] == pytest.approx(RATE_FLOOR_RAD_S)
    assert state.joint_moments_n_m_kg is None  # no inverse dynamics here


def test_fewer_than_three_toe_offs_keep_the_default_box_with_a_warning() -> None:
    trial = stick_figure()
    with pytest.warns(ToeOffWarning, match="2 toe-off.*default toe-off box is kept"):
        state = measure_toe_off_state([trial], events=[TOE_OFFS[:2]])
    assert state is None


def test_a_marker_set_without_leg_markers_keeps_the_default_box_with_a_warning() -> None:
    plates, _ = synthesize(SyntheticSpec(duration_s=4.0, rate_hz=100.0))
    assert missing_leg_markers(plates)  # thesis plates: feet and sacrum only
    with pytest.warns(ToeOffWarning, match="no Plug-in-Gait leg markers.*default toe-off box"):
        assert measure_toe_off_state([plates]) is None
    with pytest.raises(InputError, match="leg and pelvis markers"):
        toe_off_samples(plates)


def test_trials_are_pooled_and_one_without_leg_markers_is_left_out() -> None:
    plates, _ = synthesize(SyntheticSpec(duration_s=4.0, rate_hz=100.0))
    trial = stick_figure()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        state = measure_toe_off_state([trial, plates, trial], events=[TOE_OFFS, None, TOE_OFFS])
    assert state is not None and state.n_toe_offs == 8
    assert any("left out" in str(w.message) for w in caught)
