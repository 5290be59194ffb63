"""Ctrl-C (SIGINT): one mechanism for every command, whatever runs the work.

Python turns SIGINT into ``KeyboardInterrupt``; every layer lets it pass (none catches it
as a failure), keeps only what had finished, and the CLI exits 130 on it
(:class:`gaitfsr.errors.Interrupted`, ``docs/conventions.md``). Two places need more:

* **Inside an IPOPT solve.** CasADi (3.8) checks for signals at each solver callback, and
  when Python's handler raises there it catches the exception itself: IPOPT returns early
  (``NonIpopt_Exception_Thrown`` or ``User_Requested_Stop``), CasADi prints
  ``WARNING("KeyboardInterruptException")``, and no exception is left in Python. A point
  policy would then try its next start and cache another local optimum as solved.
  :func:`call_interruptibly` runs a solve under a handler that remembers the signal (and
  still raises, so that CasADi stops at its next callback), then raises
  :class:`~gaitfsr.errors.Interrupted` after the solver returns.
* **In worker processes.** Pool workers ignore SIGINT (:func:`ignore_sigint`, their
  initializer; :func:`sigint_ignored` around the start of a Dask ``LocalCluster``), so a
  terminal's Ctrl-C, sent to the whole process group, reaches only the parent; the parent
  stops them (:func:`terminate_workers`; Dask: cancel, then close the cluster). A worker
  killed mid-solve has stored nothing (records are written only for finished points,
  atomically), and the pool's shutdown does not wait for tasks nobody will collect.
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Callable, Iterator
from concurrent.futures import ProcessPoolExecutor
from contextlib import contextmanager
from types import FrameType
from typing import Any

from gaitfsr.errors import Interrupted

#: How long a terminated worker may take to exit before it is killed, s.
TERMINATE_GRACE_S = 5.0


def call_interruptibly(fn: Callable[..., Any], /, *args: Any, **kwargs: Any) -> Any:
    """``fn(*args, **kwargs)`` (a CasADi solver call), raising
    :class:`~gaitfsr.errors.Interrupted` if SIGINT arrived while it ran, even when the
    solver swallowed the ``KeyboardInterrupt``.

    Only where Python's own handler is in place in the main thread: in a worker that
    ignores SIGINT the signal never arrives, in another thread no Python handler runs
    (and CasADi sees nothing), and a caller's own handler is left to decide.
    """
    if not _python_handles_sigint():
        return fn(*args, **kwargs)
    hits: list[int] = []

    def remember(signum: int, frame: FrameType | None) -> None:
        hits.append(signum)
        raise KeyboardInterrupt  # CasADi stops at its next callback; elsewhere, as usual

    previous = signal.signal(signal.SIGINT, remember)
    try:
        result = fn(*args, **kwargs)
    finally:
        signal.signal(signal.SIGINT, previous)
    if hits:
        raise Interrupted()
    return result


def _python_handles_sigint() -> bool:
    """Whether SIGINT reaches Python's own handler here: the main thread, with the
    default handler in place (a worker ignores it, a caller's own handler decides)."""
    return (
        threading.current_thread() is threading.main_thread()
        and signal.getsignal(signal.SIGINT) is signal.default_int_handler
    )


def ignore_sigint() -> None:
    """Initializer of a worker pool: Ctrl-C is the parent's to handle (module docstring)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


@contextmanager
def sigint_ignored() -> Iterator[None]:
    """SIGINT ignored within (main thread only): for starting worker processes that
    cannot take :func:`ignore_sigint` as an initializer (a Dask ``LocalCluster``'s),
    since an ignored signal stays ignored in a child, across ``exec`` too."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


@contextmanager
def sigint_deferred() -> Iterator[None]:
    """Ctrl-C held back within (main thread, Python's own handler only), then raised as
    ``KeyboardInterrupt`` on leaving: for a few statements that must happen together or
    not at all (a step's line written and the step counted as written)."""
    if not _python_handles_sigint():
        yield
        return
    hits: list[int] = []
    previous = signal.signal(signal.SIGINT, lambda signum, _frame: hits.append(signum))
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
    if hits:
        raise KeyboardInterrupt


def terminate_workers(pool: ProcessPoolExecutor) -> None:
    """Stop a pool's worker processes now, after an interrupt in the parent, and shut it.

    SIGTERM first, SIGKILL after :data:`TERMINATE_GRACE_S`. The pool is broken afterwards;
    its pending futures are cancelled.
    """
    # the executor has no public handle on its processes before Python 3.14
    processes = list((getattr(pool, "_processes", None) or {}).values())
    for process in processes:
        if process.is_alive():
            process.terminate()
    for process in processes:
        process.join(TERMINATE_GRACE_S)
        if process.is_alive():
            process.kill()
            process.join()
    pool.shutdown(wait=True, cancel_futures=True)
