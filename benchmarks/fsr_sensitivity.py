"""Which formulation choice does what: docs/fsr.md's sensitivity tables (issue 14).

Usage: ``python -m benchmarks.fsr_sensitivity [--write]``. Unperturbed, the thesis's body
(1.8 m, 80 kg, young male). Three parts, every point a boundary point of both limits:

1. **together**: the grounded default, ``thesis-literal``, and the default with one
   grounded choice at a time set back to its literal reading, at x_nd = -2, -1.5, -1
   (a warm-started chain, as ``compute_fsr`` solves a region);
2. **factorial**: a two-level fractional factorial 2^(5-1) (resolution V: main effects
   and two-factor interactions are not aliased with each other) over the five choices
   that separate the two presets, at x_nd = -1.5, with each choice's main effect and the
   largest interactions;
3. **sweeps**: each choice moved beyond its grounded range, at x_nd = -1.5, each point
   from two starts (the heuristic guesses, and the grounded default's own solution), the
   more extreme kept.

Results are cached in ``benchmarks/out/sensitivity.json`` (keyed by the formulation), so
a rerun only solves what changed; ``--write`` replaces the tables in ``docs/fsr.md``
between their markers. Takes tens of minutes cold: not part of ``make bench``.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from gaitfsr.fsr.ocp.collocation import CollocationSolution, HermiteSimpson, SolverOptions
from gaitfsr.fsr.ocp.problem import THESIS_LITERAL, FSRFormulation, FSRProblem, Limit
from gaitfsr.fsr.points.body_model import body_model
from gaitfsr.fsr.points.policy import DEFAULT_N_INTERVALS, solve_boundary_point
from gaitfsr.fsr.points.status import PointStatus
from gaitfsr.fsr.published.tables import table2
from gaitfsr.jsonio import atomic_write_text, to_json
from gaitfsr.model.anthropometry import winter
from gaitfsr.model.perturbation import NO_PERTURBATION, PerturbationKind
from gaitfsr.model.toe_off import ToeOffState

ROOT = Path(__file__).resolve().parents[1]
CACHE = ROOT / "benchmarks" / "out" / "sensitivity.json"
CHAIN_POSITIONS = (-2.0, -1.5, -1.0)
POINT = -1.5
GROUNDED = FSRFormulation()
LITERAL = THESIS_LITERAL
#: Yang, Passariello & Pai 2008 (7-link, non-slip) at x_nd = -2, -1.5, -1 (x_Yang = x_nd + 1),
#: as packaged in data/published_limits.csv (benchmarks/fsr_published.py reads the same).
YANG_LOWER = {-2.0: 0.259, -1.5: 0.150, -1.0: -0.001}


def _scaled(values: tuple[float, ...] | None, k: float) -> tuple[float, ...] | None:
    return None if values is None else tuple(v * k for v in values)


def toe_off_with(
    rates: bool = True, angles_normative: bool = True, moments: bool = True, k: float = 1.0
) -> ToeOffState:
    """The grounded toe-off state with parts set back to the literal reading; ``k`` scales
    the rate tolerances (the sweeps)."""
    base = GROUNDED.toe_off
    state = base if angles_normative else LITERAL.toe_off
    return replace(
        state,
        joint_rates_rad_s=base.joint_rates_rad_s if rates else None,
        rate_tolerance_rad_s=_scaled(base.rate_tolerance_rad_s, k) if rates else None,
        joint_moments_n_m_kg=base.joint_moments_n_m_kg if moments else None,
        moment_tolerance_n_m_kg=base.moment_tolerance_n_m_kg if moments else None,
    )


@dataclass(frozen=True)
class Factor:
    """A choice with its grounded (+1) and literal (-1) settings."""

    name: str
    apply: Callable[[dict[str, object], bool], None]


def _set_toe(part: str) -> Callable[[dict[str, object], bool], None]:
    def apply(kw: dict[str, object], grounded: bool) -> None:
        parts = kw.setdefault("_toe", {"rates": True, "angles_normative": True, "moments": True})
        assert isinstance(parts, dict)
        parts[part] = grounded

    return apply


def _set(**pairs: tuple[object, object]) -> Callable[[dict[str, object], bool], None]:
    def apply(kw: dict[str, object], grounded: bool) -> None:
        for name, (g, lit) in pairs.items():
            kw[name] = g if grounded else lit

    return apply


FACTORS: tuple[Factor, ...] = (
    Factor("toe-off rates boxed", _set_toe("rates")),
    Factor("toe-off angles: normative box", _set_toe("angles_normative")),
    Factor("toe-off moments boxed", _set_toe("moments")),
    Factor(
        "friction cone mu = 0.8",
        _set(friction_coefficient=(GROUNDED.friction_coefficient, None)),
    ),
    Factor(
        "trunk: tilt <= 10 deg, rate <= 0.5 rad/s",
        _set(
            hat_tilt_max_rad=(GROUNDED.hat_tilt_max_rad, LITERAL.hat_tilt_max_rad),
            initial_hat_rate_max_rad_s=(GROUNDED.initial_hat_rate_max_rad_s, None),
        ),
    ),
)


def formulation_of(levels: Sequence[bool]) -> FSRFormulation:
    kw: dict[str, object] = {}
    for factor, grounded in zip(FACTORS, levels, strict=True):
        factor.apply(kw, grounded)
    toe = kw.pop("_toe", {"rates": True, "angles_normative": True, "moments": True})
    assert isinstance(toe, dict)
    return GROUNDED.with_(toe_off=toe_off_with(**toe), **kw)


def fractional_design() -> list[tuple[bool, ...]]:
    """2^(5-1) with E = ABCD (resolution V), rows as grounded (+1) / literal (-1) levels."""
    rows: list[tuple[bool, ...]] = []
    for a, b, c, d in itertools.product((False, True), repeat=4):
        signs = [1 if v else -1 for v in (a, b, c, d)]
        rows.append((a, b, c, d, math.prod(signs) > 0))
    return rows


class Cache:
    def __init__(self, path: Path) -> None:
        self.path = path
        self.data: dict[str, object] = json.loads(path.read_text()) if path.is_file() else {}

    @staticmethod
    def key(form: FSRFormulation, limit: Limit, x: float, start: str) -> str:
        text = to_json({"f": form.to_dict(), "limit": limit.value, "x": x, "start": start})
        return hashlib.sha256(text.encode()).hexdigest()[:24]

    def get(self, key: str) -> float | str | None:
        value = self.data.get(key)
        return value if isinstance(value, float | str) else None

    def put(self, key: str, value: float | str) -> None:
        self.data[key] = value
        self.path.parent.mkdir(parents=True, exist_ok=True)
        atomic_write_text(self.path, to_json(self.data))


@dataclass
class Solver:
    cache: Cache
    n_intervals: int = DEFAULT_N_INTERVALS
    solve_s: float = 0.0
    seeds: dict[tuple[Limit, float], CollocationSolution] | None = None

    def chain(self, form: FSRFormulation, limit: Limit, xs: Sequence[float]) -> list[float | str]:
        """Boundary points along ``xs``, each warm-started from the previous solved one."""
        keys = [self.cache.key(form, limit, x, f"chain {tuple(xs)}") for x in xs]
        if all(self.cache.get(k) is not None for k in keys):
            return [self.cache.get(k) for k in keys]  # type: ignore[misc]
        problem, nlp = self._problem(form, limit)
        out: list[float | str] = []
        prev: CollocationSolution | None = None
        for x, key in zip(xs, keys, strict=True):
            point = solve_boundary_point(problem, x, start=prev, nlp=nlp)
            self.solve_s += point.solve_time_s
            if point.status is PointStatus.SOLVED and point.v_nd is not None:
                value: float | str = float(point.v_nd)
                prev = point.trajectory
                if form == GROUNDED and self.seeds is not None and point.trajectory is not None:
                    self.seeds[(limit, x)] = point.trajectory
            else:
                value = point.status.value
            self.cache.put(key, value)
            out.append(value)
        return out

    def two_starts(self, form: FSRFormulation, limit: Limit, x: float) -> float | str:
        """The more extreme of two starts: the guesses and the grounded solution at x."""
        key = self.cache.key(form, limit, x, "two-starts")
        cached = self.cache.get(key)
        if cached is not None:
            return cached
        problem, nlp = self._problem(form, limit)
        seed = self._seed(limit, x)
        values: list[float] = []
        for start in (None, seed):
            if start is None and values:
                continue
            point = solve_boundary_point(problem, x, start=start, nlp=nlp)
            self.solve_s += point.solve_time_s
            if point.status is PointStatus.SOLVED and point.v_nd is not None:
                values.append(float(point.v_nd))
        sign = 1.0 if limit is Limit.LOWER else -1.0
        value: float | str = min(values, key=lambda v: sign * v) if values else "no solve"
        self.cache.put(key, value)
        return value

    def _seed(self, limit: Limit, x: float) -> CollocationSolution | None:
        """The grounded default's own solution at x (solved once, kept in memory)."""
        assert self.seeds is not None
        if (limit, x) not in self.seeds:
            problem, nlp = self._problem(GROUNDED, limit)
            point = solve_boundary_point(problem, x, nlp=nlp)
            self.solve_s += point.solve_time_s
            if point.trajectory is not None:
                self.seeds[(limit, x)] = point.trajectory
        return self.seeds.get((limit, x))

    def _problem(self, form: FSRFormulation, limit: Limit) -> tuple[FSRProblem, HermiteSimpson]:
        body = winter()
        dyn, act = body_model(body, NO_PERTURBATION, form)
        problem = FSRProblem(body, NO_PERTURBATION, limit, dyn, act, form)
        return problem, HermiteSimpson(problem.build(), self.n_intervals, SolverOptions())


def thesis_values(xs: Sequence[float]) -> dict[tuple[Limit, float], float]:
    model = table2()[PerturbationKind.VERTICAL]
    return {
        (lim, x): float(model.polynomial(lim.value, 0.0, 0.0).value(x)) for lim in Limit for x in xs
    }


def _cell(v: float | str) -> str:
    return f"{v:.3f}" if isinstance(v, float) else str(v)


def together_table(solver: Solver) -> str:
    xs = CHAIN_POSITIONS
    ref = thesis_values(xs)
    head = "| formulation | " + " | ".join(f"{lim.value} @ {x:g}" for lim in Limit for x in xs)
    rows = [head + " |", "|" + "---|" * (1 + 2 * len(xs))]
    rows.append(
        "| thesis Table 2 (f = A = 0) | "
        + " | ".join(f"{ref[(lim, x)]:.3f}" for lim in Limit for x in xs)
        + " |"
    )
    yang = [f"{YANG_LOWER[x]:.3f}" for x in xs] + [""] * len(xs)
    rows.append("| Yang et al. 2008 (7-link) | " + " | ".join(yang) + " |")
    variants: list[tuple[str, FSRFormulation]] = [
        ("grounded (default)", GROUNDED),
        ("thesis-literal", LITERAL),
    ]
    for i, factor in enumerate(FACTORS):
        levels = [True] * len(FACTORS)
        levels[i] = False
        variants.append((f"grounded, but not: {factor.name}", formulation_of(levels)))
    for label, form in variants:
        cells = [v for lim in Limit for v in solver.chain(form, lim, xs)]
        rows.append(f"| {label} | " + " | ".join(_cell(v) for v in cells) + " |")
        print(rows[-1], flush=True)
    return "\n".join(rows)


def factorial_table(solver: Solver) -> str:
    design = fractional_design()
    results: dict[Limit, list[float]] = {lim: [] for lim in Limit}
    rows = ["| run | " + " | ".join(f.name for f in FACTORS) + " | lower | upper |"]
    rows.append("|" + "---|" * (3 + len(FACTORS)))
    for r, levels in enumerate(design, start=1):
        form = formulation_of(levels)
        cells = []
        for lim in Limit:
            (v,) = solver.chain(form, lim, [POINT])
            results[lim].append(v if isinstance(v, float) else math.nan)
            cells.append(_cell(v))
        marks = " | ".join("+" if g else "-" for g in levels)
        rows.append(f"| {r} | {marks} | " + " | ".join(cells) + " |")
        print(rows[-1], flush=True)
    signs = np.array([[1.0 if g else -1.0 for g in levels] for levels in design])
    effects = [
        "",
        "| effect (grounded minus literal) | lower @ -1.5 | upper @ -1.5 |",
        "|---|---|---|",
    ]
    terms: list[tuple[str, np.ndarray]] = [(f.name, signs[:, i]) for i, f in enumerate(FACTORS)]
    terms += [
        (f"{FACTORS[i].name} x {FACTORS[j].name}", signs[:, i] * signs[:, j])
        for i, j in itertools.combinations(range(len(FACTORS)), 2)
    ]
    scored = []
    for name, column in terms:
        eff = {lim: float(np.nanmean(column * np.asarray(results[lim]))) * 2.0 for lim in Limit}
        scored.append((name, eff))
    mains = scored[: len(FACTORS)]
    pairs = sorted(scored[len(FACTORS) :], key=lambda t: -max(abs(v) for v in t[1].values()))[:4]
    for name, eff in mains + pairs:
        effects.append(f"| {name} | {eff[Limit.LOWER]:+.3f} | {eff[Limit.UPPER]:+.3f} |")
    return "\n".join(rows + effects)


#: (label, list of (value label, formulation)) of the 1-D sweeps beyond the grounded range.
def sweep_variants() -> list[tuple[str, list[tuple[str, FSRFormulation]]]]:
    g = GROUNDED
    return [
        (
            "toe-off rate tolerance (x grounded)",
            [(f"x{k:g}", g.with_(toe_off=toe_off_with(k=k))) for k in (0.5, 1.0, 2.0, 4.0)]
            + [("free", g.with_(toe_off=toe_off_with(rates=False)))],
        ),
        (
            "friction coefficient",
            [(f"{mu:g}", g.with_(friction_coefficient=mu)) for mu in (0.5, 0.6, 0.8, 1.0, 1.5)]
            + [("none", g.with_(friction_coefficient=None))],
        ),
        (
            "HAT tilt max (deg)",
            [(f"{d:g}", g.with_(hat_tilt_max_rad=math.radians(d))) for d in (5, 10, 15, 25)],
        ),
        (
            "HAT rate at toe-off max (rad/s)",
            [(f"{w:g}", g.with_(initial_hat_rate_max_rad_s=w)) for w in (0.25, 0.5, 1.0, 2.0)]
            + [("free", g.with_(initial_hat_rate_max_rad_s=None))],
        ),
        (
            "toe-off moments",
            [("boxed", g), ("free", g.with_(toe_off=toe_off_with(moments=False)))],
        ),
    ]


def sweeps_table(solver: Solver) -> str:
    rows = ["| choice | value | lower @ -1.5 | upper @ -1.5 |", "|---|---|---|---|"]
    for label, values in sweep_variants():
        for value_label, form in values:
            cells = [_cell(solver.two_starts(form, lim, POINT)) for lim in Limit]
            rows.append(f"| {label} | {value_label} | " + " | ".join(cells) + " |")
            print(rows[-1], flush=True)
    return "\n".join(rows)


def write_into_docs(name: str, table: str, path: Path) -> None:
    text = path.read_text()
    begin, end = f"<!-- {name}:begin -->", f"<!-- {name}:end -->"
    head, rest = text.split(begin, 1)
    _, tail = rest.split(end, 1)
    path.write_text(f"{head}{begin}\n{table}\n{end}{tail}")


def main(argv: list[str]) -> int:
    solver = Solver(Cache(CACHE), seeds={})
    t0 = time.perf_counter()
    tables = {
        "sensitivity-together": together_table(solver),
        "sensitivity-factorial": factorial_table(solver),
        "sensitivity-sweeps": sweeps_table(solver),
    }
    for name, table in tables.items():
        print(f"\n{name}\n{table}")
    print(f"\nsolving: {solver.solve_s:.0f} s (wall {time.perf_counter() - t0:.0f} s)")
    if "--write" in argv:
        for name, table in tables.items():
            write_into_docs(name, table, ROOT / "docs" / "fsr.md")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
