"""The computed unperturbed FSR beside the thesis's and the published limits (docs/fsr.md).

Usage: ``python -m benchmarks.fsr_published [--write]`` after ``make bench BENCH=fsr``
(which writes ``benchmarks/out/fsr_unperturbed.json``). Prints the Markdown table and
the Eq. 3.5 fits; ``--write`` replaces them in ``docs/fsr.md`` between its ``published``
markers.

The published columns are the papers' values at the grid's positions, in this package's
coordinates, as packaged in ``gaitfsr/data/published_limits.csv`` (sources and
conversions there; :func:`gaitfsr.fsr.tables.published_limits`).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

from gaitfsr.fsr.tables import published_limits, table2
from gaitfsr.model.perturbation import PerturbationKind

RESULT = Path(__file__).resolve().parent / "out" / "fsr_unperturbed.json"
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


def table(result: dict) -> str:
    """The Markdown table and fit lines for one ``FSRResult`` JSON."""
    models = table2()
    solved: dict[str, dict[float, float]] = {"lower": {}, "upper": {}}
    for p in result["points"]:
        if p["status"] == "solved":
            solved[p["limit"]][round(float(p["x_nd"]), 6)] = float(p["v_nd"])
    xs = sorted(set(solved["lower"]) | set(solved["upper"]))

    def thesis(kind: PerturbationKind, limit: str, x: float) -> float:
        return float(np.asarray(models[kind].polynomial(limit, 0.0, 0.0).value(x)))

    vert, rot = PerturbationKind.VERTICAL, PerturbationKind.ROTATION
    yang, pai = _published()
    head = (
        "| x_nd | lower (here) | thesis T2 vert | thesis T2 rot | Yang 2008 7-link "
        "| upper (here) | thesis T2 vert | thesis T2 rot | Pai & Patton 1997 |"
    )
    lines = [head, "|" + "---|" * 9]
    for x in xs:
        cells = [
            f"{x:.2f}",
            _cell(solved["lower"].get(x)),
            _cell(thesis(vert, "lower", x)),
            _cell(thesis(rot, "lower", x)),
            _cell(yang.get(x)),
            _cell(solved["upper"].get(x)),
            _cell(thesis(vert, "upper", x)),
            _cell(thesis(rot, "upper", x)),
            _cell(pai.get(x)),
        ]
        lines.append("| " + " | ".join(cells) + " |")
    fits = result["fit_details"]
    lo, up = fits["lower"], fits["upper"]
    a, b, c = lo["coefficients"]
    ua, ub, _ = up["coefficients"]
    lines += [
        "",
        f"Eq. 3.5 fits: lower `v = {a:.4f} x^2 {b:+.3f} x {c:+.3f}` (RMS residual "
        f"{lo['rms_residual_nd']:.3f}); upper through the origin `v = {ua:.3f} x^2 {ub:+.3f} x` "
        f"(RMS {up['rms_residual_nd']:.3f}; the free fit's RMS is "
        f"{up['free_rms_residual_nd']:.3f}: the computed upper limit does not pass through "
        "the origin).",
    ]
    inside = [x for x in xs if -2.0 - 1e-9 <= x <= -1.0 + 1e-9]
    gaps = []
    for limit in ("lower", "upper"):
        d = [abs(solved[limit][x] - thesis(vert, limit, x)) for x in inside if x in solved[limit]]
        gaps.append(max(d) if d else float("nan"))
    lines.append(
        f"Largest distance from the thesis's Table 2 (vertical, f = A = 0) on [-2, -1]: "
        f"{gaps[0]:.3f} (lower), {gaps[1]:.3f} (upper)."
    )
    return "\n".join(lines)


def main(argv: list[str]) -> int:
    if not RESULT.exists():
        print(f"{RESULT} is missing: run `make bench BENCH=fsr` first", file=sys.stderr)
        return 2
    text = table(json.loads(RESULT.read_text()))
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
