"""FSR by direct collocation: speed, mesh convergence and agreement with the thesis.

``run()`` computes the whole unperturbed FSR (2 limits x 10 positions, warm-started sweep,
one core) and reports: the median solve time per boundary point, the wall time of the
region, the change of v_nd when the mesh is doubled, and the largest distance from the
thesis's Table 2 (f = A = 0) limits over x_nd in [-2, -1]. Beside the times: the region's
IPOPT iterations (the same on any machine) and the CPU time per iteration (the machine's
speed; it varied by 20 % between runs of identical work here). Their targets split the
issue's 45 s: 2,250 iterations at 20 ms each. It also writes the region
(``benchmarks/out/fsr_unperturbed.json``) and the Fig. 7-like figure next to it.
"""

from __future__ import annotations

import os
import time
from pathlib import Path

import numpy as np

from benchmarks.common import Result

OUT = Path(__file__).resolve().parent / "out"


def _thesis(limit: str, x: np.ndarray) -> np.ndarray:
    from gaitfsr.fsr.tables import table2
    from gaitfsr.model.perturbation import PerturbationKind

    poly = table2()[PerturbationKind.VERTICAL].polynomial(limit, 0.0, 0.0)
    return np.asarray(poly.value(x), dtype=float)


def run() -> list[Result]:
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    from gaitfsr.fsr.problem import FSRFormulation, FSRProblem, Limit
    from gaitfsr.fsr.region import (
        DEFAULT_N_INTERVALS,
        DEFAULT_POSITIONS_ND,
        PointStatus,
        body_model,
        compute_fsr,
        solve_boundary_point,
    )
    from gaitfsr.model.anthropometry import winter
    from gaitfsr.model.perturbation import NO_PERTURBATION
    from gaitfsr.report.fsr_figure import fsr_figure

    body = winter()
    t0, c0 = time.perf_counter(), time.process_time()
    result = compute_fsr(body, NO_PERTURBATION, DEFAULT_POSITIONS_ND)
    region_s, region_cpu_s = time.perf_counter() - t0, time.process_time() - c0
    OUT.mkdir(exist_ok=True)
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

    # thesis comparison over x_nd in [-2, -1] (solved points there)
    dev: dict[Limit, float] = {}
    for limit in Limit:
        x, v = result.solved(limit)
        inside = (x >= -2.0 - 1e-9) & (x <= -1.0 + 1e-9)
        ref = _thesis(limit.value, x[inside])
        dev[limit] = float(np.max(np.abs(v[inside] - ref))) if inside.any() else float("inf")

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
        Result("fsr: max |lower - thesis| on [-2, -1]", dev[Limit.LOWER], "v_nd", 0.05, False),
        Result("fsr: max |upper - thesis| on [-2, -1]", dev[Limit.UPPER], "v_nd", 0.07, False),
        Result(
            "fsr: points solved",
            float(result.n_solved),
            "of 20",
            20.0,
            True,
        ),
    ]


if __name__ == "__main__":
    from benchmarks.common import print_results

    print_results(run())
