"""The kinematics table on a synthetic perturbed treadmill trial (E2's generator, thesis
plate layout) against its ground truth: platform, COM, feet, direction, belt speed."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from gaitfsr.mocap.io.c3d import read_trial
from gaitfsr.mocap.kinematics_table import kinematics_table
from gaitfsr.mocap.synthetic import GroundTruth, SyntheticSpec, synthesize_c3d
from gaitfsr.model.perturbation import Axis, Perturbation, Sinusoid


def _rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.nanmean(x**2)))


@pytest.fixture(scope="module")
def synthetic(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, GroundTruth]:
    pert = Perturbation(
        (Sinusoid(Axis.VERTICAL, 0.02, 1.5), Sinusoid(Axis.PITCH, math.radians(2.0), 0.8))
    )
    path = tmp_path_factory.mktemp("syn") / "perturbed.c3d"
    truth = synthesize_c3d(path, SyntheticSpec(duration_s=8.0, perturbation=pert, seed=3))
    return path, truth


def test_table_recovers_the_ground_truth(synthetic: tuple[Path, GroundTruth]) -> None:
    path, truth = synthetic
    table = kinematics_table(read_trial(path))
    c = table.columns
    fw, up = truth.forward, truth.up
    assert table.markerset == "thesis-plates" and table.com.method.value == "sacral-plate"
    assert float(table.progression.forward @ fw) > math.cos(math.radians(0.2))
    assert table.progression.speed_m_s == pytest.approx(truth.belt_speed_m_s, rel=0.02)
    # platform: 2 cm heave and 2 deg pitch recovered to well under a millimetre / 0.05 deg
    assert np.nanmax(np.abs(c["platform_y_m"] - truth.platform_vertical_m)) < 1e-3
    assert np.nanmax(np.abs(c["platform_pitch_rad"] - truth.platform_pitch_rad)) < math.radians(
        0.05
    )
    # COM (the generator places the sacral plate at the documented proxy offset)
    assert np.nanmax(np.abs(c["com_x_m"] - truth.com_m @ fw)) < 1e-3
    assert np.nanmax(np.abs(c["com_y_m"] - truth.com_m @ up)) < 1.5e-3
    assert _rms(c["com_vx_m_s"] - truth.com_velocity_m_s @ fw) < 0.005
    for foot in table.feet:
        side = foot.side
        assert foot.foot_length_m == pytest.approx(truth.foot_length_m, abs=2e-3)
        assert "LTOEV" in foot.note or "RTOEV" in foot.note
        assert _rms(c[f"{side}_toe_x_m"] - truth.toe_point_m[side] @ fw) < 3e-3
        assert _rms(c[f"{side}_heel_x_m"] - truth.heel_point_m[side] @ fw) < 3e-3
        rel = c[f"com_x_rel_{side}_toe_m"] - (truth.com_m - truth.toe_point_m[side]) @ fw
        assert _rms(rel) < 3e-3
