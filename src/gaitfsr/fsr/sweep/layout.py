"""A sweep's output directory: its file names and the contact families of Table 2.

Written by :func:`gaitfsr.fsr.sweep.engine.write_outputs`, read by
:mod:`gaitfsr.fsr.published.computed_source`; no solver behind it, so a reader of a
finished sweep does not load CasADi.
"""

from __future__ import annotations

from enum import Enum

POINTS_CSV = "points.csv"
TABLE1_CSV = "table1.csv"
TABLE2_CSV = "table2.csv"
CONDITIONS_CSV = "conditions.csv"
MANIFEST_JSON = "sweep.json"


class Family(Enum):
    """Which contact variants an Eq. 3.6 model is fitted over (Table 2's layout).

    ``strict``: only strict rows (conditions beyond g drop out as infeasible).
    ``soft-where-needed``: strict rows, and the soft row where the strict one is missing
    because the BOS exceeds g: closest to the thesis, which penalized throughout.
    """

    STRICT = "strict"
    SOFT_WHERE_NEEDED = "soft-where-needed"
