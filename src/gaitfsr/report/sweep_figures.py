"""A Fig. 8-style grid of a sweep's FSR limits (thesis §3.4, Fig. 8).

One row per perturbation kind (vertical, rotation), one column per frequency; each panel
draws, for every amplitude, the lower and upper limit (Eq. 3.5 fits of ``table1.csv``)
with the solved boundary points (``points.csv``) as markers, the unperturbed limits as a
black dashed reference, and, optionally, the thesis's own Table 1 curves at the same
condition as thin grey lines. Soft-penalty variants (conditions whose BOS exceeds g) are
drawn dash-dotted and labelled "soft"; strict conditions that are infeasible are listed
in the panel. Reads the sweep's files only: it computes nothing new. Figures are made
without pyplot's global state, so they are safe in worker processes.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from gaitfsr.errors import InputError
from gaitfsr.fsr.published.tables import table1

_KINDS = ("vertical", "rotation")
_COLOURS = ("#1b9e77", "#d95f02", "#7570b3", "#e7298a", "#66a61e", "#e6ab02")


def _read(path: Path) -> list[dict[str, str]]:
    if not path.is_file():
        raise InputError(f"sweep figure: {path} is missing; run 'gaitfsr fsr sweep' first")
    with path.open(newline="", encoding="utf-8") as handle:
        return list(csv.DictReader(handle))


def _coefficients(row: dict[str, str]) -> tuple[float, float, float] | None:
    try:
        a = (float(row["a1"]), float(row["a2"]), float(row["a3"]))
    except (KeyError, ValueError):
        return None
    return a if all(math.isfinite(v) for v in a) else None


def _amplitude_label(row: dict[str, str]) -> str:
    if row["kind"] == "vertical":
        return f"±{float(row['amplitude_m']) * 100:g} cm"
    return f"±{float(row['amplitude_deg']):.3g}°"


def _thesis_rows() -> dict[tuple[str, float, float], dict[str, tuple[float, float, float]]]:
    out: dict[tuple[str, float, float], dict[str, tuple[float, float, float]]] = {}
    for r in table1():
        key = (r.kind.value, r.frequency_hz, round(r.amplitude_si, 9))
        out[key] = {"lower": r.lower.coefficients, "upper": r.upper.coefficients}
    return out


def sweep_grid_figure(
    directory: str | Path, compare_thesis: bool = True, x_range_nd: tuple[float, float] = (-2.25, 0)
) -> Figure:
    """The Fig. 8-style grid of the sweep in ``directory`` (see the module docstring)."""
    root = Path(directory)
    table1 = _read(root / "table1.csv")
    points = _read(root / "points.csv")
    freqs = sorted({float(r["frequency_hz"]) for r in table1 if r["kind"] in _KINDS})
    if not freqs:
        freqs = [0.0]
    fig = Figure(figsize=(4.2 * len(freqs), 3.6 * len(_KINDS)), layout="constrained")
    axes = fig.subplots(len(_KINDS), len(freqs), squeeze=False, sharex=True, sharey=True)
    x = np.linspace(x_range_nd[0], x_range_nd[1], 100)
    thesis = _thesis_rows() if compare_thesis else {}
    unperturbed = [r for r in table1 if r["kind"] == "none" and r["contact"] == "strict"]
    for i, kind in enumerate(_KINDS):
        for j, f in enumerate(freqs):
            ax = axes[i][j]
            for r in unperturbed:
                a = _coefficients(r)
                if a is not None:
                    ax.plot(
                        x,
                        np.polyval(a, x),
                        "k--",
                        lw=1.0,
                        label="unperturbed" if r["limit"] == "lower" else None,
                    )
            rows = [r for r in table1 if r["kind"] == kind and float(r["frequency_hz"]) == f]
            amplitudes = sorted(
                {_amplitude_label(r) for r in rows}, key=lambda s: float(s.strip("±cm°"))
            )
            infeasible: list[str] = []
            for r in rows:
                colour = _COLOURS[amplitudes.index(_amplitude_label(r)) % len(_COLOURS)]
                soft = r["contact"] == "soft"
                a = _coefficients(r)
                label = _amplitude_label(r) + (" soft" if soft else "")
                if a is None:
                    if r["limit"] == "lower":
                        infeasible.append(
                            f"{label} {r['contact']}: no fit ({r['n_infeasible']} infeasible)"
                        )
                    continue
                ax.plot(
                    x,
                    np.polyval(a, x),
                    color=colour,
                    ls="-." if soft else "-",
                    lw=1.6,
                    label=label if r["limit"] == "lower" else None,
                )
                mine = [
                    p
                    for p in points
                    if p["condition"] == r["condition"]
                    and p["limit"] == r["limit"]
                    and p["status"] == "solved"
                ]
                ax.plot(
                    [float(p["x_nd"]) for p in mine],
                    [float(p["v_nd"]) for p in mine],
                    "o" if not soft else "^",
                    color=colour,
                    ms=3,
                )
                amp_si = float(r["amplitude_m"] if kind == "vertical" else r["amplitude_rad"])
                ref = thesis.get((kind, f, round(amp_si, 9)))
                if ref is not None and not soft:
                    ax.plot(
                        x, np.polyval(ref[r["limit"]], x), color=colour, lw=0.8, alpha=0.45, ls=":"
                    )
            if infeasible:
                ax.text(
                    0.02,
                    0.98,
                    "\n".join(infeasible),
                    transform=ax.transAxes,
                    va="top",
                    fontsize=7,
                    color="#a00",
                )
            ax.set_title(f"{kind}, {f:g} Hz", fontsize=10)
            ax.axhline(0.0, color="0.85", lw=0.6)
            ax.axvline(-1.0, color="0.85", lw=0.6)
            if i == len(_KINDS) - 1:
                ax.set_xlabel("x_nd (foot lengths from the stance toe)")
            if j == 0:
                ax.set_ylabel("v_nd (per sqrt(g h))")
            if ax.get_legend_handles_labels()[0]:
                ax.legend(fontsize=7, loc="lower left")
    note = "dotted: thesis Table 1 at the same condition" if compare_thesis else ""
    fig.suptitle(f"FSR limits by perturbation (Fig. 8 layout). {note}", fontsize=10)
    return fig


def write_sweep_grid(directory: str | Path, out_path: str | Path | None = None) -> Path:
    """Save :func:`sweep_grid_figure` as PNG (default ``DIR/fig8_grid.png``)."""
    root = Path(directory)
    path = Path(out_path) if out_path is not None else root / "fig8_grid.png"
    fig = sweep_grid_figure(root)
    fig.savefig(path, dpi=120)
    return path
