"""Generate ``tests/fsr/data/sweep_keys.json``: the cache keys of a few sweeps.

A sweep cache written by one gaitfsr serves another only if both compute the same keys
(``fsr/sweep/cache.py``: SHA-256 of a canonical spec). This script computes the keys of
the thesis's conditions under a few settings (warm-start chains with seeded anchors, cold
points, the thesis-literal formulation, the evolutionary solver), the keys of a few
refinement tasks, and the problem keys a worker caches built NLPs under.
``tests/fsr/test_sweep_keys.py`` compares the installed code's keys with the stored ones.

Run it against the code whose keys are the reference (the stored file came from commit
1bd5de5, before the fsr/ restructuring)::

    PYTHONPATH=/path/to/that/src python tests/fsr/make_sweep_keys.py tests/fsr/data/sweep_keys.json

The module paths are looked up in both layouts (``gaitfsr.fsr.sweep`` as one module, or
the ``gaitfsr.fsr.sweep`` package), so the same script runs on either side.
"""

from __future__ import annotations

import importlib
import json
import sys
from pathlib import Path
from types import ModuleType
from typing import Any

DATA = Path(__file__).resolve().parent / "data" / "sweep_keys.json"


def _module(*names: str) -> ModuleType:
    """The first of ``names`` that imports (the restructured path first)."""
    for name in names:
        try:
            return importlib.import_module(name)
        except ModuleNotFoundError:
            continue
    raise ModuleNotFoundError(f"none of {names} imports")


def sweep_keys() -> dict[str, Any]:
    """Keys of every task of a few sweeps, of refinement tasks and of built problems."""
    sweep = _module("gaitfsr.fsr.sweep.engine", "gaitfsr.fsr.sweep")
    conditions = _module("gaitfsr.fsr.sweep.conditions", "gaitfsr.fsr.conditions")
    problem = _module("gaitfsr.fsr.ocp.problem", "gaitfsr.fsr.problem")
    from gaitfsr.model.anthropometry import StrengthProfile

    thesis = conditions.thesis_conditions()
    other_body = conditions.BodySpec(1.62, 58.5, StrengthProfile.OLDER_FEMALE, 0.9)
    shifted = conditions.thesis_conditions(other_body, phase_rad=0.25)
    few = (thesis[0], thesis[1], thesis[-1], *shifted[:3])
    literal = sweep.default_solver_options(
        sweep.SolverName.COLLOCATION, formulation=problem.THESIS_LITERAL
    )
    settings = {
        "default": (thesis, sweep.SweepSettings()),
        "cold-three-positions": (
            few,
            sweep.SweepSettings(positions_nd=(-1.5, -1.0, -0.5), warm_starts=False),
        ),
        "lower-literal-no-seeds": (
            few,
            sweep.SweepSettings(
                positions_nd=(-2.0, -1.25, -0.5, 0.0),
                limits=(problem.Limit.LOWER,),
                solver_options=literal,
                seed_anchors=False,
            ),
        ),
        "evolutionary": (
            few[:2],
            sweep.SweepSettings(positions_nd=(-1.0, -0.5), solver=sweep.SolverName.EVOLUTIONARY),
        ),
    }
    out: dict[str, Any] = {"sweeps": {}, "refinements": [], "problem_keys": []}
    for label, (conds, s) in settings.items():
        tasks, refs = sweep.build_tasks(conds, s)
        out["sweeps"][label] = [[r.condition, r.limit.value, r.x_nd, r.key] for r in refs]
        if label == "default":
            for task in tasks[:40:7]:
                out["problem_keys"].append(sweep.problem_key(task.spec))
    # a refinement task: the point's own spec, started from a neighbour's record
    s = sweep.SweepSettings()
    _, refs = sweep.build_tasks(thesis[:2], s)
    for k in (3, 11, 25):
        ref, neighbour = refs[k], refs[k + 1]
        cond = next(c for c in thesis if c.name == ref.condition)
        spec = sweep.point_spec(cond, ref.limit, ref.x_nd, s, neighbour.key)
        out["refinements"].append([ref.key, neighbour.key, sweep.Task(spec).key])
    return out


def main(argv: list[str]) -> int:
    path = Path(argv[1]) if len(argv) > 1 else DATA
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(sweep_keys(), indent=1) + "\n", encoding="utf-8")
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv))
