"""Whole-body centre of mass (COM) from markers: a pelvis/sacrum proxy and a segmental
estimate (docs/mocap.md lists every parameter with its source).

**Proxy** (thesis §2.6, ref. [57]): the centroid of the sacral-plate markers (or of the
four pelvis markers ASIS/PSIS, or the single SACR marker) "translated by a margin inside
the body". The margin is a :class:`ProxyOffset`: forward (along the direction of
progression) and vertical components as fractions of body height. The thesis does not
give its value; ours are measured against the full-body Plug-in-Gait ``CentreOfMass`` of
one recording (``walkNorm_NP1001a16.c3d``, see :data:`PROXY_OFFSETS`) and checked on the
others (tests/mocap/test_com.py).

**Segmental**: Winter (2009) Table 4.1 segment masses and COM locations on the
segments' proximal -> distal lines (14 segments: head-neck, trunk, upper arms, forearms,
hands, thighs, shanks, feet), joint centres from Plug-in-Gait markers; hip joint centres
by the Harrington et al. (2007, J Biomech 40:595) regression on pelvis width and depth.
Frames where a needed marker is missing are NaN, never filled in here.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

import numpy as np

from gaitfsr.errors import InputError
from gaitfsr.mocap.frames import Progression
from gaitfsr.mocap.io.trial import Trial
from gaitfsr.mocap.markersets import MarkerSet, pick_group
from gaitfsr.mocap.rigid import cluster_frames
from gaitfsr.types import FloatArray


class ComMethod(Enum):
    SACRAL_PLATE = "sacral-plate"
    PELVIS_MARKERS = "pelvis-markers"
    SACRUM_MARKER = "sacrum-marker"
    SEGMENTAL = "segmental"


@dataclass(frozen=True, slots=True)
class ProxyOffset:
    """COM minus marker centroid, as fractions of body height: ``forward`` along the
    direction of progression, ``vertical`` up. ``source`` names where the numbers come from."""

    forward_fraction_of_height: float
    vertical_fraction_of_height: float
    source: str


#: Measured on walkNorm_NP1001a16.c3d: mean of (Plug-in-Gait CentreOfMass - centroid),
#: over the trial, divided by the subject's height (1.28 m). Sacral plate: the thesis's
#: plate sits on the sacrum like SACR, so it shares SACR's offset.
PROXY_OFFSETS: dict[ComMethod, ProxyOffset] = {
    ComMethod.PELVIS_MARKERS: ProxyOffset(
        0.0127, 0.0136, "PiG CentreOfMass - ASIS/PSIS centroid, walkNorm_NP1001a16.c3d"
    ),
    ComMethod.SACRUM_MARKER: ProxyOffset(
        0.0624, 0.0010, "PiG CentreOfMass - SACR, walkNorm_NP1001a16.c3d"
    ),
    ComMethod.SACRAL_PLATE: ProxyOffset(
        0.0624, 0.0010, "as SACR (plate over the sacrum), walkNorm_NP1001a16.c3d"
    ),
}


@dataclass(frozen=True, slots=True, eq=False)
class ComEstimate:
    """COM trajectory (n, 3) in lab coordinates, metres; NaN where it cannot be formed."""

    position_m: FloatArray
    method: ComMethod
    markers: tuple[str, ...]
    source: str


def _centroid(trial: Trial, names: tuple[str, ...]) -> FloatArray:
    stack = np.stack([trial.markers[n] for n in names])
    out: FloatArray = stack.mean(axis=0)  # NaN if any is missing: nothing fabricated
    return out


def com_proxy(
    trial: Trial,
    markerset: MarkerSet,
    progression: Progression,
    method: ComMethod | None = None,
    offset: ProxyOffset | None = None,
) -> ComEstimate:
    """Marker-centroid COM + offset (thesis §2.6). ``method`` None picks, in order, the
    sacral plate (>= 3 sacrum markers), the four pelvis markers, the single sacrum marker."""
    sacrum = pick_group(trial, markerset.sacrum)
    pelvis = pick_group(trial, markerset.pelvis)
    if method is None:
        if len(sacrum) >= 3:
            method = ComMethod.SACRAL_PLATE
        elif len(pelvis) == 4:
            method = ComMethod.PELVIS_MARKERS
        elif len(sacrum) >= 1:
            method = ComMethod.SACRUM_MARKER
        else:
            raise InputError(
                f"{trial.path}: no sacral plate, four pelvis markers or sacrum marker for "
                "the COM; map them with --markers FILE.toml ([com] sacrum / pelvis)"
            )
    names = {
        ComMethod.SACRAL_PLATE: sacrum,
        ComMethod.PELVIS_MARKERS: pelvis,
        ComMethod.SACRUM_MARKER: sacrum[:1],
    }.get(method, ())
    needed = {ComMethod.SACRAL_PLATE: 3, ComMethod.PELVIS_MARKERS: 4, ComMethod.SACRUM_MARKER: 1}
    if method not in needed or len(names) < needed[method]:
        raise InputError(
            f"{trial.path}: COM method {method.value!r} needs {needed.get(method, '?')} "
            f"markers, found {list(names)}; map them with --markers FILE.toml"
        )
    height = trial.subject.height_m
    if height is None:
        raise InputError(
            f"{trial.path}: body height is unknown (no PROCESSING:Height); give --height"
        )
    off = offset if offset is not None else PROXY_OFFSETS[method]
    shift = height * (
        off.forward_fraction_of_height * progression.forward
        + off.vertical_fraction_of_height * progression.up
    )
    if method is ComMethod.SACRAL_PLATE:
        # the plate is rigid: its centroid is a virtual point of the cluster (Eq. 2.8), so
        # one missing marker of four does not move it (rigid.py)
        stack = np.stack([trial.markers[n] for n in names], axis=1)
        frames = cluster_frames(stack, name=f"{trial.path}: sacral plate")
        centre = frames.to_lab(frames.reference_local_m.mean(axis=0))
    else:
        centre = _centroid(trial, names)
    return ComEstimate(centre + shift, method, names, off.source)


# --------------------------------------------------------------------------- segmental


@dataclass(frozen=True, slots=True)
class SegmentRow:
    """Winter (2009) Table 4.1: mass fraction of body mass, COM fraction of the
    proximal -> distal length."""

    mass_fraction: float
    com_from_proximal: float


#: Winter (2009) Table 4.1 (head-neck COM at the ear canal: taken at the head markers'
#: centroid; trunk: greater trochanter -> glenohumeral joint; foot: ankle -> MT II head).
WINTER_SEGMENTS: dict[str, SegmentRow] = {
    "hand": SegmentRow(0.006, 0.506),
    "forearm": SegmentRow(0.016, 0.430),
    "upper_arm": SegmentRow(0.028, 0.436),
    "foot": SegmentRow(0.0145, 0.50),
    "shank": SegmentRow(0.0465, 0.433),
    "thigh": SegmentRow(0.100, 0.433),
    "head_neck": SegmentRow(0.081, 1.0),
    "trunk": SegmentRow(0.497, 0.50),
}

#: Harrington et al. (2007) hip joint centre in the pelvis frame (x anterior, y up,
#: z lateral), from pelvis depth PD (mid-ASIS to mid-PSIS) and width PW (ASIS to ASIS),
#: metres: x = -0.24 PD - 0.0099, y = -0.30 PW - 0.0109, z = 0.33 PW + 0.0073.
HARRINGTON = (-0.24, -0.0099, -0.30, -0.0109, 0.33, 0.0073)

_ALIASES: dict[str, tuple[str, ...]] = {
    "ASI": ("ASI", "ASIS"),
    "PSI": ("PSI", "PSIS"),
    "KNE": ("KNE", "LEK"),
    "KNM": ("KNEin", "MEK", "KNM", "KNEM"),
    "ANK": ("ANK", "LM"),
    "ANM": ("ANKin", "ANKM", "MM"),
    "TOE": ("TOE", "MT2"),
    "SHO": ("SHO",),
    "ELB": ("ELB",),
    "WRA": ("WRA",),
    "WRB": ("WRB",),
    "FIN": ("FIN",),
}
_HEAD = ("LFHD", "RFHD", "LBHD", "RBHD")


def _find(trial: Trial, side: str, key: str) -> str | None:
    for suffix in _ALIASES[key]:
        name = side + suffix
        if name in trial.markers:
            return name
    return None


def _mid(trial: Trial, side: str, lateral: str, medial: str) -> FloatArray | None:
    lat = _find(trial, side, lateral)
    if lat is None:
        return None
    med = _find(trial, side, medial)
    if med is None:
        return trial.markers[lat]
    out: FloatArray = 0.5 * (trial.markers[lat] + trial.markers[med])
    return out


def hip_joint_centres(trial: Trial) -> tuple[FloatArray, FloatArray]:
    """Left and right hip joint centres (n, 3) by the Harrington et al. (2007) regression."""
    names = {}
    for side in "LR":
        for key in ("ASI", "PSI"):
            found = _find(trial, side, key)
            if found is None:
                raise InputError(
                    f"{trial.path}: marker {side}{key} (or {side}{key}S) is needed for the "
                    "hip joint centres"
                )
            names[side + key] = found
    lasi, rasi = trial.markers[names["LASI"]], trial.markers[names["RASI"]]
    mid_asis = 0.5 * (lasi + rasi)
    mid_psis = 0.5 * (trial.markers[names["LPSI"]] + trial.markers[names["RPSI"]])
    z = rasi - lasi  # to the right
    pw = np.linalg.norm(z, axis=1)
    z = z / pw[:, None]
    x = mid_asis - mid_psis
    x = x - np.sum(x * z, axis=1)[:, None] * z
    pd = np.linalg.norm(mid_asis - mid_psis, axis=1)
    x = x / np.linalg.norm(x, axis=1)[:, None]
    y = np.cross(z, x)
    ax, bx, ay, by, az, bz = HARRINGTON
    cx = ax * pd + bx
    cy = ay * pw + by
    cz = az * pw + bz
    right = mid_asis + cx[:, None] * x + cy[:, None] * y + cz[:, None] * z
    left = mid_asis + cx[:, None] * x + cy[:, None] * y - cz[:, None] * z
    return left, right


def segmental_com(trial: Trial) -> ComEstimate:
    """Whole-body COM from full-body Plug-in-Gait markers (Winter 2009 Table 4.1).

    InputError naming the missing markers when the file does not have a full body.
    """
    missing = [h for h in _HEAD if h not in trial.markers]
    for side in "LR":
        for key in ("KNE", "ANK", "TOE", "SHO", "ELB", "WRA", "WRB", "FIN"):
            if _find(trial, side, key) is None:
                missing.append(side + key)
    if missing:
        raise InputError(
            f"{trial.path}: the segmental COM needs full-body Plug-in-Gait markers; missing "
            f"{', '.join(missing)}. Use the pelvis/sacrum proxy instead"
        )
    hips = dict(zip("LR", hip_joint_centres(trial), strict=True))
    w = WINTER_SEGMENTS
    total = np.zeros((trial.n_frames, 3))
    mass = 0.0

    def add(row: SegmentRow, proximal: FloatArray, distal: FloatArray) -> None:
        nonlocal total, mass
        total = total + row.mass_fraction * (proximal + row.com_from_proximal * (distal - proximal))
        mass += row.mass_fraction

    m = trial.markers
    shoulders = {}
    for side in "LR":
        knee = _mid(trial, side, "KNE", "KNM")
        ankle = _mid(trial, side, "ANK", "ANM")
        assert knee is not None and ankle is not None
        toe = m[str(_find(trial, side, "TOE"))]
        sho = m[side + "SHO"]
        elb = m[side + "ELB"]
        wrist = 0.5 * (m[side + "WRA"] + m[side + "WRB"])
        fin = m[side + "FIN"]
        shoulders[side] = sho
        add(w["thigh"], hips[side], knee)
        add(w["shank"], knee, ankle)
        add(w["foot"], ankle, toe)
        add(w["upper_arm"], sho, elb)
        add(w["forearm"], elb, wrist)
        add(w["hand"], wrist, fin)
    head = _centroid(trial, _HEAD)
    add(w["head_neck"], head, head)
    add(w["trunk"], 0.5 * (hips["L"] + hips["R"]), 0.5 * (shoulders["L"] + shoulders["R"]))
    return ComEstimate(
        position_m=total / mass,
        method=ComMethod.SEGMENTAL,
        markers=(),
        source="Winter 2009 Table 4.1; hip centres Harrington et al. 2007",
    )


def estimate_com(
    trial: Trial,
    markerset: MarkerSet,
    progression: Progression,
    method: ComMethod | None = None,
) -> ComEstimate:
    """The segmental COM where the full body is marked (and ``method`` is None or
    SEGMENTAL), else the proxy."""
    if method in (None, ComMethod.SEGMENTAL):
        try:
            return segmental_com(trial)
        except InputError:
            if method is ComMethod.SEGMENTAL:
                raise
    return com_proxy(trial, markerset, progression, method)
