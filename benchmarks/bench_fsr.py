"""FSR by direct collocation: speed, mesh convergence and agreement with the thesis.

``run()`` computes the whole unperturbed FSR (2 limits x 10 positions, warm-started sweep,
one core) and reports: the median solve time per boundary point, the wall time of the
region, the change of v_nd when the mesh is doubled, and the largest distance from the
thesis's Table 2 (f = A = 0) limits over x_nd in [-2, -1]. Beside the times: the region's
IPOPT iterations (the same on any machine) and the CPU time per iteration (the machine's
speed; it varied by 20 % between runs of identical work here). Their targets split the
issue's 45 s: 2,250 iterations at 20 ms each. It also writes the region
(``benchmarks/out/fsr_unperturbed.json``) and the Fig. 7-like figure next to it. Then
IPOPT and FATROP side by side (``benchmarks/fsr_solvers.py``).
"""

from __future__ import annotations

import os
import time
from pathlib import Path

import numpy as np

from benchmarks.common import Result
from benchmarks.fsr_solvers import compare

OUT = Path(__file__).resolve().parent / "out"


def _thesis(limit: str, x: np.ndarray) -> np.ndarray:
    from gaitfsr.fsr.published.tables import table2
    from gaitfsr.model.perturbation import PerturbationKind

    poly = table2()[PerturbationKind.VERTICAL].polynomial(limit, 0.0, 0.0)
    return np.asarray(poly.value(x), dtype=float)


GOAL_POSITIONS_ND = (-2.0, -1.5, -1.0)


def _goal_distances(result: object) -> dict[object, float]:
    """Largest distance of each limit from its published band at GOAL_POSITIONS_ND."""
    from gaitfsr.fsr.ocp.problem import Limit
    from gaitfsr.fsr.published.tables import published_limits

    yang = {
        round(p.x_nd, 2): p.v_nd
        for p in published_limits()
        if p.source.startswith("Yang") and p.limit == "lower"
    }
    out: dict[object, float] = {}
    for limit in Limit:
        x, v = result.solved(limit)  # type: ignore[attr-defined]
        worst = 0.0
        for x0 in GOAL_POSITIONS_ND:
            near = np.isclose(x, x0)
            if not near.any():
                worst = float("inf")
                continue
            value = float(v[near][0])
            thesis = float(_thesis(limit.value, np.array([x0]))[0])
            lo, hi = thesis, thesis
            if limit is Limit.LOWER:
                lo, hi = min(thesis, yang[round(x0, 2)]), max(thesis, yang[round(x0, 2)])
            worst = max(worst, lo - value, value - hi, 0.0)
        out[limit] = worst
    return out


def run() -> list[Result]:
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    from gaitfsr.fsr.ocp.problem import THESIS_LITERAL, FSRFormulation, FSRProblem, Limit
    from gaitfsr.fsr.points.body_model import body_model
    from gaitfsr.fsr.points.policy import (
        DEFAULT_N_INTERVALS,
        DEFAULT_POSITIONS_ND,
        solve_boundary_point,
    )
    from gaitfsr.fsr.points.status import PointStatus
    from gaitfsr.fsr.region import compute_fsr
    from gaitfsr.model.anthropometry import winter
    from gaitfsr.model.perturbation import NO_PERTURBATION
    from gaitfsr.report.fsr_figure import fsr_figure

    body = winter()
    OUT.mkdir(exist_ok=True)
    # the literal reading first: the reference the default's cost is measured against
    literal = compute_fsr(body, NO_PERTURBATION, DEFAULT_POSITIONS_ND, formulation=THESIS_LITERAL)
    literal.write_json(OUT / "fsr_unperturbed_literal.json")
    literal_cpus = [p.cpu_time_s for p in literal.points if p.status is PointStatus.SOLVED]
    literal_median_cpu_s = float(np.median(literal_cpus)) if literal_cpus else float("inf")
    t0, c0 = time.perf_counter(), time.process_time()
    result = compute_fsr(body, NO_PERTURBATION, DEFAULT_POSITIONS_ND)
    region_s, region_cpu_s = time.perf_counter() - t0, time.process_time() - c0
    result.write_json(OUT / "fsr_unperturbed.json")
    fsr_figure(result, path=OUT / "fsr_unperturbed.png")
    times = [p.solve_time_s for p in result.points if p.status is PointStatus.SOLVED]
    median_s = float(np.median(times)) if times else float("inf")
    cpus = [p.cpu_time_s for p in result.points if p.status is PointStatus.SOLVED]
    median_cpu_s = float(np.median(cpus)) if cpus else float("inf")
    # iterations do not depend on the machine's speed, the time per iteration does: the
    # two say whether a slower run did more work or ran on a slower (or busier) machine
    iterations = sum(p.iterations for p in result.points)
    solve_cpu_s = sum(p.cpu_time_s for p in result.points)
    ms_per_iteration = 1e3 * solve_cpu_s / iterations if iterations else float("inf")

    # issue 14's goals at x_nd = -2, -1.5, -1: the lower limit within 0.05 of the range
    # the thesis and Yang et al. 2008 span, the upper within 0.07 of the thesis's
    dev = _goal_distances(result)

    # mesh refinement at x_nd = -1.25: N and 2N, the finer warm-started from the coarser
    form = FSRFormulation()
    dyn, act = body_model(body, NO_PERTURBATION, form)
    mesh_change = 0.0
    for limit in Limit:
        problem = FSRProblem(body, NO_PERTURBATION, limit, dyn, act, form)
        coarse = solve_boundary_point(problem, -1.25, n_intervals=DEFAULT_N_INTERVALS)
        fine = solve_boundary_point(
            problem, -1.25, n_intervals=2 * DEFAULT_N_INTERVALS, start=coarse.trajectory
        )
        if coarse.v_nd is None or fine.v_nd is None:
            mesh_change = float("inf")
        else:
            mesh_change = max(mesh_change, abs(fine.v_nd - coarse.v_nd))
    return [
        Result("fsr: median solve time per point (warm sweep)", median_s, "s", 2.0, False),
        Result("fsr: median CPU time per point (warm sweep)", median_cpu_s, "s", 2.0, False),
        Result("fsr: unperturbed region, 2 x 10 points", region_s, "s", 45.0, False),
        Result("fsr: unperturbed region, CPU time", region_cpu_s, "s", 45.0, False),
        Result("fsr: IPOPT iterations in the region", float(iterations), "", 2250.0, False),
        Result("fsr: CPU time per IPOPT iteration", ms_per_iteration, "ms", 20.0, False),
        Result(
            f"fsr: |dv_nd| N={DEFAULT_N_INTERVALS} -> 2N at x=-1.25", mesh_change, "", 0.005, False
        ),
        Result(
            "fsr: median CPU time per point, default vs thesis-literal",
            median_cpu_s,
            "s",
            1.2 * literal_median_cpu_s,
            False,
            reference=literal_median_cpu_s,
            reference_name="thesis-literal",
        ),
        Result(
            "fsr: lower limit, distance from thesis..Yang at x=-2,-1.5,-1",
            dev[Limit.LOWER],
            "v_nd",
            0.05,
            False,
        ),
        Result(
            "fsr: upper limit, distance from thesis at x=-2,-1.5,-1",
            dev[Limit.UPPER],
            "v_nd",
            0.07,
            False,
        ),
        Result(
            "fsr: points solved",
            float(result.n_solved),
            "of 20",
            20.0,
            True,
        ),
        # IPOPT and FATROP side by side, the default region above reused as IPOPT's
        *compare(body, (result, region_s, region_cpu_s)),
    ]


if __name__ == "__main__":
    from benchmarks.common import print_results

    print_results(run())
