"""The status of a boundary point, one vocabulary for regions, sweeps, their caches and
both solvers (collocation, evolutionary)."""

from __future__ import annotations

from gaitfsr.choices import Choice


class PointStatus(Choice, what="point status"):
    """Outcome of one boundary point: solved (a number), infeasible (a property of the
    problem, with the reason) or failed (the solver's message; a sweep may retry it)."""

    SOLVED = "solved"
    INFEASIBLE = "infeasible"
    FAILED = "failed"

    @classmethod
    def choices_text(cls) -> str:
        return f"expected one of: {cls.listing()}"
