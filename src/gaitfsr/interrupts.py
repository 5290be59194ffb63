"""Ctrl-C (SIGINT): one mechanism for every command, whatever runs the work.

Python turns SIGINT into ``KeyboardInterrupt``; every layer lets it pass (none catches it
as a failure), keeps only what had finished, and the CLI exits 130 on it
(:class:`gaitfsr.errors.Interrupted`, ``docs/conventions.md``). One place needs more:

* **Inside an IPOPT solve.** CasADi (3.8) checks for signals at each solver callback, and
  when Python's handler raises there it catches the exception itself: IPOPT returns early
  (``NonIpopt_Exception_Thrown`` or ``User_Requested_Stop``), CasADi prints
  ``WARNING("KeyboardInterruptException")``, and no exception is left in Python. A point
  policy would then try its next start and cache another local optimum as solved.
  :func:`call_interruptibly` runs a solve under a handler that remembers the signal (and
  still raises, so that CasADi stops at its next callback), then raises
  :class:`~gaitfsr.errors.Interrupted` after the solver returns.
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Callable
from types import FrameType
from typing import Any

from gaitfsr.errors import Interrupted


def call_interruptibly(fn: Callable[..., Any], /, *args: Any, **kwargs: Any) -> Any:
    """``fn(*args, **kwargs)`` (a CasADi solver call), raising
    :class:`~gaitfsr.errors.Interrupted` if SIGINT arrived while it ran, even when the
    solver swallowed the ``KeyboardInterrupt``.

    Only where Python's own handler is in place in the main thread: in a worker that
    ignores SIGINT the signal never arrives, in another thread no Python handler runs
    (and CasADi sees nothing), and a caller's own handler is left to decide.
    """
    if (
        threading.current_thread() is not threading.main_thread()
        or signal.getsignal(signal.SIGINT) is not signal.default_int_handler
    ):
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
