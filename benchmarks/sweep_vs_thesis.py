"""A thesis sweep beside the thesis's Table 1 (docs/sweeps.md's tables).

Usage: ``python -m benchmarks.sweep_vs_thesis DIR [--write]`` with ``DIR`` the output of
``gaitfsr fsr sweep --conditions thesis --out DIR``. Prints, per condition (strict
contact, and the soft-penalty rows of the conditions beyond g):

- the computed Eq. 3.5 rows beside the thesis's Table 1 rows;
- the mean |v_computed - v_thesis| over the solved points with x_nd in [-2, 0], per limit
  (``published.compare.thesis_comparison``);
- the region's width: the mean of upper - lower over the positions where both solved;
- whether the width shrinks with f and with A, per kind.

``--write`` replaces the tables in ``docs/sweeps.md`` between the ``thesis-sweep`` markers.
"""

from __future__ import annotations

import csv
import sys
from collections import defaultdict
from pathlib import Path

import numpy as np

from gaitfsr.fsr.published.compare import thesis_comparison
from gaitfsr.fsr.published.tables import table1

ROOT = Path(__file__).resolve().parents[1]


def _rows(path: Path) -> list[dict[str, str]]:
    with path.open(newline="", encoding="utf-8") as fh:
        return list(csv.DictReader(line for line in fh if not line.startswith("#")))


def _poly(a1: float, a2: float, a3: float) -> str:
    return f"{a1:+.3f} x^2 {a2:+.3f} x {a3:+.3f}"


def tables(directory: Path) -> str:
    points = _rows(directory / "points.csv")
    conditions = {r["condition"]: r for r in _rows(directory / "conditions.csv")}
    fits = {(r["condition"], r["limit"]): r for r in _rows(directory / "table1.csv")}
    thesis_rows = {(r.kind.value, r.frequency_hz, round(r.amplitude_si, 6)): r for r in table1()}
    gaps = {(c.condition, c.limit): c for c in thesis_comparison(directory)}

    solved: dict[str, dict[str, dict[float, float]]] = defaultdict(lambda: defaultdict(dict))
    for p in points:
        if p["status"] == "solved":
            solved[p["condition"]][p["limit"]][round(float(p["x_nd"]), 6)] = float(p["v_nd"])

    out = [
        "| condition | limit | computed (Eq. 3.5) | thesis Table 1 | mean abs dv_nd | mean dv_nd |",
        "|---|---|---|---|---|---|",
    ]
    widths: dict[str, float] = {}
    for name, cond in conditions.items():
        kind = cond["kind"]
        f = float(cond["frequency_hz"] or 0.0)
        amp = (
            float(cond["amplitude_m"] or 0.0)
            if kind == "vertical"
            else float(cond["amplitude_rad"] or 0.0)
        )
        ref = thesis_rows.get((kind, f, round(amp, 6)))
        for limit in ("lower", "upper"):
            fit = fits.get((name, limit))
            computed = (
                _poly(float(fit["a1"]), float(fit["a2"]), float(fit["a3"]))
                if fit is not None and fit["a1"]
                else "no fit"
            )
            thesis = ""
            if ref is not None:
                poly = ref.lower if limit == "lower" else ref.upper
                thesis = _poly(*poly.coefficients)
            gap = gaps.get((name, limit))
            mean_abs = "" if gap is None else f"{gap.mean_abs_difference_nd:.3f}"
            mean = "" if gap is None else f"{gap.mean_difference_nd:+.3f}"
            out.append(f"| {name} | {limit} | {computed} | {thesis} | {mean_abs} | {mean} |")
        lo, up = solved[name]["lower"], solved[name]["upper"]
        both = sorted(set(lo) & set(up))
        if both:
            widths[name] = float(np.mean([up[x] - lo[x] for x in both]))

    out += [
        "",
        "| condition | width (mean upper - lower, v_nd) | positions with both |",
        "|---|---|---|",
    ]
    for name in conditions:
        n = len(set(solved[name]["lower"]) & set(solved[name]["upper"]))
        w = widths.get(name)
        out.append(f"| {name} | {'' if w is None else f'{w:.3f}'} | {n} |")

    out += ["", _shrink(conditions, widths)]
    return "\n".join(out)


def _shrink(conditions: dict[str, dict[str, str]], widths: dict[str, float]) -> str:
    """Per kind (strict rows): does the width fall as f rises at each A, and as A rises
    at each f?"""
    lines = []
    for kind, unit_key in (("vertical", "amplitude_m"), ("rotation", "amplitude_rad")):
        rows = [
            (float(c["frequency_hz"]), float(c[unit_key]), widths[n])
            for n, c in conditions.items()
            if c["kind"] == kind and c.get("contact", "strict") == "strict" and n in widths
        ]
        if not rows:
            continue
        by_a: dict[float, list[tuple[float, float]]] = defaultdict(list)
        by_f: dict[float, list[tuple[float, float]]] = defaultdict(list)
        for f, a, w in rows:
            by_a[a].append((f, w))
            by_f[f].append((a, w))
        falls_f = sum(
            all(w2 <= w1 for (_, w1), (_, w2) in zip(sorted(v), sorted(v)[1:], strict=False))
            for v in by_a.values()
            if len(v) > 1
        )
        falls_a = sum(
            all(w2 <= w1 for (_, w1), (_, w2) in zip(sorted(v), sorted(v)[1:], strict=False))
            for v in by_f.values()
            if len(v) > 1
        )
        lines.append(
            f"{kind}: the width falls with f at {falls_f} of "
            f"{sum(len(v) > 1 for v in by_a.values())} amplitudes, and with A at {falls_a} of "
            f"{sum(len(v) > 1 for v in by_f.values())} frequencies (strict contact rows)."
        )
    return "\n".join(lines)


def main(argv: list[str]) -> int:
    args = [a for a in argv if not a.startswith("--")]
    if not args:
        print("usage: python -m benchmarks.sweep_vs_thesis DIR [--write]", file=sys.stderr)
        return 2
    text = tables(Path(args[0]))
    print(text)
    if "--write" in argv:
        doc = ROOT / "docs" / "sweeps.md"
        s = doc.read_text()
        begin, end = "<!-- thesis-sweep:begin -->", "<!-- thesis-sweep:end -->"
        head, rest = s.split(begin, 1)
        _, tail = rest.split(end, 1)
        doc.write_text(f"{head}{begin}\n{text}\n{end}{tail}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
