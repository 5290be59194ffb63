"""An FSR problem's modelling choices from a file (``gaitfsr fsr compute --formulation``).

The file holds any fields of :class:`~gaitfsr.fsr.problem.FSRFormulation` under the names
of :meth:`~gaitfsr.fsr.problem.FSRFormulation.to_dict` (SI units, angles in radians);
the rest keep their defaults. TOML or JSON; a result file of ``gaitfsr fsr compute
--out FILE.json`` works too (its ``inputs.formulation``), so a run can be repeated with
the choices it recorded. The toe-off posture, the choice a user most often brings from
their own recordings, may also be given in degrees::

    hat_tilt_max_rad = 0.1745
    friction_coefficient = 0.8

    [initial_posture]
    # right ankle, right knee, right hip, left hip, left knee, left ankle (model/joints.py)
    joint_angles_deg = [-2.0, 12.0, 20.0, -8.0, 38.0, -12.0]
    tolerance_deg = 10.0
    source = "lab S07, mean of 12 toe-offs"
"""

from __future__ import annotations

import json
import math
import tomllib
from collections.abc import Mapping
from dataclasses import fields
from enum import Enum
from pathlib import Path
from typing import Any

from gaitfsr.errors import InputError
from gaitfsr.fsr.problem import (
    FSRFormulation,
    ReactionConstraint,
    StanceHeel,
    TerminalRest,
    ToeOffPosture,
)
from gaitfsr.model.indices import Joint

_ENUMS: dict[str, type[Enum]] = {
    "terminal_rest": TerminalRest,
    "toe_reaction": ReactionConstraint,
    "stance_heel": StanceHeel,
}
#: fields whose default is None ("not used"): a file may set them back to None (JSON null)
_OPTIONAL = {f.name for f in fields(FSRFormulation) if f.default is None}
_JOINT_ORDER = ", ".join(j.name.lower() for j in Joint)


def formulation_from_dict(data: Mapping[str, Any], where: str = "formulation") -> FSRFormulation:
    """The inverse of :meth:`FSRFormulation.to_dict`; missing fields keep their defaults.

    Unknown names, wrong types and out-of-range values are an :class:`InputError` that
    names the field (``where`` says which file or table it came from)."""
    known = {f.name for f in fields(FSRFormulation)}
    unknown = sorted(set(data) - known)
    if unknown:
        raise InputError(
            f"{where}: unknown formulation field(s) {', '.join(unknown)}; the fields are "
            f"{', '.join(sorted(known))} (docs/fsr.md, 'Every choice and its source')"
        )
    changes: dict[str, Any] = {}
    for name, value in data.items():
        if name in _ENUMS:
            changes[name] = _enum(_ENUMS[name], value, f"{where}: {name}")
        elif name == "duration_bounds_s":
            changes[name] = tuple(_numbers(value, 2, f"{where}: {name}"))
        elif name == "initial_posture":
            changes[name] = _posture(value, f"{where}: initial_posture")
        elif name in _OPTIONAL and value is None:
            changes[name] = None
        else:
            changes[name] = _number(value, f"{where}: {name}")
    return FSRFormulation().with_(**changes)  # __post_init__ checks the ranges


def load_formulation(path: str | Path) -> FSRFormulation:
    """Read a formulation file (TOML, JSON, or a ``fsr compute`` result JSON)."""
    p = Path(path)
    if not p.is_file():
        raise InputError(f"formulation file {p} does not exist")
    kind = "JSON" if p.suffix.lower() == ".json" else "TOML"
    try:
        text = p.read_text(encoding="utf-8")
        data: Any = json.loads(text) if kind == "JSON" else tomllib.loads(text)
    except (UnicodeDecodeError, json.JSONDecodeError, tomllib.TOMLDecodeError) as exc:
        raise InputError(
            f"formulation file {p} is not valid {kind} (a .json file is read as JSON, any "
            f"other as TOML): {exc}"
        ) from exc
    if not isinstance(data, dict):
        raise InputError(f"formulation file {p}: expected a table of fields at the top")
    inputs = data.get("inputs")
    if isinstance(inputs, dict) and "formulation" in inputs:
        data = inputs["formulation"]  # a result file: repeat its recorded choices
    return formulation_from_dict(data, where=str(p))


def _number(value: Any, what: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise InputError(f"{what} must be a finite number, got {value!r}")
    return float(value)


def _numbers(value: Any, count: int, what: str) -> list[float]:
    if not isinstance(value, list | tuple) or len(value) != count:
        raise InputError(f"{what} must be a list of {count} numbers, got {value!r}")
    return [_number(v, what) for v in value]


def _enum(kind: type[Enum], value: Any, what: str) -> Enum:
    try:
        return kind(value)
    except ValueError:
        allowed = ", ".join(repr(m.value) for m in kind)
        raise InputError(f"{what} must be one of {allowed}, got {value!r}") from None


def _posture(value: Any, what: str) -> ToeOffPosture:
    if not isinstance(value, dict):
        raise InputError(f"{what} must be a table (joint angles, tolerance, source)")
    keys = set(value)
    allowed = {"joint_angles_rad", "joint_angles_deg", "tolerance_rad", "tolerance_deg", "source"}
    if keys - allowed:
        raise InputError(f"{what}: unknown key(s) {', '.join(sorted(keys - allowed))}")
    angles = _one_of(value, "joint_angles", what)
    tolerance = _one_of(value, "tolerance", what)
    n = len(Joint)
    rad = [
        math.radians(v) if angles[1] else v
        for v in _numbers(angles[0], n, f"{what}: joint angles ({_JOINT_ORDER})")
    ]
    tol = _number(tolerance[0], f"{what}: tolerance")
    source = value.get("source", "formulation file")
    if not isinstance(source, str):
        raise InputError(f"{what}: source must be text, got {source!r}")
    return ToeOffPosture(tuple(rad), math.radians(tol) if tolerance[1] else tol, source)


def _one_of(table: Mapping[str, Any], stem: str, what: str) -> tuple[Any, bool]:
    """``(value, in_degrees)`` of ``stem_rad`` or ``stem_deg``: exactly one must be set."""
    has_rad, has_deg = f"{stem}_rad" in table, f"{stem}_deg" in table
    if has_rad == has_deg:
        raise InputError(f"{what}: give exactly one of {stem}_rad and {stem}_deg")
    return (table[f"{stem}_deg"], True) if has_deg else (table[f"{stem}_rad"], False)
