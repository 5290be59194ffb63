"""Which FSR limit a boundary point lies on (thesis Eq. 3.3 lower, Eq. 3.4 upper).

Its own module, without CasADi, so that readers of published and computed limits can name
a limit without loading the solver.
"""

from __future__ import annotations

from gaitfsr.choices import Choice


class Limit(Choice, what="limit"):
    """Which FSR limit: backward (lower, Eq. 3.3) or forward (upper, Eq. 3.4) loss of balance."""

    LOWER = "lower"
    UPPER = "upper"

    @classmethod
    def choices_text(cls) -> str:
        return "choose 'lower' or 'upper'"
