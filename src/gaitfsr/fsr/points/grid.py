"""The order in which a limit's positions are solved, and which one each starts from.

One definition for :func:`gaitfsr.fsr.region.compute_fsr` (one process, warm-starting
each point from the nearest solved one) and for sweeps (:mod:`gaitfsr.fsr.sweep.engine`, where
each point is a cached task that names the task it warm-starts from).
"""

from __future__ import annotations

from collections.abc import Sequence

from gaitfsr.errors import InputError

#: The most positions one limit may be solved at: each is an optimal-control solve of
#: seconds to a minute, so 1,000 is already hours of work per limit, and a mistyped count
#: (100000000) would otherwise allocate gigabytes before saying anything.
MAX_POSITIONS = 1000


def require_position_count(count: int, what: str = "positions:") -> int:
    """``count`` if at most :data:`MAX_POSITIONS`, else InputError; ``what`` starts the
    message (a range's text, so that it names what its user typed)."""
    if count > MAX_POSITIONS:
        raise InputError(
            f"{what} {count} is more than {MAX_POSITIONS:,} points (each one is an "
            "optimal-control solve); give fewer"
        )
    return count


#: Where a sweep over positions starts: the middle of the thesis's grid (x_nd, Table 1).
ANCHOR_X_ND = -1.25


def sweep_order(positions: Sequence[float]) -> list[int]:
    """Indices of ``positions``: the one nearest x_nd = -1.25 first, then outward, taking
    one step forward and one backward in turn (each new point has a solved neighbour)."""
    idx = sorted(range(len(positions)), key=lambda i: positions[i])
    if not idx:
        return []
    mid = min(range(len(idx)), key=lambda k: abs(positions[idx[k]] - ANCHOR_X_ND))
    order = [idx[mid]]
    lo, hi = mid - 1, mid + 1
    while lo >= 0 or hi < len(idx):
        if hi < len(idx):
            order.append(idx[hi])
            hi += 1
        if lo >= 0:
            order.append(idx[lo])
            lo -= 1
    return order


def warm_start_sources(positions: Sequence[float]) -> dict[int, int | None]:
    """For each index, the index it warm-starts from: the nearest position solved before
    it in :func:`sweep_order` (None for the first)."""
    order = sweep_order(positions)
    out: dict[int, int | None] = {}
    for rank, i in enumerate(order):
        earlier = order[:rank]
        out[i] = (
            min(earlier, key=lambda j: (abs(positions[j] - positions[i]), positions[j]))
            if earlier
            else None
        )
    return out
