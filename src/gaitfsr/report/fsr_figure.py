"""A figure like the thesis's Fig. 7: computed FSR limits beside published ones.

It draws what :func:`gaitfsr.fsr.region.compute_fsr` found (points and their Eq. 3.5
fits) and reference limits, by default the thesis's own unperturbed limits, its Table 2
at f = A = 0 for both kinds (vertical and rotation fits differ in their intercepts).
It computes nothing new.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from gaitfsr.fsr.ocp.problem import Limit
from gaitfsr.fsr.points.result import FSRResult
from gaitfsr.fsr.points.status import PointStatus
from gaitfsr.fsr.published.tables import published_limits, table2
from gaitfsr.model.perturbation import PerturbationKind
from gaitfsr.types import FloatArray

Curve = Callable[[FloatArray], FloatArray]


def thesis_unperturbed_references() -> dict[str, tuple[Curve, Curve]]:
    """The thesis's Table 2 at f = A = 0: {label: (lower(x), upper(x))}, both kinds."""
    out: dict[str, tuple[Curve, Curve]] = {}
    models = table2()
    for kind in (PerturbationKind.VERTICAL, PerturbationKind.ROTATION):
        lo = models[kind].polynomial("lower", 0.0, 0.0)
        up = models[kind].polynomial("upper", 0.0, 0.0)
        out[f"thesis Table 2, f = A = 0 ({kind.value} fit)"] = (lo.value, up.value)
    return out


def fsr_figure(
    result: FSRResult,
    references: Mapping[str, tuple[Curve, Curve]] | None = None,
    path: str | Path | None = None,
    title: str = "Feasible stability region (cf. thesis Fig. 7)",
    published: bool | None = None,
) -> Any:
    """Plot the computed limits (points + Eq. 3.5 fits) with reference limits.

    ``references`` maps a label to (lower(x_nd), upper(x_nd)) callables; None uses
    :func:`thesis_unperturbed_references`. ``published`` adds the published unperturbed
    limits the thesis's Fig. 7 compares with (Yang et al. 2008, Pai & Patton 1997;
    :func:`gaitfsr.fsr.published.tables.published_limits`); None: only for an unperturbed result.
    Returns the matplotlib Figure; writes it to ``path`` when given.
    """
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    refs = thesis_unperturbed_references() if references is None else dict(references)
    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    xs = [p.x_nd for p in result.points]
    grid = np.linspace(min([*xs, -2.25]), max([*xs, 0.0]), 200)
    colours = {Limit.LOWER: "tab:red", Limit.UPPER: "tab:red"}
    for limit, marker in ((Limit.LOWER, "v"), (Limit.UPPER, "^")):
        x, v = result.solved(limit)
        if x.size:
            ax.plot(x, v, marker, color=colours[limit], label=f"computed {limit.value} limit")
        fit = result.fits.get(limit)
        if fit is not None:
            ax.plot(grid, fit(grid), "-", color=colours[limit], lw=1.5)
        bad = [p for p in result.points if p.limit is limit and p.status is not PointStatus.SOLVED]
        if bad:
            ax.plot(
                [p.x_nd for p in bad],
                np.zeros(len(bad)),
                "x",
                color="grey",
                label=f"{limit.value}: not solved",
            )
    styles = ("--", ":", "-.")
    for i, (label, (lo, up)) in enumerate(refs.items()):
        style = styles[i % len(styles)]
        ax.plot(grid, lo(grid), style, color="black", lw=1.0, label=label)
        ax.plot(grid, up(grid), style, color="black", lw=1.0)
    if published is None:
        published = result.inputs.get("perturbation", {}).get("kind") == "none"
    if published:
        _draw_published(ax)
    ax.axvline(0.0, color="0.6", lw=0.8)
    ax.axvline(-1.0, color="0.6", lw=0.8)
    ax.text(0.0, ax.get_ylim()[1], " toe", va="top", fontsize=8, color="0.4")
    ax.text(-1.0, ax.get_ylim()[1], " heel", va="top", fontsize=8, color="0.4")
    ax.set_xlabel("x_nd: COM position from the stance toe / foot length")
    ax.set_ylabel("v_nd: COM velocity relative to the BOS / sqrt(g h)")
    ax.set_title(title)
    ax.legend(fontsize=7, loc="best")
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=120)
    return fig


def _draw_published(ax: Any) -> None:
    by_source: dict[str, list[tuple[float, float]]] = {}
    for point in published_limits():
        by_source.setdefault(point.source, []).append((point.x_nd, point.v_nd))
    for (source, xy), marker in zip(by_source.items(), ("s", "D", "o"), strict=False):
        x, v = zip(*xy, strict=True)
        ax.plot(x, v, marker, mfc="none", color="tab:blue", ms=5, ls="none", label=source)
