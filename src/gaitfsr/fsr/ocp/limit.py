"""Which FSR limit a boundary point lies on (thesis Eq. 3.3 lower, Eq. 3.4 upper).

Its own module, without CasADi, so that readers of published and computed limits can name
a limit without loading the solver.
"""

from __future__ import annotations

from enum import Enum

from gaitfsr.errors import InputError


class Limit(Enum):
    """Which FSR limit: backward (lower, Eq. 3.3) or forward (upper, Eq. 3.4) loss of balance."""

    LOWER = "lower"
    UPPER = "upper"

    @classmethod
    def parse(cls, name: str | Limit) -> Limit:
        if isinstance(name, Limit):
            return name
        for m in cls:
            if m.value == str(name).strip().lower():
                return m
        raise InputError(f"unknown limit {name!r}; choose 'lower' or 'upper'")
