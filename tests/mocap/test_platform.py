"""Platform characterization against analytic sinusoids (independent references)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from gaitfsr.errors import InputError
from gaitfsr.mocap.frames import Locomotion, Progression
from gaitfsr.mocap.io.trial import Trial
from gaitfsr.mocap.markersets import THESIS_PLATES
from gaitfsr.mocap.platform import (
    MotionReference,
    PlatformMotion,
    amplitude_spectrum,
    characterize,
    dominant_sinusoid,
    platform_motion,
    trial_platform_motion,
    windowed_conditions,
)
from gaitfsr.model.perturbation import PerturbationKind


@settings(max_examples=25, deadline=None)
@given(
    f=st.floats(0.5, 4.0),
    a=st.floats(0.005, 0.08),
    phase=st.floats(-math.pi, math.pi),
)
def test_dominant_sinusoid_recovers_a_pure_tone(f: float, a: float, phase: float) -> None:
    t = np.arange(0.0, 30.0, 0.01)
    peak = dominant_sinusoid(t, a * np.sin(2 * math.pi * f * t + phase) + 0.3)
    assert peak.frequency_hz == pytest.approx(f, rel=1e-3)
    assert peak.amplitude == pytest.approx(a, rel=1e-3)
    assert peak.offset == pytest.approx(0.3, abs=1e-4)


def test_three_period_window_with_noise_and_a_weaker_second_tone(
    rng: np.random.Generator,
) -> None:
    t = np.arange(0.0, 3.0 / 1.3, 0.01)
    y = 0.02 * np.sin(2 * math.pi * 1.3 * t) + 0.004 * np.sin(2 * math.pi * 3.7 * t + 1)
    y += 0.0005 * rng.standard_normal(t.size)
    peak = dominant_sinusoid(t, y)
    assert peak.frequency_hz == pytest.approx(1.3, rel=0.03)
    assert peak.amplitude == pytest.approx(0.02, rel=0.05)


def test_platform_motion_pitch_sign_and_vertical() -> None:
    t = np.arange(0.0, 2.0, 0.01)
    phi = 0.05 * np.sin(2 * math.pi * t)
    lift = 0.01 * np.sin(2 * math.pi * 2 * t)
    # lab: z up, walking along -y; platform corners in the x-y plane
    corners = np.array([[0.5, 1.0, 0.0], [-0.5, 1.0, 0.0], [-0.5, -1.0, 0.0], [0.5, -1.0, 0.0]])
    forward, up = np.array([0.0, -1.0, 0.0]), np.array([0.0, 0.0, 1.0])
    markers = np.empty((t.size, 4, 3))
    for i, (p, h) in enumerate(zip(phi, lift, strict=True)):
        # front (-y) rises for positive pitch: rotate about x
        c, s = math.cos(p), math.sin(p)
        rot = np.array([[1, 0, 0], [0, c, s], [0, -s, c]])
        markers[i] = corners @ rot.T + [0, 0, h]
    motion = platform_motion(t, markers, forward, up)
    np.testing.assert_allclose(motion.pitch_rad, phi, atol=1e-12)
    np.testing.assert_allclose(motion.vertical_m, lift, atol=1e-12)


def test_condition_kinds_and_windows() -> None:
    t = np.arange(0.0, 20.0, 0.01)
    zero = np.zeros_like(t)
    vert = PlatformMotion(t, 0.03 * np.sin(2 * math.pi * 2 * t), zero)
    cond = characterize(vert)
    assert cond.kind is PerturbationKind.VERTICAL
    assert cond.frequency_hz == pytest.approx(2.0, rel=1e-3)
    assert cond.amplitude_m == pytest.approx(0.03, rel=1e-3)
    assert characterize(PlatformMotion(t, zero, zero)).kind is PerturbationKind.NONE
    both = PlatformMotion(t, 0.01 * np.sin(2 * math.pi * t), 0.05 * np.sin(2 * math.pi * 3 * t))
    cond = characterize(both)
    assert cond.kind is PerturbationKind.COMBINED
    assert cond.frequency_hz == pytest.approx(3.0, rel=1e-3)  # 2.9 deg beats 1 cm
    windows = windowed_conditions(vert, [0.2, 10.0, 19.9])
    assert all(w.amplitude_m == pytest.approx(0.03, rel=0.01) for w in windows)
    with pytest.raises(InputError, match="min_periods"):
        windowed_conditions(vert, [1.0], min_periods=2)


def test_trial_condition_from_a_synthetic_file_and_without_a_platform() -> None:
    import dataclasses

    from gaitfsr.mocap.platform import trial_condition
    from gaitfsr.mocap.synthetic import SyntheticSpec, high_perturbation_below_g, synthesize

    trial, truth = synthesize(
        SyntheticSpec(duration_s=10.0, perturbation=high_perturbation_below_g(False), seed=9)
    )
    cond = trial_condition(trial)
    assert cond.kind is PerturbationKind.ROTATION
    assert cond.frequency_hz == pytest.approx(truth.condition.frequency_hz, rel=0.005)
    assert cond.amplitude_rad == pytest.approx(truth.condition.amplitude_rad, rel=0.01)
    bare = dataclasses.replace(
        trial, markers={k: v for k, v in trial.markers.items() if not k.startswith("PLT")}
    )
    assert trial_condition(bare).kind is PerturbationKind.NONE


def test_one_platform_motion_serves_the_lab_and_first_pose_references() -> None:
    """platform_motion with the lab reference (the kinematics table's) and the first-pose
    reference (characterization's) gives the same type; characterization reads either and
    finds the same condition (the offset between the references is a constant)."""
    t = np.arange(0.0, 6.0, 0.01)
    lift = 0.02 * np.sin(2 * math.pi * 1.5 * t)
    corners = np.array([[0.5, 1.0, 0.0], [-0.5, 1.0, 0.0], [-0.5, -1.0, 0.0], [0.5, -1.0, 0.0]])
    cluster = corners[None, :, :] + np.stack([0 * t, 0 * t, 0.1 + lift], axis=1)[:, None, :]
    names = [f"PLT{i}" for i in range(1, 5)]
    trial = Trial(
        path="p.c3d", time_s=t, markers={n: cluster[:, i] for i, n in enumerate(names)}, rate_hz=100
    )
    forward, up = np.array([0.0, -1.0, 0.0]), np.array([0.0, 0.0, 1.0])
    prog = Progression(forward, up, np.cross(forward, up), Locomotion.TREADMILL, 1.0, "given")
    lab = trial_platform_motion(trial, THESIS_PLATES, prog, MotionReference.LAB)
    rel = platform_motion(t, cluster, forward, up)
    assert lab is not None and isinstance(lab, PlatformMotion)
    assert lab.reference is MotionReference.LAB and rel.reference is MotionReference.FIRST_POSE
    assert lab.markers == tuple(names) and lab.valid.all() and rel.valid.all()
    np.testing.assert_allclose(lab.vertical_m, 0.1 + lift, atol=1e-12)
    np.testing.assert_allclose(rel.vertical_m, lift, atol=1e-12)
    a, b = characterize(lab), characterize(rel)
    assert a.kind is b.kind is PerturbationKind.VERTICAL
    assert a.frequency_hz == pytest.approx(1.5, rel=1e-3)
    assert a.amplitude_m == pytest.approx(b.amplitude_m, rel=1e-9)


def test_platform_vertical_and_pitch_recovered(rng: np.random.Generator) -> None:
    n, rate = 400, 100.0
    t = np.arange(n) / rate
    z = 0.05 * np.sin(2 * np.pi * 1.0 * t)
    pitch = np.radians(3.0) * np.sin(2 * np.pi * 0.5 * t)
    corners = np.array([[0.8, 0.4, 0.0], [0.8, -0.4, 0.0], [-0.8, -0.4, 0.0], [-0.8, 0.4, 0.0]])
    # walking along +x, up +z: nose-up pitch is a rotation about -y (lateral = x cross z)
    markers = {}
    for k, c in enumerate(corners):
        rot = Rotation.from_rotvec(np.outer(-pitch, [0.0, 1.0, 0.0])).as_matrix()
        markers[f"PLT{k + 1}"] = np.einsum("nij,j->ni", rot, c) + np.column_stack(
            [np.zeros(n), np.zeros(n), 0.1 + z]
        )
    markers["PLT2"][::7] = np.nan  # one marker of four missing now and then
    trial = Trial(path="plat.c3d", time_s=t, markers=markers, rate_hz=rate)
    prog = Progression(
        forward=np.array([1.0, 0, 0]),
        up=np.array([0, 0, 1.0]),
        lateral=np.array([0, -1.0, 0]),
        locomotion=Locomotion.TREADMILL,
        speed_m_s=1.0,
        method="given",
    )
    motion = trial_platform_motion(trial, THESIS_PLATES, prog, MotionReference.LAB)
    assert motion is not None and motion.valid.all()
    np.testing.assert_allclose(motion.vertical_m, 0.1 + z, atol=1e-9)
    np.testing.assert_allclose(motion.pitch_rad, pitch, atol=1e-9)


def test_amplitude_spectrum_peak_matches_an_analytic_sinusoid() -> None:
    rate, n = 100.0, 1000  # 0.1 Hz bins: 3 Hz falls on a bin
    t = 4.2 + np.arange(n) / rate
    y = 0.06 * np.sin(2 * np.pi * 3.0 * t + 0.4) + 0.01 * np.sin(2 * np.pi * 1.0 * t)
    y[100:103] = np.nan  # a gap is filled, not fatal
    f, amp = amplitude_spectrum(t, y)
    k = int(np.argmax(amp))
    assert f[k] == pytest.approx(3.0)
    assert amp[k] == pytest.approx(0.06, rel=0.02)
    assert amp[int(np.argmin(abs(f - 1.0)))] == pytest.approx(0.01, rel=0.05)
    with pytest.raises(InputError, match="finite samples"):
        amplitude_spectrum(t[:5], y[:5])
