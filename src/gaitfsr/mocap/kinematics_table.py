"""The per-frame table behind ``gaitfsr kinematics``: COM, feet and platform, sagittal.

Pipeline: markers -> short gaps filled, long gaps reported, 6 Hz zero-lag low-pass
(filtering.py) -> vertical and direction of progression (frames.py) -> COM (com.py:
segmental where the full body is marked, else the proxy) -> heel and toe points
(rigid.foot_points) -> platform height and pitch when platform markers exist (platform.py,
lab reference).

Columns (metres, m/s, radians; ``x`` along the direction of progression, ``y`` up, both
from the lab origin; velocities are time derivatives of the filtered positions):

- ``time_s`` (the file's clock), ``com_x_m``, ``com_y_m``, ``com_vx_m_s``, ``com_vy_m_s``;
- relative to each foot's toe point (the BOS reference of the glossary; which foot
  stands is decided per step downstream): ``com_x_rel_left_toe_m``,
  ``com_vx_rel_left_toe_m_s``, ``com_y_rel_left_toe_m``, ``com_vy_rel_left_toe_m_s``, and
  the same for ``right``;
- ``left_heel_x_m``, ``left_heel_y_m``, ``left_toe_x_m``, ``left_toe_y_m``, and right;
- when the platform is marked: ``platform_y_m``, ``platform_pitch_rad``.

NaN marks frames where an input was missing (see ``invalid``); nothing is fabricated.
"""

from __future__ import annotations

import csv
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from gaitfsr.errors import InputError
from gaitfsr.mocap.com import ComEstimate, ComMethod, estimate_com
from gaitfsr.mocap.filtering import CUTOFF_HZ, MAX_GAP_S, InvalidInterval, clean_trial
from gaitfsr.mocap.frames import Progression, detect_progression
from gaitfsr.mocap.io.trial import Trial
from gaitfsr.mocap.markersets import MarkerSet, detect_preset
from gaitfsr.mocap.platform import MotionReference, trial_platform_motion
from gaitfsr.mocap.rigid import FootPoints, foot_points
from gaitfsr.types import FloatArray

SCHEMA_VERSION = 1


@dataclass(frozen=True, slots=True, eq=False)
class KinematicsTable:
    """Per-frame sagittal kinematics of a trial and how they were obtained."""

    columns: dict[str, FloatArray]
    progression: Progression
    com: ComEstimate
    feet: tuple[FootPoints, FootPoints]
    invalid: tuple[InvalidInterval, ...]
    markerset: str
    cutoff_hz: float
    max_gap_s: float

    def write_csv(self, path: str | os.PathLike[str]) -> None:
        """Write the columns as CSV (header row, one row per frame, NaN as empty); the
        parent folder is created, as every command's outputs are."""
        names = list(self.columns)
        data = np.column_stack([self.columns[n] for n in names])
        try:
            Path(path).parent.mkdir(parents=True, exist_ok=True)
            with open(path, "w", newline="", encoding="utf-8") as fh:
                writer = csv.writer(fh)
                writer.writerow(names)
                for row in data:
                    writer.writerow(["" if not np.isfinite(v) else f"{v:.6g}" for v in row])
        except OSError as exc:
            raise InputError(f"--out {path}: cannot write ({exc.strerror})") from exc

    def summary(self) -> dict[str, object]:
        """JSON-ready description (no per-frame data)."""
        return {
            "schema_version": SCHEMA_VERSION,
            "n_frames": int(self.columns["time_s"].size),
            "columns": list(self.columns),
            "markerset": self.markerset,
            "progression": self.progression.to_dict(),
            "com": {
                "method": self.com.method.value,
                "markers": list(self.com.markers),
                "source": self.com.source,
            },
            "feet": {
                f.side: {
                    "foot_length_m": f.foot_length_m,
                    "foot_length_source": f.foot_length_source,
                    "toe_method": f.toe_method,
                    "note": f.note,
                }
                for f in self.feet
            },
            "filter": {"cutoff_hz": self.cutoff_hz, "max_gap_s": self.max_gap_s},
            "invalid_intervals": [iv.to_dict() for iv in self.invalid],
        }


def kinematics_table(
    trial: Trial,
    markerset: MarkerSet | None = None,
    com_method: ComMethod | None = None,
    cutoff_hz: float = CUTOFF_HZ,
    max_gap_s: float = MAX_GAP_S,
) -> KinematicsTable:
    """Build the per-frame table of a trial (module docstring). Needs the subject's height
    for the COM proxy (``trial.subject``)."""
    ms = markerset if markerset is not None else detect_preset(trial)
    tc, invalid = clean_trial(trial, cutoff_hz, max_gap_s)
    prog = detect_progression(tc, ms)
    com = estimate_com(tc, ms, prog, com_method)
    feet = (foot_points(tc, ms, "left"), foot_points(tc, ms, "right"))
    t = trial.time_s

    def d(x: FloatArray) -> FloatArray:
        out: FloatArray = np.gradient(x, t)
        return out

    cx, cy = prog.along(com.position_m), prog.vertical(com.position_m)
    cols: dict[str, FloatArray] = {
        "time_s": t,
        "com_x_m": cx,
        "com_y_m": cy,
        "com_vx_m_s": d(cx),
        "com_vy_m_s": d(cy),
    }
    for f in feet:
        tx, ty = prog.along(f.toe_m), prog.vertical(f.toe_m)
        cols[f"com_x_rel_{f.side}_toe_m"] = cx - tx
        cols[f"com_vx_rel_{f.side}_toe_m_s"] = d(cx - tx)
        cols[f"com_y_rel_{f.side}_toe_m"] = cy - ty
        cols[f"com_vy_rel_{f.side}_toe_m_s"] = d(cy - ty)
    for f in feet:
        cols[f"{f.side}_heel_x_m"] = prog.along(f.heel_m)
        cols[f"{f.side}_heel_y_m"] = prog.vertical(f.heel_m)
        cols[f"{f.side}_toe_x_m"] = prog.along(f.toe_m)
        cols[f"{f.side}_toe_y_m"] = prog.vertical(f.toe_m)
    plat = trial_platform_motion(tc, ms, prog, MotionReference.LAB)
    if plat is not None:
        cols["platform_y_m"] = plat.vertical_m
        cols["platform_pitch_rad"] = plat.pitch_rad
    used = set(com.markers) | set(plat.markers if plat else ())
    for f in feet:
        used |= set(f.markers)
    if com.method is ComMethod.SEGMENTAL:
        used |= set(trial.markers)
    relevant = tuple(iv for iv in invalid if iv.name in used)
    return KinematicsTable(cols, prog, com, feet, relevant, ms.name, cutoff_hz, max_gap_s)
