"""Sweeps and the two FSR solvers side by side, measured in the same run.

1. Sweep machinery: throughput of cached tasks through the local process pool, with a
   cheap stand-in task (``probe_task``), against calling it in a plain loop.
2. The thesis sweep (``--conditions thesis``: 13 conditions, the three beyond g also with
   the soft penalty, 2 limits x 10 positions) wall time on this machine, into a fresh
   cache. It is long, so it runs only with ``GAITFSR_BENCH_SWEEP=full``; the default
   (``quick``) sweeps three conditions at four positions and reports that.
3. GA vs collocation on the same boundary points (unperturbed, x_nd = -1.5, both limits):
   the wall time each takes to reach the GA's final v_nd (the GA: the first generation
   whose best feasible swing is that extreme; collocation: its solve time, if its v_nd is
   at least as extreme, else infinite), and the v_nd each reaches within its budget.
   Target: collocation >= 100x faster to that v_nd, and at least as extreme.
"""

from __future__ import annotations

import math
import os
import tempfile
import time
from pathlib import Path

from benchmarks.common import Result
from gaitfsr.fsr.points.status import PointStatus
from gaitfsr.fsr.sweep.cache import PointCache, Task
from gaitfsr.fsr.sweep.conditions import thesis_conditions
from gaitfsr.fsr.sweep.engine import SweepSettings, run_sweep, write_outputs
from gaitfsr.fsr.sweep.executors import ProcessPoolTaskExecutor, probe_task, run_tasks

N_PROBE = 400
PROBE_SLEEP_S = 0.005
GA_POINTS = ((-1.5, "lower"), (-1.5, "upper"))


def _machinery() -> list[Result]:
    tasks = [Task({"x": i * 1e-3, "sleep_s": PROBE_SLEEP_S}) for i in range(N_PROBE)]
    start = time.perf_counter()
    for t in tasks:
        probe_task(t.spec)
    serial_s = time.perf_counter() - start
    with tempfile.TemporaryDirectory() as tmp, ProcessPoolTaskExecutor() as pool:
        summary = run_tasks(tasks, probe_task, PointCache(tmp), pool, progress=False)
        again = run_tasks(tasks, probe_task, PointCache(tmp), pool, progress=False)
    return [
        Result(
            "sweep machinery: cached tasks/s, local pool",
            N_PROBE / summary.wall_time_s,
            "tasks/s",
            target=50.0,
            higher_is_better=True,
            reference=N_PROBE / serial_s,
            reference_name="plain loop",
        ),
        Result(
            "sweep resume: all cached, s",
            again.wall_time_s,
            "s",
            target=5.0,
            higher_is_better=False,
        ),
    ]


def _thesis_sweep() -> list[Result]:
    full = os.environ.get("GAITFSR_BENCH_SWEEP", "quick") == "full"
    conditions = thesis_conditions()
    settings = SweepSettings()
    if not full:
        keep = {"none-strict", "vertical-1Hz-10cm-strict", "rotation-3Hz-5deg-strict"}
        conditions = tuple(c for c in conditions if c.name in keep)
        settings = SweepSettings(positions_nd=(-2.0, -1.5, -1.0, -0.5))
    root = Path(os.environ.get("GAITFSR_BENCH_SWEEP_DIR") or tempfile.mkdtemp(prefix="sweep-"))
    with ProcessPoolTaskExecutor() as pool:
        result = run_sweep(conditions, settings, PointCache(root / "cache"), pool, progress=False)
    write_outputs(result, root)
    solved = sum(r.status is PointStatus.SOLVED for r in result.rows)
    label = "thesis sweep (13 conditions + 3 soft)" if full else "quick sweep (3 conditions)"
    return [
        Result(
            f"{label}: wall time, {len(result.rows)} points ({solved} solved)",
            result.summary.wall_time_s,
            "s",
            target=600.0 if full else 120.0,
            higher_is_better=False,
        )
    ]


def ga_vs_collocation() -> list[dict[str, object]]:
    """Both solvers on :data:`GA_POINTS`; one dict per point (used by the report too)."""
    from gaitfsr.fsr.evolutionary import GASettings, solve_boundary_point
    from gaitfsr.fsr.ocp.problem import Limit
    from gaitfsr.fsr.sweep.engine import point_spec, solve_point
    from gaitfsr.model.anthropometry import winter
    from gaitfsr.model.perturbation import NO_PERTURBATION

    none = next(c for c in thesis_conditions() if c.name == "none-strict")
    body = winter()
    rows = []
    for x_nd, limit in GA_POINTS:
        ga = solve_boundary_point(body, NO_PERTURBATION, x_nd, limit, GASettings())
        spec = point_spec(none, Limit.parse(limit), x_nd, SweepSettings())
        start = time.perf_counter()
        col = solve_point(spec)
        col_s = time.perf_counter() - start
        v_col = col.result.get("v_nd") if col.status is PointStatus.SOLVED else None
        v_ga = ga.v_nd
        sign = 1.0 if limit == "lower" else -1.0
        ga_time = math.inf
        if v_ga is not None:
            ga_time = next(
                h.elapsed_s
                for h in ga.history
                if h.best_feasible_v_nd is not None
                and sign * h.best_feasible_v_nd <= sign * v_ga + 1e-12
            )
        col_time = (
            col_s
            if v_col is not None and (v_ga is None or sign * float(v_col) <= sign * v_ga + 1e-9)
            else math.inf
        )
        rows.append(
            {
                "x_nd": x_nd,
                "limit": limit,
                "v_nd_ga": v_ga,
                "v_nd_collocation": v_col,
                "ga_time_to_final_s": ga_time,
                "ga_budget_s": ga.solve_time_s,
                "ga_evaluations": ga.evaluations,
                "collocation_time_s": col_time,
                "collocation_status": col.status.value,
                "ga_status": ga.status.value,
                "ga_message": ga.message,
            }
        )
    return rows


def _ga_results() -> list[Result]:
    out = []
    for row in ga_vs_collocation():
        name = f"GA vs collocation, x_nd={row['x_nd']}, {row['limit']}"
        ga_t = float(row["ga_time_to_final_s"])  # type: ignore[arg-type]
        col_t = float(row["collocation_time_s"])  # type: ignore[arg-type]
        budget_s = float(row["ga_budget_s"])  # type: ignore[arg-type]
        label = f"{name}: collocation speed-up to the GA's v_nd"
        if math.isfinite(col_t) and math.isfinite(ga_t):
            speedup = ga_t / col_t
        elif math.isfinite(col_t) and row["v_nd_ga"] is None:
            # the GA found no feasible swing in its whole budget: it would take longer
            # than that, so budget / collocation time is a lower bound on the speed-up
            speedup = budget_s / col_t
            label += f" (lower bound: the GA found no feasible swing in {budget_s:.0f} s)"
        else:
            speedup = 0.0  # collocation did not reach the GA's v_nd
        out.append(Result(label, speedup, "x", target=100.0, higher_is_better=True))
        v_ga, v_col = row["v_nd_ga"], row["v_nd_collocation"]
        if v_ga is not None and v_col is not None:
            sign = 1.0 if row["limit"] == "lower" else -1.0
            out.append(
                Result(
                    f"{name}: collocation more extreme by (v_nd)",
                    sign * (float(v_ga) - float(v_col)),  # type: ignore[arg-type]
                    "v_nd",
                    target=0.0,
                    higher_is_better=True,
                )
            )
    return out


def run() -> list[Result]:
    return [*_machinery(), *_thesis_sweep(), *_ga_results()]
