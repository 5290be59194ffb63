"""The feasible stability region over a grid of positions (thesis §3.3.1, Fig. 7).

``compute_fsr(body, perturbation, positions, ...)`` solves each limit's chain of boundary
points (:class:`~gaitfsr.fsr.points.policy.LimitChain`: one problem per position,
each warm-started from its solved neighbour, suspect points refined) and fits Eq. 3.5 to
each limit (:mod:`gaitfsr.fsr.published.fit`). The points and the result
(:mod:`gaitfsr.fsr.points.result`) carry one status each; with ``workers=2`` the two
limits' chains run in two worker processes (:class:`~gaitfsr.fsr.sweep.executors.WorkerPool`).
"""

from __future__ import annotations

import contextlib
import math
import queue as queue_module
import warnings
from collections.abc import Sequence
from dataclasses import replace
from typing import Any

import numpy as np

from gaitfsr.errors import InputError
from gaitfsr.fsr.ocp.collocation import SolverOptions
from gaitfsr.fsr.ocp.problem import FSRFormulation, Limit
from gaitfsr.fsr.ocp.protocols import JointActuators, SwingDynamics
from gaitfsr.fsr.points.body_model import body_model
from gaitfsr.fsr.points.grid import sweep_order
from gaitfsr.fsr.points.policy import (
    DEFAULT_N_INTERVALS,
    DEFAULT_POSITIONS_ND,
    LimitChain,
    ProgressCallback,
)
from gaitfsr.fsr.points.result import FSRPoint, FSRResult
from gaitfsr.fsr.points.status import PointStatus
from gaitfsr.fsr.published.fit import LimitFit, fit_region_limit
from gaitfsr.fsr.sweep.executors import Call, WorkerPool, process_context
from gaitfsr.model.anthropometry import BodyParameters
from gaitfsr.model.indices import N_JOINTS
from gaitfsr.model.perturbation import Perturbation, PerturbationKind
from gaitfsr.types import FloatArray


def compute_fsr(
    body: BodyParameters,
    perturbation: Perturbation,
    positions: Sequence[float] | FloatArray = DEFAULT_POSITIONS_ND,
    limits: Sequence[Limit] = (Limit.LOWER, Limit.UPPER),
    formulation: FSRFormulation | None = None,
    n_intervals: int = DEFAULT_N_INTERVALS,
    solver: SolverOptions | None = None,
    model: tuple[SwingDynamics, JointActuators] | None = None,
    progress: ProgressCallback | None = None,
    refine: bool = True,
    seed_anchors: bool = True,
    workers: int = 1,
) -> FSRResult:
    """Solve both FSR limits at every position and fit Eq. 3.5 (thesis §3.3.1).

    ``positions`` are x_nd values (foot lengths from the stance toe, glossary);
    ``model`` overrides the body model (any pair satisfying :mod:`gaitfsr.fsr.ocp.protocols`);
    ``progress`` is called after each point. Positions outside what a toe-off posture
    can reach, and perturbations whose downward acceleration exceeds g (with the hard
    reaction constraint), come back as ``infeasible`` points with the reason.
    ``refine``: re-solve each point that looks like a poorer local optimum than its
    neighbours (:func:`gaitfsr.fsr.points.audit.suspect_points`) from each solved neighbour, and
    keep the most extreme swing found (up to :data:`REFINE_ROUNDS` rounds; a smooth region
    costs nothing extra; in grids of three or four positions, interior points are judged by
    the chord of their neighbours).
    ``seed_anchors``: under a perturbation, the first position of each limit is solved
    both from the guesses and from the unperturbed problem's solution there (strict
    contact, same body), keeping the more extreme swing, as a sweep does
    (:func:`solve_boundary_point_seeded`; not with a custom ``model``).
    ``workers``: with 2, the two limits are solved in two processes at once (their chains
    are independent; the answers are the same as in one process). A custom ``model``
    always runs in this process.
    """
    form = formulation or FSRFormulation()
    xs = [float(v) for v in np.atleast_1d(np.asarray(positions, dtype=float))]
    if not xs or not all(math.isfinite(v) for v in xs):
        raise InputError(f"positions must be finite x_nd values, got {positions!r}")
    if len(set(xs)) != len(xs):
        raise InputError("positions must not repeat a value")
    lims = [Limit.parse(v) for v in limits]
    if not lims:
        raise InputError("limits must name at least one of 'lower', 'upper'")
    options = solver or SolverOptions()
    # a perturbed problem's first points also start from the unperturbed solution
    seeding = seed_anchors and model is None and perturbation.kind is not PerturbationKind.NONE
    if not (isinstance(workers, int) and workers >= 1):
        raise InputError(f"workers must be an integer >= 1, got {workers!r}")
    job = LimitChain(body, perturbation, form, tuple(xs), n_intervals, options, seeding, refine)
    built = model if model is not None else body_model(body, perturbation, form)
    if workers > 1 and len(lims) > 1 and model is None:
        points = _limits_in_processes(job, lims, progress)
    else:
        points = [p for limit in lims for p in job.solve(limit, built, progress)]
    fits: dict[Limit, LimitFit | None] = {}
    partial = FSRResult(tuple(points), {}, {})
    for limit in lims:
        x, v = partial.solved(limit)
        fits[limit] = fit_region_limit(limit, x, v) if x.size >= 3 else None
    inputs = {
        "body": body.to_dict(),
        "normalization": body.normalization().to_dict(),
        "perturbation": perturbation.to_dict(),
        "positions_nd": xs,
        "limits": [v.value for v in lims],
        "formulation": form.to_dict(),
        "n_intervals": n_intervals,
        "refine": refine,
        "seed_anchors": seeding,
        "solver": {
            "tol": options.tol,
            "max_iter": options.max_iter,
            "jit": options.jit,
            "nlp_solver": options.nlp_solver,
        },
        "actuators": built[1].source,
        "toe_reaction": form.toe_reaction.value,
        "n_joints": N_JOINTS,
    }
    return FSRResult(tuple(points), fits, inputs)


def _solve_limit_in_worker(job: LimitChain, limit: Limit, queue: Any) -> list[FSRPoint]:
    """A worker process's share of :func:`compute_fsr`: one limit, each finished point
    reported on ``queue`` (without its trajectory) for the caller's progress bar."""

    def report(point: FSRPoint) -> None:
        queue.put(replace(point, trajectory=None))

    return job.solve(limit, progress=report)


def _limits_in_processes(
    job: LimitChain, lims: list[Limit], progress: ProgressCallback | None
) -> list[FSRPoint]:
    """Each limit's chain in its own worker process; points in the order of ``lims``.

    A :class:`~gaitfsr.fsr.sweep.executors.WorkerPool` of separate single-worker pools,
    so that a worker that dies (a native crash, the out-of-memory killer) costs only its
    own unfinished points: those it had reported stand (without their trajectories), the
    rest come back ``failed`` with the reason, and the other limit's points are kept. The
    workers ignore Ctrl-C; on an interrupt here they are terminated and nothing is
    returned."""
    reported: dict[Limit, list[FSRPoint]] = {limit: [] for limit in lims}
    with contextlib.ExitStack() as stack:
        done_points = stack.enter_context(process_context().Manager()).Queue()

        def drain() -> None:
            while True:
                try:
                    point = done_points.get_nowait()
                except queue_module.Empty:
                    return
                reported[point.limit].append(point)
                if progress is not None:
                    progress(point)

        def dead(call: Call, exc: BaseException) -> list[FSRPoint]:
            drain()  # what the worker reported before it died
            limit = call[2]
            return _points_of_a_dead_worker(job, limit, reported[limit], exc)

        pool = stack.enter_context(WorkerPool(len(lims), separate=True))
        calls = [(_solve_limit_in_worker, job, limit, done_points) for limit in lims]
        by_limit: dict[Limit, list[FSRPoint]] = {}
        with contextlib.closing(pool.run(calls, on_crash=dead, poll=drain)) as stream:
            for call, points in stream:
                by_limit[call[2]] = points
        drain()  # what a finished worker put before returning
        return [p for limit in lims for p in by_limit[limit]]


def _points_of_a_dead_worker(
    job: LimitChain, limit: Limit, finished: list[FSRPoint], exc: BaseException
) -> list[FSRPoint]:
    """A limit whose worker process died: its reported points, the others ``failed``."""
    done = {p.x_nd for p in finished}
    reason = (
        f"the worker process solving the {limit.value} limit died ({exc}); the points it "
        "had finished are kept. Rerun with workers=1 (--workers 1) to see the error"
    )
    warnings.warn(reason, RuntimeWarning, stacklevel=3)
    lost = [
        FSRPoint(float(x), limit, PointStatus.FAILED, reason)
        for x in (job.xs[i] for i in sweep_order(job.xs))
        if x not in done
    ]
    return finished + lost
