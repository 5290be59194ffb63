"""``gaitfsr fsr table``: JSON layout, sources, warnings and exit codes."""

from __future__ import annotations

import json
import math

import pytest

from gaitfsr.cli import main
from gaitfsr.fsr.published.tables import fsr_limits


def _run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = main(["fsr", "table", *argv])
    out = capsys.readouterr()
    return code, out.out, out.err


def test_json_is_table2_model(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = _run(
        capsys,
        "--perturbation",
        "rotation",
        "--frequency-hz",
        "3",
        "--amplitude-deg",
        "3",
        "--json",
    )
    assert code == 0
    data = json.loads(out)
    assert set(data) == {"lower", "upper", "source", "warnings"}
    ref = fsr_limits("rotation", 3.0, amplitude_rad=math.radians(3.0))
    assert data["lower"] == pytest.approx(list(ref.lower.coefficients))  # type: ignore[union-attr]
    # by hand from Table 2: upper a2 = -0.012 f - 0.158 A + 0.097 f A - 0.235
    a = math.radians(3.0)
    assert data["upper"][1] == pytest.approx(-0.012 * 3 - 0.158 * a + 0.097 * 3 * a - 0.235)
    assert data["source"] == "thesis-table2" and data["warnings"] == []


def test_table1_exact_row(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = _run(
        capsys,
        "--perturbation", "vertical", "--frequency-hz", "1", "--amplitude-m", "0.10",
        "--source", "thesis-table1", "--json",
    )  # fmt: skip
    assert code == 0
    data = json.loads(out)
    assert data["lower"] == [-0.041, -0.324, -0.283]
    assert data["upper"] == [-0.009, -0.194, 0.0]


def test_beyond_range_warns(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = _run(
        capsys,
        "--perturbation",
        "vertical",
        "--frequency-hz",
        "4",
        "--amplitude-m",
        "0.05",
        "--json",
    )
    assert code == 0
    assert len(json.loads(out)["warnings"]) == 1
    assert "4 Hz" in err


@pytest.mark.parametrize(
    "argv",
    [
        ("--perturbation", "vertical", "--frequency-hz", "2", "--amplitude-m", "0.05",
         "--source", "thesis-table1"),
        ("--perturbation", "vertical", "--frequency-hz", "1", "--amplitude-deg", "3"),
        ("--perturbation", "rotation", "--frequency-hz", "1", "--amplitude-m", "0.01"),
        ("--perturbation", "vertical", "--frequency-hz", "-1", "--amplitude-m", "0.01"),
        ("--perturbation", "sideways", "--frequency-hz", "1", "--amplitude-m", "0.01"),
        ("--perturbation", "vertical", "--frequency-hz", "1"),
        ("--perturbation", "rotation", "--frequency-hz", "1", "--amplitude-deg", "inf"),
    ],
)  # fmt: skip
def test_bad_input_exits_2(capsys: pytest.CaptureFixture[str], argv: tuple[str, ...]) -> None:
    code, _, _ = _run(capsys, *argv)
    assert code == 2
