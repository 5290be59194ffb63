"""The Fig. 7-like figure: computed points, the thesis's limits and, for an unperturbed
region, the published limits the thesis compares with."""

from __future__ import annotations

import itertools
from pathlib import Path

import pytest

from gaitfsr.fsr.ocp.problem import Limit
from gaitfsr.fsr.points.result import FSRPoint, FSRResult
from gaitfsr.fsr.points.status import PointStatus
from gaitfsr.fsr.published.fit import LimitFit
from gaitfsr.fsr.published.tables import published_limits
from gaitfsr.report.fsr_figure import fsr_figure


def test_published_limits_are_in_this_packages_coordinates() -> None:
    points = published_limits()
    yang = [p for p in points if p.source.startswith("Yang")]
    pai = [p for p in points if p.source.startswith("Pai")]
    assert len(yang) == 6 and {p.limit for p in yang} == {"lower"}
    assert len(pai) == 2 and {p.limit for p in pai} == {"upper"}
    # a backward boundary falls as the COM moves forward; at the toe (x_nd = 0) the
    # forward one is zero (the COM over the toe at rest)
    ordered = sorted(yang, key=lambda p: p.x_nd)
    assert all(a.v_nd > b.v_nd for a, b in itertools.pairwise(ordered))
    assert next(p.v_nd for p in pai if p.x_nd == 0.0) == 0.0


def _result(kind: str) -> FSRResult:
    points = tuple(
        FSRPoint(x, limit, PointStatus.SOLVED, "scripted", v_nd=v)
        for x in (-1.5, -1.0)
        for limit, v in ((Limit.LOWER, -0.1 * x), (Limit.UPPER, 0.3 - 0.1 * x))
    )
    no_fits: dict[Limit, LimitFit | None] = {Limit.LOWER: None, Limit.UPPER: None}
    return FSRResult(points, no_fits, {"perturbation": {"kind": kind}})


@pytest.mark.parametrize(("kind", "shown"), [("none", True), ("vertical", False)])
def test_published_limits_appear_only_beside_an_unperturbed_region(
    kind: str, shown: bool, tmp_path: Path
) -> None:
    path = tmp_path / "fig7.png"
    fig = fsr_figure(_result(kind), path=path)
    labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert any("Yang" in t for t in labels) is shown
    assert any("Pai & Patton" in t for t in labels) is shown
    assert any("thesis Table 2" in t for t in labels)
    assert path.stat().st_size > 10_000
