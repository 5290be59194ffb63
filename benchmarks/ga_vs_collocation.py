"""The thesis's GA beside collocation on the GA's own physics (docs/evolutionary.md).

Usage: ``python -m benchmarks.ga_vs_collocation [--write] [--quick]``. Takes ~20 CPU
minutes the first time, so it is not part of ``make bench``; every GA run and the
collocation points are cached under ``benchmarks/out/ga_vs_collocation/`` (keyed by
their settings), so a rerun only redraws. Writes ``docs/images/ga-convergence.png``
(best feasible v_nd against simulated swings, per limit and seed, beside the collocation
optimum and the thesis's Table 2 at f = A = 0) and ``docs/images/ga-convergence.json``
(the numbers it shows); prints the Markdown table, which ``--write`` puts into
``docs/evolutionary.md`` between its ``ga-study`` markers. ``--quick`` runs a small
budget into a separate cache (to try the script).

Like with like: both solvers see the thesis-literal formulation (``THESIS_LITERAL``),
unperturbed, with the stance heel on the body model's contact
elements (``StanceHeel.BODY_MODEL``, as the GA's forward simulation has it) and the soft
toe reaction (the thesis's penalty; the GA with ``soft_contact=True``).
"""

from __future__ import annotations

import hashlib
import json
import math
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
FIGURE = ROOT / "docs" / "images" / "ga-convergence.png"
DATA = ROOT / "docs" / "images" / "ga-convergence.json"
DOC = ROOT / "docs" / "evolutionary.md"
BEGIN, END = "<!-- ga-study:begin -->", "<!-- ga-study:end -->"
#: Bump when the GA or the cost changes in a way the settings do not show.
STUDY_VERSION = "ga-study-1"


@dataclass(frozen=True)
class GARun:
    x_nd: float
    limit: str
    seed: int
    population: int
    generations: int
    search: str = "ga-adaptive"
    #: AdaptivePenalty.maximum (1: the factor never exceeds the given weights).
    max_factor: float = 1e3


#: x_nd = -1.5: both limits, three seeds to 12,800 swings; the fixed-weight search
#: ("ga-fixed") to 6,400 beside them; the adaptive factor capped at the given weights
#: (seed 1, lower, 32,000 swings: it stayed at 1 for 241 of 250 generations). x_nd = -2
#: and -1: one moderate budget (6,400).
FULL_RUNS = (
    *(GARun(-1.5, lim, s, 128, 100) for lim in ("lower", "upper") for s in (1, 2, 3)),
    *(GARun(-1.5, lim, 1, 128, 50, "ga-fixed") for lim in ("lower", "upper")),
    GARun(-1.5, "lower", 1, 128, 250, max_factor=1.0),
    *(GARun(x, lim, 1, 128, 50) for x in (-2.0, -1.0) for lim in ("lower", "upper")),
)
QUICK_RUNS = (GARun(-1.5, "lower", 1, 16, 6), GARun(-1.5, "upper", 1, 16, 6))
POSITIONS = (-2.0, -1.5, -1.0)


def _formulation() -> Any:
    from gaitfsr.fsr.ocp.problem import THESIS_LITERAL, ReactionConstraint, StanceHeel

    return THESIS_LITERAL.with_(
        stance_heel=StanceHeel.BODY_MODEL, toe_reaction=ReactionConstraint.SOFT
    )


def _key(payload: dict[str, Any]) -> str:
    text = json.dumps({"version": STUDY_VERSION, **payload}, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:20]


def _cached(cache: Path, payload: dict[str, Any], compute: Any) -> dict[str, Any]:
    path = cache / f"{_key(payload)}.json"
    if path.exists():
        loaded: dict[str, Any] = json.loads(path.read_text())
        return loaded
    record: dict[str, Any] = {"inputs": payload, **compute()}
    cache.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(record, indent=1))
    return record


def ga_record(run: GARun, cache: Path) -> dict[str, Any]:
    """One GA run (cached): its final point and its best feasible v_nd per generation."""
    from gaitfsr.fsr import evolutionary as evo
    from gaitfsr.fsr.ocp.problem import THESIS_LITERAL
    from gaitfsr.model.anthropometry import winter
    from gaitfsr.model.perturbation import NO_PERTURBATION

    settings = evo.GASettings(
        population=run.population,
        max_generations=run.generations,
        stall_generations=10**6,  # the whole budget: the curve is the result
        seed=run.seed,
        search=evo.Search.parse(run.search),
        adaptive=evo.AdaptivePenalty(maximum=run.max_factor),
    )
    payload = {"x_nd": run.x_nd, "limit": run.limit, "settings": settings.to_dict()}

    def compute() -> dict[str, Any]:
        body = winter()
        limits = evo.swing_limits_from_formulation(body, THESIS_LITERAL)
        cpu = time.process_time()
        point = evo.solve_boundary_point(
            body, NO_PERTURBATION, run.x_nd, run.limit, settings, True, limits
        )
        cpu = time.process_time() - cpu
        print(f"GA {run}: {point.status.value} {point.v_nd} ({cpu:.0f} CPU s)", flush=True)
        return {
            "status": point.status.value,
            "v_nd": point.v_nd,
            "message": point.message,
            "cpu_s": cpu,
            "evaluations": [h.evaluations for h in point.history],
            "best_feasible_v_nd": [h.best_feasible_v_nd for h in point.history],
            "penalty_factor": [h.penalty_factor for h in point.history],
        }

    return _cached(cache, payload, compute)


def collocation_records(cache: Path) -> dict[str, Any]:
    """Collocation at :data:`POSITIONS`, both limits, on the GA's physics (cached)."""
    from gaitfsr.fsr.points.policy import DEFAULT_N_INTERVALS
    from gaitfsr.fsr.region import compute_fsr
    from gaitfsr.model.anthropometry import winter
    from gaitfsr.model.perturbation import NO_PERTURBATION

    form = _formulation()
    payload = {
        "collocation": form.to_dict(),
        "positions": list(POSITIONS),
        "n_intervals": DEFAULT_N_INTERVALS,
    }

    def compute() -> dict[str, Any]:
        cpu = time.process_time()
        result = compute_fsr(winter(), NO_PERTURBATION, POSITIONS, formulation=form)
        cpu = time.process_time() - cpu
        points = [
            {
                "x_nd": p.x_nd,
                "limit": p.limit.value,
                "status": p.status.value,
                "v_nd": p.v_nd,
                "iterations": p.iterations,
                "message": p.message,
            }
            for p in result.points
        ]
        print(f"collocation: {len(points)} points ({cpu:.0f} CPU s)", flush=True)
        return {"points": points, "cpu_s": cpu}

    return _cached(cache, payload, compute)


def thesis_values() -> dict[str, dict[str, dict[float, float]]]:
    """Table 2 at f = A = 0, both fits: {kind: {limit: {x_nd: v_nd}}}."""
    from gaitfsr.fsr.published.tables import table2
    from gaitfsr.model.perturbation import PerturbationKind

    out: dict[str, dict[str, dict[float, float]]] = {}
    for kind in (PerturbationKind.VERTICAL, PerturbationKind.ROTATION):
        model = table2()[kind]
        out[kind.value] = {
            lim: {x: float(model.polynomial(lim, 0.0, 0.0).value(x)) for x in POSITIONS}
            for lim in ("lower", "upper")
        }
    return out


def _fmt(v: float | None) -> str:
    return "no feasible swing" if v is None else f"{v:.3f}"


def table(
    runs: list[tuple[GARun, dict[str, Any]]],
    colloc: dict[tuple[float, str], float | None],
    thesis: dict[str, dict[str, dict[float, float]]],
) -> str:
    """One row per run: its first feasible swing, its best one within the budget and
    when it was found, beside collocation and the thesis."""
    lines = [
        "| x_nd | limit | search | seed | budget (swings) | first feasible: swings, v_nd "
        "| best feasible v_nd | found by (swings) | collocation v_nd "
        "| thesis v_nd (T2 vert. / rot.) |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for run, rec in runs:
        evals, best = rec["evaluations"], rec["best_feasible_v_nd"]
        first = next((k for k, v in enumerate(best) if v is not None), None)
        if first is None:
            first_cell, found = "none", ""
        else:
            first_cell = f"{evals[first]:,}, {best[first]:.3f}"
            found = f"{evals[next(k for k, v in enumerate(best) if v == best[-1])]:,}"
        th = f"{thesis['vertical'][run.limit][run.x_nd]:.3f} / "
        th += f"{thesis['rotation'][run.limit][run.x_nd]:.3f}"
        col = colloc.get((run.x_nd, run.limit))
        lines.append(
            f"| {run.x_nd:g} | {run.limit} | {run_label(run).rsplit(', seed', 1)[0]} "
            f"| {run.seed} | {evals[-1]:,} | {first_cell} | {_fmt(best[-1])} | {found} "
            f"| {'not solved' if col is None else f'{col:.3f}'} | {th} |"
        )
    return "\n".join(lines)


def figure(
    runs: list[tuple[GARun, dict[str, Any]]],
    colloc: dict[tuple[float, str], float | None],
    thesis: dict[str, dict[str, dict[float, float]]],
    path: Path,
) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 5.0), sharex=True)
    colors = {1: "tab:blue", 2: "tab:orange", 3: "tab:green"}
    for ax, limit in zip(axes, ("lower", "upper"), strict=True):
        for run, rec in runs:
            if run.x_nd != -1.5 or run.limit != limit:
                continue
            pairs = [
                (n, v)
                for n, v in zip(rec["evaluations"], rec["best_feasible_v_nd"], strict=True)
                if v is not None
            ]
            label = run_label(run)
            if not pairs:
                ax.plot([], [], " ", label=f"{label}: no feasible swing")
                continue
            xs, ys = [n for n, _ in pairs], [v for _, v in pairs]
            xs.append(rec["evaluations"][-1])  # the curve runs to the end of the budget
            ys.append(ys[-1])
            fixed = run.search == "ga-fixed"
            capped = run.max_factor <= 1.0
            ax.step(
                xs,
                ys,
                where="post",
                color="0.35" if fixed else ("tab:purple" if capped else colors[run.seed]),
                ls=":" if fixed else ("--" if capped else "-"),
                lw=1.8,
                label=label,
            )
            ax.plot(xs[0], ys[0], marker="o", ms=4, color="0.2")
        v_col = colloc.get((-1.5, limit))
        if v_col is not None:
            ax.axhline(v_col, color="k", lw=1.4, label=f"collocation optimum ({v_col:.3f})")
        for kind, ls in (("vertical", "--"), ("rotation", "-.")):
            v = thesis[kind][limit][-1.5]
            ax.axhline(v, color="tab:red", ls=ls, lw=1.2, label=f"thesis T2, {kind} fit ({v:.3f})")
        ax.set_title(f"x_nd = -1.5, {limit} limit")
        ax.set_xlabel("simulated swings (evaluations)")
        ax.set_ylabel("best feasible v_nd(0)")
        ax.set_xscale("log")
        ax.set_xlim(1000, 1.15 * max(rec["evaluations"][-1] for _, rec in runs))
        ax.grid(alpha=0.3)
        ax.plot([], [], "o", ms=4, color="0.2", label="first feasible swing of a run")
        ax.legend(fontsize=7.5, loc="lower left" if limit == "lower" else "center right")
    fig.suptitle(
        "GA (population 128) and collocation on the same physics (thesis-literal formulation, "
        "body-model stance heel, soft toe reaction, unperturbed)",
        fontsize=10,
    )
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=130)
    plt.close(fig)


def run_label(run: GARun) -> str:
    if run.search == "ga-fixed":
        return f"fixed weights, seed {run.seed}"
    cap = ", factor <= 1" if run.max_factor <= 1.0 else ""
    return f"adaptive penalty{cap}, seed {run.seed}"


def write_into_docs(text: str, path: Path) -> None:
    doc = path.read_text()
    head, rest = doc.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    path.write_text(f"{head}{BEGIN}\n{text}\n{END}{tail}")


def main(argv: list[str]) -> int:
    quick = "--quick" in argv
    cache = HERE / "out" / ("ga_vs_collocation_quick" if quick else "ga_vs_collocation")
    runs_spec = QUICK_RUNS if quick else FULL_RUNS
    colloc_rec = collocation_records(cache) if not quick else {"points": []}
    colloc: dict[tuple[float, str], float | None] = {
        (float(p["x_nd"]), str(p["limit"])): p["v_nd"] if p["status"] == "solved" else None
        for p in colloc_rec["points"]
    }
    runs = [(r, ga_record(r, cache)) for r in runs_spec]
    thesis = thesis_values()
    text = table(runs, colloc, thesis)
    print(text)
    cpu = sum(float(rec["cpu_s"]) for _, rec in runs) + float(colloc_rec.get("cpu_s", 0.0))
    print(f"CPU time of the study (first computation): {cpu / 60:.1f} min")
    if quick:
        figure(runs, colloc, thesis, cache / "ga-convergence.png")
        return 0
    figure(runs, colloc, thesis, FIGURE)
    summary = {
        "version": STUDY_VERSION,
        "collocation": colloc_rec,
        "thesis_table2": thesis,
        "ga": [{"run": asdict(r), **rec} for r, rec in runs],
    }
    DATA.write_text(json.dumps(summary, indent=1, default=lambda o: None))
    if "--write" in argv:
        write_into_docs(text, DOC)
    return 0 if all(math.isfinite(float(rec["cpu_s"])) for _, rec in runs) else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
