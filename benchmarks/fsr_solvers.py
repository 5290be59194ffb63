"""IPOPT and FATROP side by side on the same regions, in the same run (``bench_fsr``).

Each region (``compute_fsr`` defaults, 2 x 10 points, one process) is solved by IPOPT,
then by FATROP (``SolverOptions(nlp_solver="fatrop")``; a start FATROP does not solve is
solved by IPOPT from the same start), first unperturbed, then under rotation at 3 Hz
+/-10 deg. For each: the median time per warm-started point (every point but each
limit's first), the region's wall and CPU time, the solvers' iterations (FATROP's
include its restoration iterations and the IPOPT solves it fell back to), the points
FATROP solved itself, the largest |v_nd| difference between the two, the points whose
status differs, and, where the answers differ by more than 0.005, each solver started
from the other's solution (the largest distance it then ends from that solution).

``python -m benchmarks.fsr_solvers`` runs it alone.
"""

from __future__ import annotations

import math
import time
from collections.abc import Iterable
from typing import Any

import numpy as np

from benchmarks.common import Result

#: Answers within this of each other are the same (the mesh tolerance, docs/fsr.md).
SAME_V_ND = 0.005


def _region(body: Any, perturbation: Any, nlp_solver: str) -> tuple[Any, float, float]:
    from gaitfsr.fsr.ocp.collocation import SolverOptions
    from gaitfsr.fsr.points.policy import DEFAULT_POSITIONS_ND
    from gaitfsr.fsr.region import compute_fsr

    t0, c0 = time.perf_counter(), time.process_time()
    result = compute_fsr(
        body, perturbation, DEFAULT_POSITIONS_ND, solver=SolverOptions(nlp_solver=nlp_solver)
    )
    return result, time.perf_counter() - t0, time.process_time() - c0


def _warm_points(result: Any) -> list[Any]:
    """Every solved point but the first of each limit (the chain's cold anchor)."""
    seen: set[Any] = set()
    out = []
    for point in result.points:  # in each limit's sweep order
        if point.limit in seen and point.v_nd is not None:
            out.append(point)
        seen.add(point.limit)
    return out


def _median(values: Iterable[float]) -> float:
    items = list(values)
    return float(np.median(items)) if items else math.inf


def _cross_starts(body: Any, perturbation: Any, pairs: list[tuple[Any, Any]]) -> float:
    """Largest distance of a solver's answer, started from the other's solution, from
    that solution (where the two answers differ by more than SAME_V_ND)."""
    from gaitfsr.fsr.ocp.collocation import SolverOptions
    from gaitfsr.fsr.ocp.problem import FSRFormulation, FSRProblem
    from gaitfsr.fsr.points.body_model import body_model
    from gaitfsr.fsr.points.policy import solve_boundary_point

    form = FSRFormulation()
    dyn, act = body_model(body, perturbation, form)
    worst = 0.0
    for ipopt, fatrop in pairs:
        problem = FSRProblem(body, perturbation, ipopt.limit, dyn, act, form)
        for start, other in ((fatrop, "ipopt"), (ipopt, "fatrop")):
            point = solve_boundary_point(
                problem, start.x_nd, start=start.trajectory, options=SolverOptions(nlp_solver=other)
            )
            gap = math.inf if point.v_nd is None else abs(point.v_nd - start.v_nd)
            worst = max(worst, gap)
            print(
                f"  cross start {start.limit.value} x_nd={start.x_nd:g}: {other} from the "
                f"other's {start.v_nd:.4f} ends at {point.v_nd} ({point.message})"
            )
    return worst


def compare(body: Any, unperturbed_ipopt: tuple[Any, float, float] | None = None) -> list[Result]:
    """The side-by-side results; ``unperturbed_ipopt`` reuses a region already solved
    (with its wall and CPU times) by IPOPT in this run."""
    from gaitfsr.model.perturbation import NO_PERTURBATION, Axis, Perturbation, Sinusoid

    rotation = Perturbation((Sinusoid(Axis.PITCH, math.radians(10.0), 3.0),))
    results: list[Result] = []
    for label, perturbation in (("unperturbed", NO_PERTURBATION), ("rot 3Hz 10deg", rotation)):
        ipopt = unperturbed_ipopt if perturbation is NO_PERTURBATION else None
        ipopt = ipopt or _region(body, perturbation, "ipopt")
        fatrop = _region(body, perturbation, "fatrop")
        runs = {"IPOPT": ipopt, "FATROP": fatrop}
        stats: dict[str, dict[str, float]] = {}
        for name, (result, wall, cpu) in runs.items():
            warm = _warm_points(result)
            iterations = sum(p.iterations for p in result.points)
            stats[name] = {
                "warm_s": _median(p.solve_time_s for p in warm),
                "warm_cpu_s": _median(p.cpu_time_s for p in warm),
                "region_s": wall,
                "region_cpu_s": cpu,
                "iterations": float(iterations),
                "ms_per_iteration": 1e3 * sum(p.cpu_time_s for p in result.points) / iterations,
            }
        by_key = {(p.limit, p.x_nd): p for p in ipopt[0].points}
        differ, pairs, gap = 0, [], 0.0
        fatrop_solved = ipopt_fallbacks = 0
        for point in fatrop[0].points:
            twin = by_key[(point.limit, point.x_nd)]
            differ += point.status is not twin.status
            if point.v_nd is not None:
                fatrop_solved += "solved by IPOPT" not in point.message
                ipopt_fallbacks += "solved by IPOPT" in point.message
            if point.v_nd is not None and twin.v_nd is not None:
                gap = max(gap, abs(point.v_nd - twin.v_nd))
                if abs(point.v_nd - twin.v_nd) > SAME_V_ND:
                    pairs.append((twin, point))
            print(
                f"{label} {point.limit.value} x_nd={point.x_nd:5.2f}: IPOPT {twin.v_nd} "
                f"({twin.iterations} it, {twin.solve_time_s:.2f} s) | FATROP {point.v_nd} "
                f"({point.iterations} it, {point.solve_time_s:.2f} s) {point.message}"
            )
        cross = _cross_starts(body, perturbation, pairs) if pairs else 0.0
        ip, fa = stats["IPOPT"], stats["FATROP"]
        for key, what, unit, target in (
            ("warm_s", "median time per warm point", "s", 0.25),
            ("warm_cpu_s", "median CPU time per warm point", "s", 0.25),
            ("region_s", "region, 2 x 10 points", "s", 8.0),
            ("region_cpu_s", "region, CPU time", "s", 8.0),
            ("iterations", "iterations in the region", "", math.inf),
            ("ms_per_iteration", "CPU time per iteration", "ms", math.inf),
        ):
            results.append(Result(f"fsr [{label}] IPOPT: {what}", ip[key], unit, target, False))
            results.append(
                Result(
                    f"fsr [{label}] FATROP: {what}",
                    fa[key],
                    unit,
                    target,
                    False,
                    reference=ip[key],
                    reference_name="IPOPT",
                )
            )
        solved = float(fatrop[0].n_solved)
        results += [
            Result(f"fsr [{label}] FATROP: max |dv_nd| from IPOPT", gap, "v_nd", SAME_V_ND, False),
            Result(f"fsr [{label}] FATROP: points whose status differs", differ, "", 0.0, False),
            Result(
                f"fsr [{label}] FATROP: points it solved itself",
                float(fatrop_solved),
                f"of {solved:g} (+{ipopt_fallbacks} by IPOPT)",
                solved,
                True,
            ),
            Result(
                f"fsr [{label}] FATROP: cross starts (where > {SAME_V_ND}), max distance",
                cross,
                "v_nd",
                SAME_V_ND,
                False,
            ),
        ]
    return results


if __name__ == "__main__":
    import os

    os.environ.setdefault("OMP_NUM_THREADS", "1")
    from benchmarks.common import print_results
    from gaitfsr.model.anthropometry import winter

    print_results(compare(winter()))
