"""compute_fsr(workers=2) when a worker process dies (the other limit and the finished
points are kept, the lost points come back ``failed`` with the reason), and when Ctrl-C
comes (both workers are terminated, nothing is waited for)."""

from __future__ import annotations

import os
import signal
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest

from gaitfsr.fsr import region
from gaitfsr.fsr.ocp.collocation import SolverOptions
from gaitfsr.fsr.ocp.problem import FSRFormulation, Limit
from gaitfsr.fsr.points.grid import sweep_order
from gaitfsr.fsr.points.policy import LimitChain
from gaitfsr.fsr.points.result import FSRPoint
from gaitfsr.fsr.points.status import PointStatus
from gaitfsr.model.anthropometry import winter
from gaitfsr.model.perturbation import NO_PERTURBATION

XS = (-1.5, -1.25, -1.0)


@dataclass(frozen=True, slots=True)
class CrashingJob(LimitChain):
    """Solves nothing: the upper limit 'solves' every point, the lower limit's worker
    reports its first point and then dies as a native crash would (no exception)."""

    def solve(self, limit: Limit, model: Any = None, progress: Any = None) -> list[FSRPoint]:
        points = []
        for x in (self.xs[i] for i in sweep_order(self.xs)):
            point = FSRPoint(x, limit, PointStatus.SOLVED, "scripted", v_nd=0.1 * x)
            if progress is not None:
                progress(point)
            points.append(point)
            if limit is Limit.LOWER:
                os._exit(11)  # at once: the upper limit's worker may not have started yet
        return points


def test_a_dead_worker_costs_only_its_unfinished_points() -> None:
    job = CrashingJob(
        winter(), NO_PERTURBATION, FSRFormulation(), XS, 10, SolverOptions(), False, False
    )
    seen: list[FSRPoint] = []
    with pytest.warns(RuntimeWarning, match="worker process solving the lower limit died"):
        points = region._limits_in_processes(job, [Limit.LOWER, Limit.UPPER], seen.append)
    lower = [p for p in points if p.limit is Limit.LOWER]
    upper = [p for p in points if p.limit is Limit.UPPER]
    assert [p.status for p in upper] == [PointStatus.SOLVED] * 3
    assert sorted(p.x_nd for p in lower) == sorted(XS)
    first = next(p for p in lower if p.status is PointStatus.SOLVED)
    assert first.x_nd == -1.25 and first.v_nd == pytest.approx(-0.125)  # reported, kept
    lost = [p for p in lower if p.status is PointStatus.FAILED]
    assert len(lost) == 2 and all(p.v_nd is None for p in lost)
    assert all("workers=1" in p.message for p in lost)
    assert len(seen) == 4  # the progress callback saw every finished point


@dataclass(frozen=True, slots=True)
class SlowJob(LimitChain):
    """Each limit's worker says it started (a file named by its pid), then works for
    20 s and marks its limit finished: unless it is stopped first."""

    folder: str = ""

    def solve(self, limit: Limit, model: Any = None, progress: Any = None) -> list[FSRPoint]:
        folder = Path(self.folder)
        (folder / f"{os.getpid()}.started").touch()
        time.sleep(20.0)
        (folder / f"{limit.value}.finished").touch()
        return []


@pytest.mark.usefixtures("python_sigint")
def test_ctrl_c_in_the_caller_terminates_both_limits_workers(tmp_path: Path) -> None:
    job = SlowJob(
        winter(), NO_PERTURBATION, FSRFormulation(), XS, 10, SolverOptions(), False, False,
        folder=str(tmp_path),
    )  # fmt: skip

    def ctrl_c_once_both_work() -> None:
        while len(list(tmp_path.glob("*.started"))) < 2:
            time.sleep(0.02)
        os.kill(os.getpid(), signal.SIGINT)  # reaches this (main) thread, not the workers

    threading.Thread(target=ctrl_c_once_both_work, daemon=True).start()
    with pytest.raises(KeyboardInterrupt):
        region._limits_in_processes(job, [Limit.LOWER, Limit.UPPER], None)
    pids = [int(p.stem) for p in tmp_path.glob("*.started")]
    for pid in pids:  # already reaped by the pool: gone
        with pytest.raises(ProcessLookupError):
            os.kill(pid, 0)
    assert not list(tmp_path.glob("*.finished"))  # neither chain was waited for
