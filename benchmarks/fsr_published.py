"""The computed unperturbed FSR beside the thesis's and the published limits (docs/fsr.md).

Usage: ``python -m benchmarks.fsr_published [--write]`` after ``make bench BENCH=fsr``
(which writes ``benchmarks/out/fsr_unperturbed.json``). Prints the Markdown table and
the Eq. 3.5 fits; ``--write`` replaces them in ``docs/fsr.md`` between its ``published``
markers.

The published columns are the papers' values at the grid's positions, in this package's
coordinates, as packaged in ``gaitfsr/data/published_limits.csv`` (sources and
conversions there; :func:`gaitfsr.fsr.published.tables.published_limits`).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

import numpy as np

from gaitfsr.fsr.published.tables import published_limits, table2
from gaitfsr.model.perturbation import PerturbationKind

RESULT = Path(__file__).resolve().parent / "out" / "fsr_unperturbed.json"
LITERAL = RESULT.with_name("fsr_unperturbed_literal.json")
#: written by benchmarks/ga_vs_collocation.py when it has run (optional here)
GA = RESULT.with_name("ga_unperturbed.json")
DOC = Path(__file__).resolve().parents[1] / "docs" / "fsr.md"
BEGIN, END = "<!-- published:begin -->", "<!-- published:end -->"


def _published() -> tuple[dict[float, float], dict[float, float]]:
    """Yang et al. 2008 (lower) and Pai & Patton 1997 (upper) at x_nd, as packaged."""
    yang: dict[float, float] = {}
    pai: dict[float, float] = {}
    for p in published_limits():
        (yang if p.source.startswith("Yang") else pai)[round(p.x_nd, 6)] = p.v_nd
    return yang, pai


def _cell(value: float | None) -> str:
    return "" if value is None else f"{value:.3f}"


def _solved(result: dict[str, Any] | None) -> dict[str, dict[float, float]]:
    solved: dict[str, dict[float, float]] = {"lower": {}, "upper": {}}
    for p in (result or {}).get("points", []):
        if p["status"] == "solved":
            solved[p["limit"]][round(float(p["x_nd"]), 6)] = float(p["v_nd"])
    return solved


def table(
    result: dict[str, Any], literal: dict[str, Any] | None = None, ga: dict[str, Any] | None = None
) -> str:
    """The Markdown table and fit lines: the default formulation's ``FSRResult`` JSON,
    and beside it (when given) the ``thesis-literal`` one and the GA's."""
    models = table2()
    solved, lit, gas = _solved(result), _solved(literal), _solved(ga)
    xs = sorted(set(solved["lower"]) | set(solved["upper"]))

    def thesis(kind: PerturbationKind, limit: str, x: float) -> float:
        return float(np.asarray(models[kind].polynomial(limit, 0.0, 0.0).value(x)))

    vert, rot = PerturbationKind.VERTICAL, PerturbationKind.ROTATION
    yang, pai = _published()
    head = (
        "| x_nd | lower: grounded | thesis-literal | GA | thesis T2 vert | thesis T2 rot "
        "| Yang 2008 7-link | upper: grounded | thesis-literal | GA | thesis T2 vert "
        "| thesis T2 rot | Pai & Patton 1997 |"
    )
    lines = [head, "|" + "---|" * 13]
    for x in xs:
        cells = [f"{x:.2f}"]
        for limit, published in (("lower", yang), ("upper", pai)):
            cells += [
                _cell(solved[limit].get(x)),
                _cell(lit[limit].get(x)),
                _cell(gas[limit].get(x)),
                _cell(thesis(vert, limit, x)),
                _cell(thesis(rot, limit, x)),
                _cell(published.get(x)),
            ]
        lines.append("| " + " | ".join(cells) + " |")
    fits = result["fit_details"]
    lo, up = fits["lower"], fits["upper"]
    a, b, c = lo["coefficients"]
    ua, ub, _ = up["coefficients"]
    lines += [
        "",
        f"Eq. 3.5 fits of the grounded region: lower `v = {a:.4f} x^2 {b:+.3f} x {c:+.3f}` "
        f"(RMS residual {lo['rms_residual_nd']:.3f}); upper through the origin "
        f"`v = {ua:.3f} x^2 {ub:+.3f} x` (RMS {up['rms_residual_nd']:.3f}; the free fit's "
        f"RMS is {up['free_rms_residual_nd']:.3f}).",
    ]
    goal_xs = (-2.0, -1.5, -1.0)
    lower_gap = max(
        max(
            min(thesis(vert, "lower", x), yang[x]) - solved["lower"][x],
            0.0,
            solved["lower"][x] - max(thesis(vert, "lower", x), yang[x]),
        )
        for x in goal_xs
        if x in solved["lower"]
    )
    upper_gap = max(
        abs(solved["upper"][x] - thesis(vert, "upper", x)) for x in goal_xs if x in solved["upper"]
    )
    lines.append(
        f"At x_nd = -2, -1.5, -1: the grounded lower limit lies at most {lower_gap:.3f} "
        f"outside the band the thesis and Yang et al. span (goal 0.05), the upper at most "
        f"{upper_gap:.3f} from the thesis's (goal 0.07)."
    )
    return "\n".join(lines)


def main(argv: list[str]) -> int:
    if not RESULT.exists():
        print(f"{RESULT} is missing: run `make bench BENCH=fsr` first", file=sys.stderr)
        return 2

    def optional(path: Path) -> dict[str, Any] | None:
        return json.loads(path.read_text()) if path.exists() else None

    text = table(json.loads(RESULT.read_text()), optional(LITERAL), optional(GA))
    print(text)
    if "--write" in argv:
        doc = DOC.read_text()
        if BEGIN not in doc or END not in doc:
            print(f"{DOC} has no {BEGIN} ... {END} markers", file=sys.stderr)
            return 2
        head, rest = doc.split(BEGIN, 1)
        _, tail = rest.split(END, 1)
        DOC.write_text(f"{head}{BEGIN}\n{text}\n{END}{tail}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
