"""``gaitfsr fsr compute``: exit codes and the JSON shape (cheap paths, no NLP solved)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from gaitfsr.cli import main


def test_bad_input_exits_2(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["fsr", "compute", "--perturbation", "wobble"]) == 2
    assert "--perturbation" in capsys.readouterr().err
    assert main(["fsr", "compute", "--perturbation", "vertical", "--amplitude-m", "0.05"]) == 2
    assert "--frequency-hz" in capsys.readouterr().err
    assert main(["fsr", "compute", "--height", "-1"]) == 2
    assert main(["fsr", "compute", "--positions=-2:0"]) == 2
    assert main(["fsr", "compute", "--perturbation", "file"]) == 2
    assert main(["fsr", "compute", "--out", "result.txt"]) == 2
    assert main(["fsr", "compute", "--toe-reaction", "maybe"]) == 2
    assert main(["fsr", "compute", "--workers", "0"]) == 2
    assert "--workers" in capsys.readouterr().err


def test_missing_perturbation_file_exits_2(
    tmp_path: object, capsys: pytest.CaptureFixture[str]
) -> None:
    args = ["fsr", "compute", "--perturbation", "file", "--perturbation-file", "nope.csv"]
    assert main(args) == 2
    assert "nope.csv" in capsys.readouterr().err


def test_no_point_solved_exits_3_with_reasons_in_json(
    tmp_path: object, capsys: pytest.CaptureFixture[str]
) -> None:
    # 3 Hz, 10 cm: the BOS falls at 3.6 g, so no compressive toe contact exists (thesis
    # Table 1 conditions; issue 3) and every point is infeasible without solving
    args = [
        "fsr",
        "compute",
        "--perturbation",
        "vertical",
        "--frequency-hz",
        "3",
        "--amplitude-m",
        "0.10",
        "--positions=-1.5:-1:2",  # '=' since the value starts with '-'
        "--json",
    ]
    assert main(args) == 3
    out = json.loads(capsys.readouterr().out)
    assert out["schema_version"].startswith("gaitfsr.fsr-result/")
    assert {p["status"] for p in out["points"]} == {"infeasible"}
    assert all("g" in p["message"] and p["v_nd"] is None for p in out["points"])
    assert out["fit"] == {"lower": None, "upper": None}
    assert out["inputs"]["perturbation"]["kind"] == "vertical"
    assert len(out["points"]) == 4


def test_one_point_computes_and_writes_the_issue_json(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "fsr.json"
    args = [
        "fsr",
        "compute",
        "--positions=-1.25:-1.25:1",
        "--limits",
        "lower",
        "--mesh",
        "8",
        "--json",
        "--out",
        str(out),
    ]
    assert main(args) == 0
    printed = json.loads(capsys.readouterr().out)
    written = json.loads(out.read_text())
    assert printed["points"] == written["points"]
    (point,) = printed["points"]
    assert set(point) >= {"x_nd", "limit", "v_nd", "status", "message", "solve_time_s"}
    assert point["status"] == "solved" and point["limit"] == "lower"
    assert isinstance(point["v_nd"], float)
    assert printed["inputs"]["n_intervals"] == 8


def test_perturbation_flags_and_files_build_the_model_perturbation(tmp_path: Path) -> None:
    import argparse
    import math

    from gaitfsr.cli.fsr_compute_cmd import perturbation_from_args, perturbation_from_file
    from gaitfsr.errors import InputError
    from gaitfsr.model.perturbation import Axis, PerturbationKind

    def ns(**kw: object) -> argparse.Namespace:
        base = {
            "perturbation": "none",
            "frequency_hz": None,
            "amplitude_m": None,
            "amplitude_deg": None,
            "phase_deg": 0.0,
            "perturbation_file": None,
        }
        base.update(kw)
        return argparse.Namespace(**base)

    both = perturbation_from_args(
        ns(perturbation="combined", frequency_hz=1.0, amplitude_m=0.05, amplitude_deg=5.0)
    )
    assert both.kind is PerturbationKind.COMBINED
    pitch = next(s for s in both.sinusoids if s.axis is Axis.PITCH)
    assert pitch.amplitude == pytest.approx(math.radians(5.0))  # degrees only at the CLI
    csv_file = tmp_path / "track.csv"
    csv_file.write_text(
        "time_s,vertical_m,pitch_rad\n0,0,0\n0.1,0.01,0\n0.2,0.02,0.01\n0.3,0.01,0\n"
    )
    assert perturbation_from_file(csv_file).kind is PerturbationKind.RECORDED
    js = tmp_path / "sines.json"
    js.write_text(
        json.dumps(
            {
                "sinusoids": [
                    {"axis": "vertical", "amplitude": 0.02, "frequency_hz": 1.0},
                    {"axis": "vertical", "amplitude": 0.01, "frequency_hz": 3.0},
                ]
            }
        )
    )
    assert len(perturbation_from_file(js).sinusoids) == 2
    bad = tmp_path / "bad.json"
    bad.write_text('{"sinusoids": [{"axis": "sideways"}]}')
    with pytest.raises(InputError, match=r"bad\.json"):
        perturbation_from_file(bad)
