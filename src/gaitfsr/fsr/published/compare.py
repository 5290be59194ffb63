"""A finished sweep's limits through :func:`~gaitfsr.fsr.published.tables.fsr_limits`,
and its solved points against the thesis's tables (Table 1 rows, Table 2 at f = A = 0)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from gaitfsr.errors import InputError
from gaitfsr.fsr.published.computed_source import ComputedSource, csv_float, read_csv_rows
from gaitfsr.fsr.published.limits import FSRLimits
from gaitfsr.fsr.published.tables import fsr_limits
from gaitfsr.fsr.sweep.layout import Family
from gaitfsr.model.perturbation import PerturbationKind


def computed_limits(
    directory: str | Path,
    kind: PerturbationKind | str,
    frequency_hz: float,
    amplitude_m: float | None = None,
    amplitude_rad: float | None = None,
    family: Family | str = Family.SOFT_WHERE_NEEDED,
    body: str | None = None,
) -> FSRLimits:
    """``fsr_limits`` from a sweep directory: its rows at computed conditions, else Eq. 3.6."""
    fam = family if isinstance(family, Family) else Family(str(family))
    source = ComputedSource(Path(directory), fam, body)
    return fsr_limits(kind, frequency_hz, amplitude_m, amplitude_rad, source=source)


@dataclass(frozen=True, slots=True)
class ThesisComparison:
    """A computed condition's solved points against the thesis's limit at the same x_nd."""

    condition: str
    contact: str
    limit: str
    n_points: int
    mean_abs_difference_nd: float
    mean_difference_nd: float
    thesis_source: str


def thesis_comparison(
    directory: str | Path, x_range_nd: tuple[float, float] = (-2.0, 0.0)
) -> list[ThesisComparison]:
    """Per condition and limit: mean |v_computed - v_thesis| over the solved points with
    x_nd in ``x_range_nd`` (feasible points only), and the signed mean (computed - thesis).

    The thesis's limit is its Table 1 row at the same condition; for the unperturbed
    condition, which Table 1 lacks, Table 2 at f = A = 0 (the intersection of the two
    kinds, as ``fsr_limits('none')`` gives it).
    """
    root = Path(directory)
    points = read_csv_rows(root / "points.csv")
    conditions = {r["condition"]: r for r in read_csv_rows(root / "conditions.csv")}
    out = []
    for name, cond in conditions.items():
        kind = PerturbationKind.parse(cond["kind"])
        f = csv_float(cond["frequency_hz"])
        try:
            if kind is PerturbationKind.NONE:
                ref = fsr_limits("none", 0.0)
            elif kind is PerturbationKind.VERTICAL:
                ref = fsr_limits(
                    kind, f, amplitude_m=csv_float(cond["amplitude_m"]), source="thesis-table1"
                )
            elif kind is PerturbationKind.ROTATION:
                ref = fsr_limits(
                    kind, f, amplitude_rad=csv_float(cond["amplitude_rad"]), source="thesis-table1"
                )
            else:
                continue
        except InputError:
            continue  # no thesis row at this condition
        for limit in ("lower", "upper"):
            mine = [
                p
                for p in points
                if p["condition"] == name
                and p["limit"] == limit
                and p["status"] == "solved"
                and x_range_nd[0] <= float(p["x_nd"]) <= x_range_nd[1]
            ]
            if not mine:
                continue
            x = np.array([float(p["x_nd"]) for p in mine])
            v = np.array([float(p["v_nd"]) for p in mine])
            curve = ref.lower if limit == "lower" else ref.upper
            diff = v - curve.value(x)
            out.append(
                ThesisComparison(
                    name,
                    cond["contact"],
                    limit,
                    int(x.size),
                    float(np.mean(np.abs(diff))),
                    float(np.mean(diff)),
                    ref.source,
                )
            )
    return out
