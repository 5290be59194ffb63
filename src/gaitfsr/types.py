"""Array aliases shared by every room of the package (ground layer: imports numpy only)."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

#: A float64 array of any shape (SI units unless the name ends in ``_nd``).
FloatArray = npt.NDArray[np.float64]
#: A boolean mask.
BoolArray = npt.NDArray[np.bool_]

__all__ = ["BoolArray", "FloatArray"]
