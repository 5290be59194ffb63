"""The status of a boundary point, one vocabulary for regions, sweeps, their caches and
both solvers (collocation, evolutionary)."""

from __future__ import annotations

from enum import Enum

from gaitfsr.errors import InputError


class PointStatus(Enum):
    """Outcome of one boundary point: solved (a number), infeasible (a property of the
    problem, with the reason) or failed (the solver's message; a sweep may retry it)."""

    SOLVED = "solved"
    INFEASIBLE = "infeasible"
    FAILED = "failed"

    @classmethod
    def parse(cls, text: str | PointStatus) -> PointStatus:
        if isinstance(text, PointStatus):
            return text
        for member in cls:
            if member.value == str(text).strip().lower():
                return member
        allowed = ", ".join(m.value for m in cls)
        raise InputError(f"unknown point status {text!r}; expected one of: {allowed}")
