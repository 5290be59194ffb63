"""Shared pieces of the sub-commands: ranges, the body from its flags, and output (the
flags themselves: :mod:`gaitfsr.cli.flags`)."""

from __future__ import annotations

import argparse
import math
import sys
import warnings
from typing import Any

import numpy as np
from rich.console import Console
from rich.table import Table

from gaitfsr import jsonio
from gaitfsr.errors import InputError
from gaitfsr.fsr.points.grid import MAX_POSITIONS, require_position_count
from gaitfsr.model.anthropometry import BodyParameters, winter


def one_line_warnings() -> None:
    """Print warnings as ``gaitfsr: warning: MESSAGE``, one line each, instead of Python's
    ``file:line: Category: message`` plus a source line: a user needs the message, not
    where in gaitfsr it was raised. Only the format changes; which warnings show does not.
    """

    def formatted(
        message: Warning | str,
        category: type[Warning],
        filename: str,
        lineno: int,
        line: str | None = None,
    ) -> str:
        return f"gaitfsr: warning: {message}\n"

    warnings.formatwarning = formatted


def body_from_args(args: argparse.Namespace) -> BodyParameters:
    return winter(args.height, args.mass, args.strength, args.strength_scale)


def print_segment_table(body: BodyParameters, console: Console | None = None) -> None:
    table = Table(title=f"Seven-segment body: {body.height_m:g} m, {body.mass_kg:g} kg")
    for col in ("segment", "mass (kg)", "length (m)", "COM from proximal (m)", "I (kg m^2)"):
        table.add_column(col, justify="right" if col != "segment" else "left")
    for s in body.segments:
        table.add_row(
            s.name,
            f"{s.mass_kg:.3f}",
            f"{s.length_m:.4f}",
            f"{s.com_from_proximal_m:.4f}",
            f"{s.inertia_kgm2:.5f}",
        )
    (console or Console()).print(table)
    (console or Console()).print(
        f"foot length {body.foot_length_m:.4f} m, strength {body.strength.value} "
        f"x{body.strength_scale:g} ({body.source})"
    )


#: The most points a ``START:STOP:COUNT`` range may have (the FSR's own bound).
MAX_RANGE_COUNT = MAX_POSITIONS


def parse_range(text: str) -> np.ndarray:
    """``START:STOP:COUNT`` -> numpy.linspace(START, STOP, COUNT), both ends included.

    COUNT is held to the FSR's bound (:func:`gaitfsr.fsr.points.grid.require_position_count`)
    before any array is made: a mistyped COUNT must not allocate gigabytes first.
    """
    parts = text.split(":")
    if len(parts) != 3:
        raise InputError(f"range {text!r} must be START:STOP:COUNT, e.g. -2.25:0:10")
    try:
        start, stop, count = float(parts[0]), float(parts[1]), int(parts[2])
    except ValueError as exc:
        raise InputError(
            f"range {text!r}: START and STOP must be numbers, COUNT an integer"
        ) from exc
    if count < 1 or not (math.isfinite(start) and math.isfinite(stop)):
        raise InputError(f"range {text!r}: COUNT must be >= 1 and the ends finite")
    require_position_count(count, f"range {text!r}: COUNT")
    return np.linspace(start, stop, count)


def to_json(data: Any) -> str:
    """JSON text with numpy values converted and NaN/inf written as null."""
    return jsonio.to_json(data)


def emit_json(data: Any) -> None:
    sys.stdout.write(to_json(data) + "\n")
