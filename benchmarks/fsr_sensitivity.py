"""Sensitivity of the FSR limits to each formulation choice (docs/fsr.md's table).

Usage: ``python -m benchmarks.fsr_sensitivity [--write]``. For each choice of
:class:`gaitfsr.fsr.problem.FSRFormulation` (and the body's strength), varied over its
plausible range one at a time, solves both limits at x_nd = -1.5 and -1.0 (unperturbed)
and prints a Markdown table; ``--write`` replaces the table in ``docs/fsr.md`` between
its ``sensitivity`` markers. Takes minutes: not part of ``make bench``.
"""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path

from gaitfsr.fsr.collocation import SolverOptions
from gaitfsr.fsr.problem import FSRFormulation, FSRProblem, Limit, TerminalRest
from gaitfsr.fsr.region import DEFAULT_N_INTERVALS, PointStatus, body_model, solve_boundary_point
from gaitfsr.fsr.tables import table2
from gaitfsr.model.anthropometry import winter
from gaitfsr.model.perturbation import NO_PERTURBATION, PerturbationKind

POSITIONS = (-1.5, -1.0)
BASE = FSRFormulation()
#: (label, formulation, strength scale)
VARIANTS: tuple[tuple[str, FSRFormulation, float], ...] = (
    ("baseline (defaults)", BASE, 1.0),
    ("terminal rest: all velocities", BASE.with_(terminal_rest=TerminalRest.ALL_VELOCITIES), 1.0),
    ("swing duration 0.3-0.6 s", BASE.with_(duration_bounds_s=(0.3, 0.6)), 1.0),
    ("HAT tilt <= 5 deg", BASE.with_(hat_tilt_max_rad=math.radians(5)), 1.0),
    ("toe friction cone mu = 0.5", BASE.with_(friction_coefficient=0.5), 1.0),
    ("toe-off |v_y,COM| <= 0.1 m/s", BASE.with_(initial_com_vertical_speed_max_m_s=0.1), 1.0),
    (
        "toe-off posture box +/-10 deg",
        BASE.with_(
            initial_posture=BASE.initial_posture.__class__(
                BASE.initial_posture.joint_angles_rad, math.radians(10), BASE.initial_posture.source
            )
        ),
        1.0,
    ),
    ("term 12 accelerations: weight 0", BASE.with_(acceleration_weight=0.0), 1.0),
    ("term 12 accelerations: weight 1e-4", BASE.with_(acceleration_weight=1e-4), 1.0),
    ("strength x0.7", BASE, 0.7),
    ("strength x1.5", BASE, 1.5),
)


def thesis_values() -> dict[tuple[Limit, float], float]:
    model = table2()[PerturbationKind.VERTICAL]
    out = {}
    for limit in Limit:
        poly = model.polynomial(limit.value, 0.0, 0.0)
        for x in POSITIONS:
            out[(limit, x)] = float(poly.value(x))
    return out


def run_table(n_intervals: int = DEFAULT_N_INTERVALS) -> str:
    options = SolverOptions()
    header = (
        "| choice | "
        + " | ".join(f"{lim.value} @ {x:g}" for lim in Limit for x in POSITIONS)
        + " | solve s |"
    )
    rule = "|" + "---|" * (2 + len(POSITIONS) * 2)
    ref = thesis_values()
    rows = [header, rule]
    rows.append(
        "| thesis Table 2 (f = A = 0) | "
        + " | ".join(f"{ref[(lim, x)]:.3f}" for lim in Limit for x in POSITIONS)
        + " | |"
    )
    for label, form, scale in VARIANTS:
        body = winter(strength_scale=scale)
        dyn, act = body_model(body, NO_PERTURBATION, form)
        cells = []
        t0 = time.perf_counter()
        for limit in Limit:
            problem = FSRProblem(body, NO_PERTURBATION, limit, dyn, act, form)
            from gaitfsr.fsr.collocation import HermiteSimpson

            nlp = HermiteSimpson(problem.build(), n_intervals, options)
            prev = None
            for x in POSITIONS:
                point = solve_boundary_point(problem, x, start=prev, nlp=nlp)
                if point.status is PointStatus.SOLVED and point.v_nd is not None:
                    cells.append(f"{point.v_nd:.3f}")
                    prev = point.trajectory
                else:
                    cells.append(point.status.value)
        elapsed = time.perf_counter() - t0
        safe = label.replace("|", "\\|")
        rows.append(f"| {safe} | " + " | ".join(cells) + f" | {elapsed:.0f} |")
        print(rows[-1], flush=True)
    return "\n".join(rows)


def write_into_docs(table: str, path: Path) -> None:
    text = path.read_text()
    begin, end = "<!-- sensitivity:begin -->", "<!-- sensitivity:end -->"
    head, rest = text.split(begin, 1)
    _, tail = rest.split(end, 1)
    path.write_text(f"{head}{begin}\n{table}\n{end}{tail}")


def main(argv: list[str]) -> int:
    table = run_table()
    print(table)
    if "--write" in argv:
        write_into_docs(table, Path(__file__).resolve().parents[1] / "docs" / "fsr.md")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
