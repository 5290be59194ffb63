"""Direction of progression and vertical; on the real files and rotated."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from gaitfsr.errors import InputError
from gaitfsr.mocap.frames import Locomotion, detect_progression
from gaitfsr.mocap.io.c3d import read_trial
from gaitfsr.mocap.io.trial import Trial
from gaitfsr.mocap.markersets import PLUG_IN_GAIT

# (file, expected forward lab axis, locomotion) read off each file's own geometry
EXPECTED = [
    ("treadmill/treadmill_events.c3d", (0, -1, 0), Locomotion.TREADMILL),
    ("overground/FunctionalWalk.c3d", (1, 0, 0), Locomotion.OVERGROUND),
    ("overground/PiG_Motion-FlatFoot-Full.c3d", (1, 0, 0), Locomotion.OVERGROUND),
    ("overground/PlugInC3D.c3d", (1, 0, 0), Locomotion.OVERGROUND),
    ("overground/walkNorm_NP1001a16.c3d", (0, 1, 0), Locomotion.OVERGROUND),
    ("overground/walkNorm_NP1002a07.c3d", (0, -1, 0), Locomotion.OVERGROUND),
]


@pytest.fixture(scope="module")
def treadmill(shared_data: Path) -> Trial:
    return read_trial(shared_data / "treadmill/treadmill_no_events.c3d")


@pytest.mark.realdata
@pytest.mark.parametrize(("name", "axis", "mode"), EXPECTED)
def test_direction_and_mode_on_real_files(
    shared_data: Path, name: str, axis: tuple[int, int, int], mode: Locomotion
) -> None:
    p = detect_progression(read_trial(shared_data / name))
    assert p.locomotion is mode
    np.testing.assert_array_equal(p.up, [0, 0, 1])
    assert float(p.forward @ np.array(axis, float)) > np.cos(np.radians(3.0))
    assert 0.9 < p.speed_m_s < 1.7  # walking speeds (treadmill belt ~1.08 m/s)


@pytest.mark.realdata
def test_treadmill_belt_speed(treadmill: Trial) -> None:
    p = detect_progression(treadmill)
    assert p.speed_m_s == pytest.approx(1.08, abs=0.03)  # README: belt about 1.08 m/s


def _rotated(trial: Trial, rot: np.ndarray, shift: np.ndarray) -> Trial:
    return replace(trial, markers={k: v @ rot.T + shift for k, v in trial.markers.items()})


@pytest.mark.realdata
@pytest.mark.parametrize("seed", [1, 2, 3])
def test_detection_follows_arbitrary_lab_axes(treadmill: Trial, seed: int) -> None:
    """Permute/flip the lab axes and turn the walkway: the detection must follow."""
    rng = np.random.default_rng(seed)
    perm = np.eye(3)[rng.permutation(3)] * rng.choice([-1.0, 1.0], 3)
    perm *= np.sign(np.linalg.det(perm))  # keep it a rotation
    yaw = Rotation.from_rotvec(np.array([0.0, 0.0, rng.uniform(-np.pi, np.pi)])).as_matrix()
    rot = perm @ yaw
    base = detect_progression(treadmill)
    p = detect_progression(_rotated(treadmill, rot, rng.normal(0, 2.0, 3)))
    np.testing.assert_allclose(p.up, rot @ base.up, atol=1e-9)
    np.testing.assert_allclose(p.forward, rot @ base.forward, atol=1e-6)
    assert p.speed_m_s == pytest.approx(base.speed_m_s, rel=1e-6)


@pytest.mark.realdata
def test_no_walking_and_all_nan_marker(treadmill: Trial) -> None:
    frozen = replace(
        treadmill,
        markers={
            k: np.repeat(v[:1], treadmill.n_frames, axis=0) for k, v in treadmill.markers.items()
        },
    )
    with pytest.raises(InputError, match="no walking"):
        detect_progression(frozen, PLUG_IN_GAIT)
    only_lasi = {k: v for k, v in treadmill.markers.items() if k in ("LHEE", "RHEE", "LASI")}
    only_lasi["LASI"] = np.full_like(only_lasi["LASI"], np.nan)
    with pytest.raises(InputError, match="'LASI' is missing"):
        detect_progression(replace(treadmill, markers=only_lasi), PLUG_IN_GAIT)
