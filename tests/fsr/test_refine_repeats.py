"""The refinement does not repeat a start the chain already solved to an end.

The same solver from the same start retraces the same iterations to the same answer
(IPOPT is deterministic on one thread), so ``_refine_suspects`` skips the (point,
neighbour solution) pairs it is given as tried, and solves the others.
"""

from __future__ import annotations

from types import SimpleNamespace
from typing import Any

import pytest

from gaitfsr.fsr.ocp.problem import Limit
from gaitfsr.fsr.points.policy import _refine_suspects
from gaitfsr.fsr.points.result import FSRPoint
from gaitfsr.fsr.points.status import PointStatus

XS = [-2.0, -1.75, -1.5, -1.25, -1.0, -0.75, -0.5]
#: a smooth lower limit with x_nd = -1.0 far above it: the audit's one suspect
VS = [0.15, 0.13, 0.09, 0.04, 0.20, -0.03, -0.05]


class CountingNLP:
    """Records which start each solve came from; every solve fails (nothing improves)."""

    def __init__(self) -> None:
        self.starts: list[Any] = []

    def solve(self, p: Any, start: Any, max_iter: int | None = None) -> Any:
        self.starts.append(start)
        return SimpleNamespace(success=False, solve_time_s=0.1, solve_cpu_s=0.1, iterations=7)


def _setup() -> tuple[list[FSRPoint], dict[float, Any]]:
    points = [
        FSRPoint(x, Limit.LOWER, PointStatus.SOLVED, "Solve_Succeeded", v_nd=v, iterations=50)
        for x, v in zip(XS, VS, strict=True)
    ]
    solved = {x: SimpleNamespace(name=f"solution at {x}") for x in XS}
    return points, solved


def test_without_tried_pairs_both_neighbours_are_tried() -> None:
    points, solved = _setup()
    nlp = CountingNLP()
    _refine_suspects(nlp, SimpleNamespace(limit=Limit.LOWER), points, solved)  # type: ignore[arg-type]
    assert nlp.starts == [solved[-1.25], solved[-0.75]]
    assert points[4].iterations == 50 + 2 * 7
    assert "re-solved from a neighbour" in points[4].message


def test_a_start_the_chain_solved_is_not_repeated() -> None:
    points, solved = _setup()
    nlp = CountingNLP()
    tried = {(-1.0, id(solved[-1.25]))}  # the chain started -1.0 from -1.25
    _refine_suspects(nlp, SimpleNamespace(limit=Limit.LOWER), points, solved, tried)  # type: ignore[arg-type]
    assert nlp.starts == [solved[-0.75]]
    assert points[4].iterations == 50 + 7


def test_with_every_neighbour_tried_nothing_is_solved() -> None:
    points, solved = _setup()
    nlp = CountingNLP()
    tried = {(-1.0, id(solved[-1.25])), (-1.0, id(solved[-0.75]))}
    _refine_suspects(nlp, SimpleNamespace(limit=Limit.LOWER), points, solved, tried)  # type: ignore[arg-type]
    assert nlp.starts == []
    assert points[4].iterations == 50 and points[4].message == "Solve_Succeeded"
    assert points[4].v_nd == pytest.approx(0.20)
