"""Lab frames of a trial: the vertical, the direction of progression, the sagittal plane,
and the platform's pose (architecture glossary: x forward, y up, angles CCW positive).

Nothing here assumes the file's axes (they differ between the shared recordings):

- **Vertical**: the lab axis closest to the mean heel -> pelvis vector, signed so the
  pelvis is above the heels. Lab calibrations put gravity along an axis; a body axis more
  than :data:`MAX_VERTICAL_TILT_DEG` away from every lab axis is an InputError.
- **Direction of progression** (horizontal): overground, the pelvis's net displacement
  (> :data:`OVERGROUND_MIN_DISPLACEMENT_M`); on a treadmill the pelvis stays in place, so
  the body's facing gives it: the mean heel -> toe direction of both feet and the
  PSIS -> ASIS direction of the pelvis, whichever exist. A trial where the pelvis does not
  travel and the feet do not swing fore-aft (:data:`MIN_FOOT_EXCURSION_M`) has no walking
  in it (InputError).
- **Treadmill belt**: the mean horizontal heel velocity while the heels are low (within
  :data:`STANCE_HEIGHT_BAND_M` of their lowest), i.e. in stance on the belt; the direction
  of progression is against it when it agrees with the body's facing (within ~37 deg),
  else the facing is used.

The platform's pose and motion are platform.py's (on top of these frames).
"""

from __future__ import annotations

import functools
import warnings
from dataclasses import dataclass
from enum import Enum

import numpy as np

from gaitfsr.errors import InputError
from gaitfsr.mocap.io.trial import Trial
from gaitfsr.mocap.markersets import PRESETS, MarkerSet, detect_preset, pick, pick_group
from gaitfsr.types import FloatArray

#: Net horizontal pelvis travel above which a trial is overground (m).
OVERGROUND_MIN_DISPLACEMENT_M = 1.0
#: A walking foot swings at least this far fore-aft relative to the pelvis (m, p95 - p5).
MIN_FOOT_EXCURSION_M = 0.15
#: Largest angle between the body's vertical and the nearest lab axis (deg).
MAX_VERTICAL_TILT_DEG = 25.0
#: Heel samples this close to the heel's lowest height count as stance (m).
STANCE_HEIGHT_BAND_M = 0.02


class Locomotion(Enum):
    OVERGROUND = "overground"
    TREADMILL = "treadmill"


@dataclass(frozen=True, slots=True)
class Progression:
    """Unit lab vectors ``forward`` (horizontal), ``up`` and ``lateral`` = forward x up
    (to the walker's right), plus how the walking was detected."""

    forward: FloatArray
    up: FloatArray
    lateral: FloatArray
    locomotion: Locomotion
    speed_m_s: float
    method: str

    def along(self, points_m: FloatArray) -> FloatArray:
        """Component along the direction of progression: (n, 3) -> (n,)."""
        out: FloatArray = np.asarray(points_m, dtype=float) @ self.forward
        return out

    def vertical(self, points_m: FloatArray) -> FloatArray:
        """Vertical component: (n, 3) -> (n,)."""
        out: FloatArray = np.asarray(points_m, dtype=float) @ self.up
        return out

    def sagittal(self, points_m: FloatArray) -> FloatArray:
        """Sagittal projection (n, 3) -> (n, 2): x forward, y up (lab origin)."""
        return np.column_stack([self.along(points_m), self.vertical(points_m)])

    def to_dict(self) -> dict[str, object]:
        return {
            "forward": self.forward.tolist(),
            "up": self.up.tolist(),
            "locomotion": self.locomotion.value,
            "speed_m_s": self.speed_m_s,
            "method": self.method,
        }


def _nanmean(x: FloatArray, axis: int = 0) -> FloatArray:
    """Mean over frames ignoring NaN (a mean, not a median, so that rotating the lab's
    axes rotates the result: detection must not depend on the file's axes)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        out: FloatArray = np.nanmean(x, axis=axis)
    return out


def _centroid(trial: Trial, names: tuple[str, ...]) -> FloatArray:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        out: FloatArray = np.nanmean(np.stack([trial.markers[n] for n in names]), axis=0)
    return out


def _horizontal(v: FloatArray, up: FloatArray) -> FloatArray:
    return v - np.outer(v @ up, up) if v.ndim == 2 else v - (v @ up) * up


def _unit(v: FloatArray) -> FloatArray:
    n = float(np.linalg.norm(v))
    if not np.isfinite(n) or n == 0.0:
        raise InputError("direction is undefined (zero vector)")
    return v / n


def trunk_markers(trial: Trial, markerset: MarkerSet) -> tuple[str, ...]:
    """Pelvis markers if present, else sacrum markers; InputError if neither."""
    names = pick_group(trial, markerset.pelvis) or pick_group(trial, markerset.sacrum)
    if not names:
        wanted = [a[0] for a in markerset.pelvis + markerset.sacrum]
        raise InputError(
            f"{trial.path}: no pelvis or sacrum markers (looked for {', '.join(wanted)}); "
            "map yours with --markers FILE.toml"
        )
    for n in names:
        if not np.isfinite(trial.markers[n]).any():
            raise InputError(
                f"{trial.path}: marker {n!r} is missing (NaN) in every frame; map another "
                "marker with --markers FILE.toml or re-label the trial"
            )
    return names


def detect_vertical(trial: Trial, markerset: MarkerSet) -> FloatArray:
    """The lab axis along the heel -> pelvis direction (see module docstring)."""
    heels = [pick(trial, markerset.foot(s).heel, f"{s} heel") for s in ("left", "right")]
    pelvis = _centroid(trial, trunk_markers(trial, markerset))
    feet = _centroid(trial, tuple(h for h in heels if h is not None))
    body = _nanmean(pelvis - feet)
    if not np.isfinite(body).all() or np.linalg.norm(body) < 0.2:
        raise InputError(
            f"{trial.path}: cannot find the vertical: pelvis and heel markers are never "
            "seen together at a body's distance (>= 0.2 m)"
        )
    axis = int(np.argmax(np.abs(body)))
    up = np.zeros(3)
    up[axis] = np.sign(body[axis])
    tilt = float(np.degrees(np.arccos(abs(body[axis]) / np.linalg.norm(body))))
    if tilt > MAX_VERTICAL_TILT_DEG:
        raise InputError(
            f"{trial.path}: the body's vertical is {tilt:.0f} deg from every lab axis "
            f"(allowed {MAX_VERTICAL_TILT_DEG:g}); is the subject lying down, or the lab "
            "calibration tilted?"
        )
    return up


def _facing(trial: Trial, markerset: MarkerSet, up: FloatArray) -> FloatArray | None:
    dirs = []
    for side in ("left", "right"):
        foot = markerset.foot(side)
        heel = pick(trial, foot.heel, "", required=False)
        toe = pick(trial, foot.toe, "", required=False) if foot.toe else None
        if toe is None and len(foot.cluster) >= 2:
            present = [c for c in foot.cluster if c in trial.markers and c != heel]
            toe = present[0] if present else None
        if heel and toe:
            v = _nanmean(_horizontal(trial.markers[toe] - trial.markers[heel], up))
            if np.isfinite(v).all() and np.linalg.norm(v) > 0.02:
                dirs.append(v / np.linalg.norm(v))
    asis = pick_group(trial, markerset.pelvis[:2])
    psis = pick_group(trial, markerset.pelvis[2:])
    if len(asis) == 2 and len(psis) == 2:
        v = _nanmean(_horizontal(_centroid(trial, asis) - _centroid(trial, psis), up))
        if np.isfinite(v).all() and np.linalg.norm(v) > 0.02:
            dirs.append(v / np.linalg.norm(v))
    if not dirs:
        return None
    return _unit(np.sum(dirs, axis=0))


def detect_progression(trial: Trial, markerset: MarkerSet | None = None) -> Progression:
    """Vertical, direction of progression and walking mode of a trial (module docstring)."""
    ms = markerset if markerset is not None else detect_preset(trial)
    up = detect_vertical(trial, ms)
    pelvis = _centroid(trial, trunk_markers(trial, ms))
    ok = np.flatnonzero(np.isfinite(pelvis).all(axis=1))
    if ok.size < 2:
        raise InputError(f"{trial.path}: the pelvis is seen in fewer than 2 frames")
    disp = _horizontal(pelvis[ok[-1]] - pelvis[ok[0]], up)
    duration = float(trial.time_s[ok[-1]] - trial.time_s[ok[0]])
    facing = _facing(trial, ms, up)
    heels = [pick(trial, ms.foot(s).heel, f"{s} heel") for s in ("left", "right")]
    if np.linalg.norm(disp) > OVERGROUND_MIN_DISPLACEMENT_M:
        forward = _unit(disp)
        method = "pelvis displacement"
        if facing is not None and float(facing @ forward) < 0:
            method += " (walking backwards: the feet face against it)"
        speed = float(np.linalg.norm(disp)) / duration
        locomotion = Locomotion.OVERGROUND
    else:
        if facing is None:
            raise InputError(
                f"{trial.path}: the pelvis travels {np.linalg.norm(disp):.2f} m and no heel-"
                "toe or ASIS/PSIS markers show which way the body faces; cannot tell the "
                "direction of progression"
            )
        belt = _belt_velocity(trial, [h for h in heels if h], up, facing)
        speed = float(np.linalg.norm(belt))
        locomotion = Locomotion.TREADMILL
        if np.isfinite(speed) and speed > 0.1 and float(-belt @ facing) > 0.8 * speed:
            forward = _unit(-belt)
            method = "against the belt (stance heel velocity); pelvis stays in place"
        else:
            forward = facing
            method = "body facing (heel->toe, PSIS->ASIS); pelvis stays in place"
            speed = max(float(-belt @ facing), 0.0) if np.isfinite(speed) else float("nan")
    excursion = 0.0
    for heel in heels:
        if heel is None:
            continue
        rel = (trial.markers[heel] - pelvis) @ forward
        rel = rel[np.isfinite(rel)]
        if rel.size:
            excursion = max(excursion, float(np.percentile(rel, 95) - np.percentile(rel, 5)))
    if excursion < MIN_FOOT_EXCURSION_M and locomotion is Locomotion.TREADMILL:
        raise InputError(
            f"{trial.path}: no walking in this trial: the pelvis travels "
            f"{np.linalg.norm(disp):.2f} m and the heels swing {excursion:.2f} m fore-aft "
            f"(walking needs > {OVERGROUND_MIN_DISPLACEMENT_M:g} m or > "
            f"{MIN_FOOT_EXCURSION_M:g} m); check the file is a walking trial"
        )
    lateral: FloatArray = np.cross(forward, up).astype(float)
    return Progression(forward, up, lateral, locomotion, speed, method)


def _belt_velocity(
    trial: Trial, heels: list[str], up: FloatArray, facing: FloatArray
) -> FloatArray:
    """Median horizontal heel velocity in stance (heel low), averaged over heels (m/s).

    The median is taken per component in the body's (facing, lateral) basis, which rotates
    with the data, so the result does not depend on the file's axes.
    """
    side = np.cross(facing, up)
    basis = np.stack([facing, side])  # (2, 3)
    vels = []
    for heel in heels:
        x = trial.markers[heel]
        v = np.gradient(x, trial.time_s, axis=0) @ basis.T  # (n, 2)
        h = x @ up
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            low = np.isfinite(h) & np.isfinite(v).all(axis=1)
            low &= h < np.nanmin(h) + STANCE_HEIGHT_BAND_M
        if low.sum() >= 5:
            vels.append(np.median(v[low], axis=0) @ basis)
    out: FloatArray = np.mean(vels, axis=0) if vels else np.full(3, np.nan)
    return out


@dataclass(frozen=True, slots=True)
class SagittalAxes:
    """Lab unit vectors: ``forward`` (walking direction), ``up``; both ``(3,)``."""

    forward: FloatArray
    up: FloatArray


def sagittal_axes(trial: Trial, markerset: MarkerSet | None = None) -> SagittalAxes:
    """Vertical and walking direction from the markers, never from the file's axes.

    :func:`detect_progression` with ``markerset`` (default: the trial's preset); pelvis
    displacement overground, against the belt on a treadmill. Cached per trial for the
    presets (the detectors ask for it once per foot).
    """
    if markerset is None or PRESETS.get(markerset.name) is markerset:
        return _preset_axes(trial, None if markerset is None else markerset.name)
    progression = detect_progression(trial, markerset)
    return SagittalAxes(progression.forward, progression.up)


@functools.lru_cache(maxsize=8)
def _preset_axes(trial: Trial, preset: str | None) -> SagittalAxes:
    progression = detect_progression(trial, None if preset is None else PRESETS[preset])
    return SagittalAxes(progression.forward, progression.up)
