"""Refinement in the engine (regions and sweeps alike): a good optimum carried along a
run of poor points, and no (point, start) pair solved twice.

The same solver from the same start retraces the same iterations to the same answer
(IPOPT is deterministic on one thread), so a refinement task whose start is the one the
chain already used has the chain's own key and is not run again.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
import pytest

from gaitfsr.fsr.ocp.problem import Limit
from gaitfsr.fsr.points.status import PointStatus
from gaitfsr.fsr.sweep.cache import MemoryPointCache
from gaitfsr.fsr.sweep.conditions import thesis_conditions
from gaitfsr.fsr.sweep.engine import SweepSettings, solve_points
from gaitfsr.fsr.sweep.executors import Outcome, SerialExecutor

X = np.linspace(-2.25, 0.0, 10)
#: a smooth upper limit
TRUTH = dict(zip(X.tolist(), (-0.05 * X**2 - 0.25 * X + 0.2).tolist(), strict=True))
#: two neighbouring points whose chain start (from the smaller x_nd) ends 0.15 short
POOR = {-0.75, -0.5}
#: each solve: (x_nd, the start's x_nd, whether the start was on the limit)
CALLS: list[tuple[float, float | None, bool]] = []


def carrying_point(spec: Mapping[str, Any], warm: Mapping[str, Any] | None = None) -> Outcome:
    """A poor point solved from a good solution at a larger x_nd finds the limit; from
    anything else it stays 0.15 short. Every other point finds the limit from any start."""
    x = float(spec["x_nd"])
    source = None if warm is None else float(np.asarray(warm["x"]).ravel()[0])
    good_start = warm is not None and bool(warm["good"][0])
    CALLS.append((x, source, good_start))
    good = x not in POOR or (source is not None and source > x and good_start)
    v = TRUTH[x] if good else TRUTH[x] - 0.15
    arrays = {"x": np.array([x]), "good": np.array([float(good)])}
    return Outcome(PointStatus.SOLVED, {"v_nd": v, "iterations": 10}, "ok", arrays)


def _run(refine: bool = True) -> list[Any]:
    CALLS.clear()
    cond = next(c for c in thesis_conditions() if c.name.startswith("none"))
    settings = SweepSettings(positions_nd=tuple(X.tolist()), limits=(Limit.UPPER,), refine=refine)
    rows, _ = solve_points(
        [cond], settings, MemoryPointCache(), SerialExecutor(), False, False, carrying_point
    )
    return rows


def test_refinement_carries_a_good_optimum_along_a_run_of_poor_points() -> None:
    plain = {r.x_nd: r.v_nd for r in _run(refine=False)}
    assert {x for x, v in plain.items() if v != pytest.approx(TRUTH[x])} == POOR
    rows = _run()
    got = {r.x_nd: r.v_nd for r in rows}
    for x, v in TRUTH.items():
        assert got[x] == pytest.approx(v)  # both poor points recovered, the rest untouched
    refined = [r for r in rows if "refined" in r.message]
    assert {r.x_nd for r in refined} == POOR
    # a refined row's work includes the chain's solve and every refinement of it
    assert all(r.iterations >= 20 and r.status is PointStatus.SOLVED for r in refined)
    extra = CALLS[len(X) :]
    assert {x for x, _, _ in extra} <= POOR  # smooth points are never re-solved


def test_no_point_is_solved_twice_from_the_same_start() -> None:
    _run()
    assert len(CALLS) == len(set(CALLS))
    # -0.5's chain started it from -0.75 (poor): refined from -0.25 alone
    assert [c for c in CALLS if c[0] == -0.5] == [(-0.5, -0.75, False), (-0.5, -0.25, True)]
    # -0.75 from -0.5 twice: from its poor solution, then from the refined one
    assert [c for c in CALLS if c[:2] == (-0.75, -0.5)] == [
        (-0.75, -0.5, False),
        (-0.75, -0.5, True),
    ]
