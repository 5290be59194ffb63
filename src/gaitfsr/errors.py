"""Error classes and the command-line exit codes they map to.

Every error raised on purpose by gaitfsr is a :class:`GaitfsrError`. The CLI turns
:class:`InputError` into exit code 2 and :class:`ComputationError` into exit code 3, and
Ctrl-C (:class:`Interrupted`, or any ``KeyboardInterrupt``) into 130
(``docs/conventions.md``).
"""

from __future__ import annotations

EXIT_OK = 0
EXIT_BAD_INPUT = 2
EXIT_COMPUTATION_FAILED = 3
#: The shell's convention for a process stopped by SIGINT (128 + 2).
EXIT_INTERRUPTED = 130


class GaitfsrError(Exception):
    """Base class of all errors raised deliberately by gaitfsr."""

    exit_code: int = EXIT_COMPUTATION_FAILED


class InputError(GaitfsrError, ValueError):
    """Bad input: a parameter out of range, a corrupt file, a missing marker.

    The message names the offending parameter (or file, or marker), the allowed values,
    and what to do about it.
    """

    exit_code = EXIT_BAD_INPUT


class ComputationError(GaitfsrError, RuntimeError):
    """A requested computation could not be completed (e.g. no FSR point solved)."""

    exit_code = EXIT_COMPUTATION_FAILED


class InputWarning(UserWarning):
    """Input that was read by believing one part of a file over another that disagrees
    (e.g. a C3D header against its parameter section); the message names the file,
    what was believed and why."""


class SolverError(ComputationError):
    """An optimizer or integrator failed; the message carries the solver's own words."""


class Interrupted(KeyboardInterrupt):
    """Ctrl-C (SIGINT) stopped the run; nothing half-done was kept (exit code 130).

    The one interrupt of every path (``gaitfsr.interrupts``): a ``KeyboardInterrupt``, so
    that no ``except Exception`` on the way records it as a failure, and every handler of
    Ctrl-C handles it. ``kept`` counts the finished pieces (``unit``: points, trials) a
    rerun resumes from (plural; the message makes one singular), where the raiser knows it.
    """

    exit_code = EXIT_INTERRUPTED

    def __init__(self, kept: int | None = None, unit: str = "points") -> None:
        super().__init__(kept, unit)  # the args rebuild it when a worker sends it back
        self.kept = kept
        self.unit = unit

    def __str__(self) -> str:
        if self.kept is None:
            return "interrupted, rerun to resume"
        unit = self.unit.removesuffix("s") if self.kept == 1 else self.unit
        return f"interrupted: {self.kept} {unit} kept, rerun to resume"


def require_finite_positive(name: str, value: float, unit: str = "") -> float:
    """Return ``value`` as float if it is finite and > 0, else raise :class:`InputError`."""
    try:
        number = float(value)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name} must be a number, got {value!r}") from exc
    if not number > 0 or number != number or number == float("inf"):
        suffix = f" {unit}" if unit else ""
        raise InputError(f"{name} must be a finite number > 0{suffix}, got {value!r}")
    return number


def require_in_range(name: str, value: float, low: float, high: float, unit: str = "") -> float:
    """Return ``value`` as float if ``low <= value <= high`` (and finite), else raise."""
    try:
        number = float(value)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name} must be a number, got {value!r}") from exc
    if not (low <= number <= high):
        suffix = f" {unit}" if unit else ""
        raise InputError(f"{name} must lie in [{low:g}, {high:g}]{suffix}, got {value!r}")
    return number
