"""``gaitfsr kinematics``: exit codes, messages and the CSV's content on real files."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest

from gaitfsr.cli import main

pytestmark = pytest.mark.realdata


def _read_csv(path: Path) -> dict[str, np.ndarray]:
    with open(path, newline="") as fh:
        rows = list(csv.reader(fh))
    header, body = rows[0], rows[1:]
    data = np.array([[float(v) if v else np.nan for v in r] for r in body])
    return {h: data[:, k] for k, h in enumerate(header)}


def test_overground_table(
    shared_data: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "k.csv"
    trial = shared_data / "overground/walkNorm_NP1002a07.c3d"  # walks along -y
    assert main(["kinematics", str(trial), "--out", str(out), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["com"]["method"] == "segmental"
    assert summary["progression"]["locomotion"] == "overground"
    cols = _read_csv(out)
    assert cols["time_s"].size == summary["n_frames"] == 568
    # walking forward at ~1.1 m/s along the detected direction, COM ~0.6 H high
    assert np.nanmean(cols["com_vx_m_s"]) == pytest.approx(1.1, abs=0.15)
    assert np.nanmean(cols["com_y_m"]) == pytest.approx(0.6 * 1.2, abs=0.08)
    # heel behind toe along the walking direction, by about a foot length
    fl = np.nanmedian(cols["left_toe_x_m"] - cols["left_heel_x_m"])
    assert fl == pytest.approx(summary["feet"]["left"]["foot_length_m"], abs=0.02)


def test_treadmill_table(shared_data: Path, tmp_path: Path) -> None:
    out = tmp_path / "k.csv"
    trial = shared_data / "treadmill/treadmill_no_events.c3d"
    assert main(["kinematics", str(trial), "--out", str(out)]) == 0
    cols = _read_csv(out)
    # the pelvis stays in place; relative to a foot the COM moves forward at belt speed
    assert abs(np.nanmean(cols["com_vx_m_s"])) < 0.05
    assert np.nanmean(cols["com_vx_rel_left_toe_m_s"]) == pytest.approx(0.0, abs=0.1)
    assert np.nanpercentile(cols["com_vx_rel_left_toe_m_s"], 50) > 0.5  # stance: belt speed


def test_no_metadata_needs_height_and_mass(
    shared_data: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    trial = shared_data / "overground/PlugInC3D.c3d"
    out = tmp_path / "k.csv"
    assert main(["kinematics", str(trial), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "--height" in err and "--mass" in err and "PlugInC3D.c3d" in err
    assert len(err.strip().splitlines()) == 1
    code = main(
        ["kinematics", str(trial), "--out", str(out), "--height", "1.75", "--mass", "70", "--json"]
    )
    assert code == 0
    summary = json.loads(capsys.readouterr().out)
    gaps = [iv for iv in summary["invalid_intervals"] if iv["name"] == "LHEE"]
    assert gaps and all("not interpolated" in iv["reason"] for iv in gaps)
    cols = _read_csv(out)
    assert np.isnan(cols["left_heel_x_m"]).mean() > 0.3  # the gaps stay gaps


def test_bad_inputs_exit_2(
    shared_data: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "k.csv"
    trial = shared_data / "treadmill/treadmill_events.c3d"
    assert main(["kinematics", str(tmp_path / "missing.c3d"), "--out", str(out)]) == 2
    assert main(["kinematics", str(trial), "--out", str(out), "--height", "17.2"]) == 2
    assert "--height" in capsys.readouterr().err
    assert main(["kinematics", str(trial), "--out", str(out), "--markers", "nope"]) == 2
    assert main(["kinematics", str(trial), "--out", str(out), "--markers", "thesis-plates"]) == 2
    assert "LFH" in capsys.readouterr().err


def test_out_folder_is_created_and_a_replaced_file_is_named(
    shared_data: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    trial = shared_data / "treadmill/treadmill_no_events.c3d"
    out = tmp_path / "new" / "deeper" / "k.csv"
    assert main(["kinematics", str(trial), "--out", str(out), "--json"]) == 0
    assert out.is_file() and "warning" not in capsys.readouterr().err
    assert main(["kinematics", str(trial), "--out", str(out), "--json"]) == 0
    assert capsys.readouterr().err.strip() == f"gaitfsr kinematics: warning: replaced {out}"
    afile = tmp_path / "AFILE"
    afile.write_text("", encoding="utf-8")
    assert main(["kinematics", str(trial), "--out", str(afile / "k.csv")]) == 2
    assert "AFILE is a file" in capsys.readouterr().err


def test_kinematics_takes_the_one_body_range(
    shared_data: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    trial = shared_data / "overground/PlugInC3D.c3d"
    out = tmp_path / "k.csv"
    argv = ["kinematics", str(trial), "--out", str(out), "--height", "1.75"]
    assert main([*argv, "--mass", "7"]) == 2  # 5-350 kg was accepted here alone
    assert "--mass must lie in [10, 300] kg" in capsys.readouterr().err
    assert not out.exists()
