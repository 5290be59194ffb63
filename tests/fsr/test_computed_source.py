"""A sweep's output directory as an FSR-limits source."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
import pytest
from test_sweep import _true_coefficients, fake_point

from gaitfsr.errors import InputError
from gaitfsr.fsr.published.compare import computed_limits
from gaitfsr.fsr.published.computed_source import ComputedSource
from gaitfsr.fsr.published.tables import fsr_limits
from gaitfsr.fsr.sweep.cache import PointCache
from gaitfsr.fsr.sweep.conditions import thesis_conditions
from gaitfsr.fsr.sweep.engine import Family, SweepSettings, run_sweep, write_outputs
from gaitfsr.fsr.sweep.executors import SerialExecutor
from gaitfsr.model.perturbation import PerturbationKind


@pytest.fixture(scope="module")
def sweep_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    root = tmp_path_factory.mktemp("sweep")
    result = run_sweep(
        thesis_conditions(),
        SweepSettings(positions_nd=(-2.0, -1.0, -0.5, 0.0)),
        PointCache(root / "cache"),
        SerialExecutor(),
        progress=False,
        point_function=fake_point,
    )
    write_outputs(result, root)
    return root


def _table1(sweep_dir: Path) -> list[dict[str, str]]:
    with (sweep_dir / "table1.csv").open() as handle:
        return list(csv.DictReader(handle))


def test_returns_its_own_table1_rows_at_computed_conditions(sweep_dir: Path) -> None:
    source = ComputedSource(sweep_dir)
    rows = [r for r in _table1(sweep_dir) if r["a1"] and r["kind"] != "none"]
    checked = 0
    for r in rows:
        if r["contact"] == "strict" and r["exceeds_g"] == "True":
            continue
        kind = PerturbationKind.parse(r["kind"])
        f = float(r["frequency_hz"])
        limits = fsr_limits(
            kind,
            f,
            amplitude_m=float(r["amplitude_m"]) if kind is PerturbationKind.VERTICAL else None,
            amplitude_rad=float(r["amplitude_rad"]) if kind is PerturbationKind.ROTATION else None,
            source=source,
        )
        curve = limits.lower if r["limit"] == "lower" else limits.upper
        expected = [float(r[k]) for k in ("a1", "a2", "a3")]
        assert list(curve.coefficients) == pytest.approx(expected, abs=1e-12)  # type: ignore[attr-defined]
        checked += 1
    assert checked == 2 * 12
    assert source.name.startswith("computed:")


def test_interpolates_by_eq_3_6_and_warns_beyond_range(sweep_dir: Path) -> None:
    limits = computed_limits(sweep_dir, "rotation", 2.0, amplitude_rad=math.radians(7.0))
    assert limits.warnings == ()
    x = np.linspace(-2, 0, 5)
    for name, curve in (("lower", limits.lower), ("upper", limits.upper)):
        a1, a2, a3 = _true_coefficients("rotation", name, 2.0, math.radians(7.0))
        np.testing.assert_allclose(curve.value(x), a1 * x**2 + a2 * x + a3, atol=1e-9)
    far = computed_limits(sweep_dir, "vertical", 4.0, amplitude_m=0.2)
    assert any("beyond the computed range" in w for w in far.warnings)
    assert any("frequency 4 Hz" in w for w in far.warnings)


def test_unperturbed_and_beyond_g(sweep_dir: Path) -> None:
    none = computed_limits(sweep_dir, "none", 0.0)
    x = np.array([-1.5])
    a1, a2, a3 = _true_coefficients("vertical", "lower", 0.0, 0.0)
    np.testing.assert_allclose(none.lower.value(x), a1 * x**2 + a2 * x + a3, atol=1e-10)
    soft = computed_limits(sweep_dir, "vertical", 3.0, amplitude_m=0.10)
    assert any("soft-penalty" in w for w in soft.warnings)
    with pytest.raises(InputError, match=r"no Eq\. 3\.6 model"):
        computed_limits(sweep_dir, "vertical", 3.0, amplitude_m=0.10, family=Family.STRICT)
    strict_rot = computed_limits(
        sweep_dir, "rotation", 1.0, amplitude_rad=math.radians(5.0), family="strict"
    )
    assert strict_rot.warnings == ()


def test_bad_directories(tmp_path: Path, sweep_dir: Path) -> None:
    with pytest.raises(InputError, match=r"table1\.csv"):
        ComputedSource(tmp_path)
    with pytest.raises(InputError, match="no body"):
        ComputedSource(sweep_dir, body="2m-100kg-young-male")


def test_fsr_limits_accepts_the_directory_as_source(sweep_dir: Path) -> None:
    by_name = fsr_limits("rotation", 1.0, amplitude_rad=math.radians(5.0), source=str(sweep_dir))
    by_object = computed_limits(sweep_dir, "rotation", 1.0, amplitude_rad=math.radians(5.0))
    assert by_name.lower.value(np.array([-1.0])) == pytest.approx(
        by_object.lower.value(np.array([-1.0]))
    )
    assert by_name.source == by_object.source
    with pytest.raises(InputError, match="gaitfsr fsr sweep"):
        fsr_limits("rotation", 1.0, amplitude_rad=0.1, source="/no/such/dir")


SHIFT_ND = 0.05


def thesis_shifted_point(spec):  # type: ignore[no-untyped-def]
    """Boundary points on the thesis's own Table 1 curves (Table 2 at f=A=0 when
    unperturbed), the lower limit raised by SHIFT_ND."""
    from gaitfsr.fsr.points.status import PointStatus
    from gaitfsr.fsr.sweep.conditions import perturbation_from_spec
    from gaitfsr.fsr.sweep.executors import Outcome

    pert = perturbation_from_spec(spec["perturbation"])
    if pert.kind is PerturbationKind.NONE:
        ref = fsr_limits("none", 0.0)
    else:
        s = pert.sinusoids[0]
        amp = {
            "amplitude_m"
            if pert.kind is PerturbationKind.VERTICAL
            else "amplitude_rad": s.amplitude
        }
        ref = fsr_limits(pert.kind, s.frequency_hz, source="thesis-table1", **amp)
    x = np.array([float(spec["x_nd"])])
    if spec["limit"] == "lower":
        v = float(ref.lower.value(x)[0]) + SHIFT_ND
    else:
        v = float(ref.upper.value(x)[0])
    return Outcome(PointStatus.SOLVED, {"v_nd": v})


def test_thesis_comparison(tmp_path: Path) -> None:
    from gaitfsr.fsr.published.compare import thesis_comparison

    conditions = [c for c in thesis_conditions() if c.contact.value == "strict"][:5]
    result = run_sweep(
        conditions,
        SweepSettings(positions_nd=(-2.5, -2.0, -1.0, 0.0)),
        PointCache(tmp_path / "cache"),
        SerialExecutor(),
        progress=False,
        point_function=thesis_shifted_point,
    )
    write_outputs(result, tmp_path)
    rows = thesis_comparison(tmp_path)
    assert {(r.condition, r.limit) for r in rows} == {
        (c.name, lim) for c in conditions for lim in ("lower", "upper")
    }
    for r in rows:
        assert r.n_points == 3  # x = -2.5 lies outside [-2, 0]
        expected = SHIFT_ND if r.limit == "lower" else 0.0
        assert r.mean_abs_difference_nd == pytest.approx(expected, abs=1e-12)
        assert r.mean_difference_nd == pytest.approx(expected, abs=1e-12)
