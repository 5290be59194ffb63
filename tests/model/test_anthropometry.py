from __future__ import annotations

import json
import math
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from gaitfsr.cli import main
from gaitfsr.errors import InputError
from gaitfsr.model.anthropometry import WINTER_TABLE, StrengthProfile, winter
from gaitfsr.model.indices import Segment


@given(st.floats(0.6, 2.4), st.floats(15.0, 250.0))
def test_segment_masses_sum_to_body_mass(height: float, mass: float) -> None:
    body = winter(height, mass)
    assert math.isclose(sum(s.mass_kg for s in body.segments), mass, rel_tol=1e-12)


def test_thesis_body_matches_winter_fractions() -> None:
    body = winter(1.8, 80.0)
    thigh = body.segment(Segment.LEFT_THIGH)
    assert thigh.mass_kg == pytest.approx(0.100 * 80.0)
    assert thigh.length_m == pytest.approx((0.530 - 0.285) * 1.8)
    assert thigh.com_from_proximal_m == pytest.approx(0.433 * thigh.length_m)
    assert thigh.inertia_kgm2 == pytest.approx(8.0 * (0.323 * thigh.length_m) ** 2)
    assert body.foot_length_m == pytest.approx(WINTER_TABLE["foot"].length_fraction_of_height * 1.8)
    assert body.foot.toe_x_m - body.foot.heel_x_m == pytest.approx(body.foot_length_m)


@pytest.mark.parametrize(
    ("height", "mass"), [(0.0, 80.0), (-1.8, 80.0), (float("nan"), 80.0), (1.8, 0.0), (1.8, -3)]
)
def test_bad_body_size_is_input_error(height: float, mass: float) -> None:
    with pytest.raises(InputError, match=r"height_m|mass_kg"):
        winter(height, mass)


def test_unknown_strength_profile_names_choices() -> None:
    with pytest.raises(InputError, match="young-male"):
        winter(1.8, 80.0, strength="feeble")
    assert StrengthProfile.parse("older-female") is StrengthProfile.OLDER_FEMALE


def test_cli_model_info_json(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["model", "info", "--height", "1.8", "--mass", "80", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert {"segments", "foot_length_m", "body_mass_kg", "body_height_m"} <= set(data)
    names = [s["name"] for s in data["segments"]]
    assert len(names) == 7 and "hat" in names
    assert sum(s["mass_kg"] for s in data["segments"]) == pytest.approx(80.0)
    for s in data["segments"]:
        assert {"name", "mass_kg", "length_m", "com_from_proximal_m", "inertia_kgm2"} <= set(s)


def test_cli_bad_input_exit_code_2(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["model", "info", "--height", "-1"]) == 2
    assert "height_m" in capsys.readouterr().err
    assert main(["model", "info", "--strength", "weak"]) == 2


@pytest.mark.parametrize(
    ("height", "mass"), [(1.75, 7.0), (1.75, 320.0), (0.45, 60.0), (2.6, 60.0), (1.75, 9.9)]
)
def test_one_body_range_for_every_reader_and_command(
    tmp_path: Path, height: float, mass: float
) -> None:
    """The model, assess, kinematics, C3D metadata, sweep condition files and cohort
    manifests refuse the same bodies (model/anthropometry.py), and accept the same ones."""
    from gaitfsr.cli.mocap_cmd import subject_for
    from gaitfsr.fsr.sweep.conditions import load_conditions
    from gaitfsr.mocap.io import c3d
    from gaitfsr.mocap.io.trial import Subject
    from gaitfsr.pipeline.assess import body_values
    from gaitfsr.pipeline.cohort import read_manifest

    trial: Any = SimpleNamespace(subject=Subject(), path="t.c3d")
    conditions = tmp_path / "c.csv"
    conditions.write_text(f"kind,height_m,mass_kg\nnone,{height},{mass}\n", encoding="utf-8")
    (tmp_path / "t.c3d").touch()
    manifest = tmp_path / "m.csv"
    manifest.write_text(
        f"participant,group,condition,trial,height_m,mass_kg\np,g,c,t.c3d,{height},{mass}\n",
        encoding="utf-8",
    )
    params = {"PROCESSING": {"HEIGHT": np.array([height * 1000.0]), "BODYMASS": np.array([mass])}}
    checks = [
        lambda: winter(height, mass),
        lambda: body_values(Path("t.c3d"), None, None, height, mass),
        lambda: body_values(Path("t.c3d"), height, mass, None, None),
        lambda: subject_for(trial, height, mass),
        lambda: c3d._subject("t.c3d", params),
        lambda: load_conditions(conditions),
        lambda: read_manifest(manifest),
    ]
    for check in checks:
        with pytest.raises(InputError, match=r"\[0\.5, 2\.5\] m|\[10, 300\] kg"):
            check()
    ok = {"PROCESSING": {"HEIGHT": np.array([2500.0]), "BODYMASS": np.array([10.0])}}
    assert c3d._subject("t.c3d", ok).mass_kg == 10.0
    assert subject_for(trial, 0.5, 300.0).mass_kg == 300.0
    manifest.write_text(
        "participant,group,condition,trial,height_m,mass_kg\np,g,c,t.c3d,0.5,300\n",
        encoding="utf-8",
    )
    assert read_manifest(manifest)[0].mass_kg == 300.0
