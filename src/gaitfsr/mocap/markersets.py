"""Marker sets: which labels are heel, toe, sacrum/pelvis and platform (docs/markersets.md).

Presets:

- ``plug-in-gait``: Vicon Plug-in-Gait (Davis et al. 1991 / Vicon PiG manual): ``LHEE``/
  ``RHEE`` heel, ``LTOE``/``RTOE`` on the second metatarsal head, pelvis ``LASI RASI LPSI
  RPSI`` (also ``LASIS``-style spellings), ``SACR`` when present.
- ``thesis-plates``: the thesis's rigid plates (§2.6, §3.3.2, §4.3.2): four markers on each
  foot plate (``LFH`` heel "H", ``LFA`` anterior "A", ``LFM`` medial "IM", ``LFL`` lateral;
  ``R...`` on the right), four on the sacral plate (``SAC1``-``SAC4``) and four on the
  platform (``PLT1``-``PLT4``). The toe point is a virtual landmark (Eq. 2.8), calibrated
  from a toe marker in a calibration frame (``LTOEV``/``RTOEV``) or given in the plate
  frame; the heel point likewise from ``LHEEV``/``RHEEV`` when present, else the plate's H
  marker; see :mod:`gaitfsr.mocap.rigid`.

A user TOML file (``--markers FILE.toml``) overrides any of these; see docs/markersets.md.
"""

from __future__ import annotations

import os
import tomllib
from dataclasses import dataclass, field, replace
from enum import Enum
from pathlib import Path
from typing import Any

from gaitfsr.errors import InputError
from gaitfsr.mocap.io.trial import Trial


class ToePointMethod(Enum):
    """How the toe point (the foot's anterior edge, glossary) is found.

    ``TOE_MARKER_OFFSET``: along the heel->TOE-marker line, at HEE + d / ratio, with the TOE
    marker at ``heel_to_toe_marker_ratio`` of the foot length (docs/markersets.md).
    ``FOOT_LENGTH``: along the same line at a user-given foot length from the heel marker.
    ``CALIBRATED``: a virtual point fixed in the foot cluster (Eq. 2.8).
    ``MARKER``: a marker already on the anterior edge.
    """

    TOE_MARKER_OFFSET = "toe-marker-offset"
    FOOT_LENGTH = "foot-length"
    CALIBRATED = "calibrated"
    MARKER = "marker"


#: Heel-to-first-MTP distance as a fraction of foot length: 70-79 % in 453 adult feet
#: ("Flexion location of the first metatarsophalangeal joint and the location of forefoot
#: bend in general purpose women's footwear"); we take the mid-range 0.74 for the second
#: metatarsal head under the PiG TOE marker. Documented in docs/markersets.md.
HEEL_TO_TOE_MARKER_RATIO = 0.74


@dataclass(frozen=True, slots=True)
class FootMarkers:
    """One foot's labels. ``heel``/``toe`` are alternatives (first found wins)."""

    heel: tuple[str, ...]
    toe: tuple[str, ...] = ()
    cluster: tuple[str, ...] = ()
    toe_calibration_marker: tuple[str, ...] = ()
    heel_calibration_marker: tuple[str, ...] = ()


@dataclass(frozen=True, slots=True)
class MarkerSet:
    """Roles of labels. Each role lists alternatives; :meth:`resolve` picks those present."""

    name: str
    left: FootMarkers
    right: FootMarkers
    sacrum: tuple[tuple[str, ...], ...] = ()
    pelvis: tuple[tuple[str, ...], ...] = ()
    platform: tuple[str, ...] = ()
    toe_point: ToePointMethod = ToePointMethod.TOE_MARKER_OFFSET
    heel_to_toe_marker_ratio: float = HEEL_TO_TOE_MARKER_RATIO
    foot_length_m: float | None = None
    source: str = ""
    extra: dict[str, Any] = field(default_factory=dict)

    def foot(self, side: str) -> FootMarkers:
        if side == "left":
            return self.left
        if side == "right":
            return self.right
        raise InputError(f"side must be 'left' or 'right', got {side!r}")


def pick(trial: Trial, names: tuple[str, ...], role: str, required: bool = True) -> str | None:
    """The first of ``names`` the trial has; InputError naming the role if none."""
    for name in names:
        if name in trial.markers:
            return name
    if required:
        raise InputError(
            f"{trial.path}: no {role} marker; looked for {', '.join(names) or '(none)'}. "
            "Map your labels with --markers FILE.toml (see docs/markersets.md)"
        )
    return None


def pick_group(trial: Trial, groups: tuple[tuple[str, ...], ...]) -> tuple[str, ...]:
    """Labels of every alternative group whose first present spelling exists."""
    out = []
    for alternatives in groups:
        name = pick(trial, alternatives, "", required=False)
        if name is not None:
            out.append(name)
    return tuple(out)


PLUG_IN_GAIT = MarkerSet(
    name="plug-in-gait",
    left=FootMarkers(heel=("LHEE", "LHEEL"), toe=("LTOE", "LMT2")),
    right=FootMarkers(heel=("RHEE", "RHEEL"), toe=("RTOE", "RMT2")),
    sacrum=(("SACR", "SACRUM"),),
    pelvis=(("LASI", "LASIS"), ("RASI", "RASIS"), ("LPSI", "LPSIS"), ("RPSI", "RPSIS")),
    toe_point=ToePointMethod.TOE_MARKER_OFFSET,
    source="Vicon Plug-in-Gait marker names (Davis et al. 1991)",
)

THESIS_PLATES = MarkerSet(
    name="thesis-plates",
    left=FootMarkers(
        heel=("LFH",),
        cluster=("LFH", "LFA", "LFM", "LFL"),
        toe_calibration_marker=("LTOEV",),
        heel_calibration_marker=("LHEEV",),
    ),
    right=FootMarkers(
        heel=("RFH",),
        cluster=("RFH", "RFA", "RFM", "RFL"),
        toe_calibration_marker=("RTOEV",),
        heel_calibration_marker=("RHEEV",),
    ),
    sacrum=(("SAC1",), ("SAC2",), ("SAC3",), ("SAC4",)),
    platform=("PLT1", "PLT2", "PLT3", "PLT4"),
    toe_point=ToePointMethod.CALIBRATED,
    source="thesis §2.6 Fig. 4, §3.3.2, §4.3.2 (plates: 4 per foot, 4 sacral, 4 platform)",
)

PRESETS: dict[str, MarkerSet] = {m.name: m for m in (PLUG_IN_GAIT, THESIS_PLATES)}


def detect_preset(trial: Trial) -> MarkerSet:
    """The preset whose heel markers the trial has (plates first, then Plug-in-Gait)."""
    for preset in (THESIS_PLATES, PLUG_IN_GAIT):
        if all(pick(trial, preset.foot(s).heel, "", False) for s in ("left", "right")):
            return preset
    raise InputError(
        f"{trial.path}: neither the thesis-plate labels (LFH/RFH ...) nor Plug-in-Gait heel "
        "markers (LHEE/RHEE) were found. Map your labels with --markers FILE.toml"
    )


def relabel(trial: Trial, markers: MarkerSet) -> Trial:
    """The trial with a user marker set's labels renamed to its base preset's names.

    The per-step pipeline recognizes the presets' labels; a user mapping (``--markers
    FILE.toml``) says which of the file's labels play those roles, so each found label is
    copied under the preset's first name for its role. Labels that are absent are left
    for the pipeline to report by role.
    """
    base = THESIS_PLATES if markers.toe_point.value == "calibrated" else PLUG_IN_GAIT
    renamed = dict(trial.markers)

    def copy(names: tuple[str, ...], target: tuple[str, ...]) -> None:
        found = pick(trial, names, "", required=False)
        if found is not None and target:
            renamed[target[0]] = trial.markers[found]

    for side in ("left", "right"):
        mine, theirs = markers.foot(side), base.foot(side)
        copy(mine.heel, theirs.heel)
        copy(mine.toe, theirs.toe)
        copy(mine.toe_calibration_marker, theirs.toe_calibration_marker)
        for ours, target in zip(mine.cluster, theirs.cluster, strict=False):
            copy((ours,), (target,))
    for groups, targets in ((markers.sacrum, base.sacrum), (markers.pelvis, base.pelvis)):
        for ours_alts, target_alts in zip(groups, targets, strict=False):
            copy(ours_alts, target_alts)
    platform_targets = THESIS_PLATES.platform
    for ours, target in zip(markers.platform, platform_targets, strict=False):
        copy((ours,), (target,))
    return replace(trial, markers=renamed)


def _names(value: Any, key: str, path: str) -> tuple[str, ...]:
    if isinstance(value, str):
        return (value,)
    if isinstance(value, list) and all(isinstance(v, str) for v in value):
        return tuple(value)
    raise InputError(f"{path}: {key} must be a label or a list of labels, got {value!r}")


def load_markerset(spec: str | os.PathLike[str]) -> MarkerSet:
    """A preset name (``plug-in-gait``, ``thesis-plates``) or a TOML mapping file.

    TOML keys (all optional except one heel per foot)::

        name = "my-lab"
        base = "plug-in-gait"            # start from a preset
        toe_point = "toe-marker-offset"  # | foot-length | calibrated | marker
        heel_to_toe_marker_ratio = 0.74
        foot_length_m = 0.26             # with toe_point = "foot-length"
        [left]
        heel = "LHEE"
        toe = "LTOE"
        cluster = ["LFH", "LFA", "LFM", "LFL"]
        toe_calibration_marker = "LTOEV"
        heel_calibration_marker = "LHEEV"
        [right]
        ...
        [com]
        sacrum = ["SACR"]
        pelvis = ["LASI", "RASI", "LPSI", "RPSI"]
        [platform]
        markers = ["PLT1", "PLT2", "PLT3", "PLT4"]
    """
    text = str(spec)
    if text in PRESETS:
        return PRESETS[text]
    path = Path(text)
    if not path.is_file():
        raise InputError(
            f"marker set {text!r} is neither a preset ({', '.join(PRESETS)}) nor a TOML file"
        )
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: not valid TOML ({exc}); see docs/markersets.md") from exc
    base = PRESETS.get(str(data.get("base", "plug-in-gait")))
    if base is None:
        raise InputError(f"{path}: base = {data.get('base')!r}; allowed {', '.join(PRESETS)}")
    known = {"name", "base", "toe_point", "heel_to_toe_marker_ratio", "foot_length_m"}
    unknown = set(data) - known - {"left", "right", "com", "platform"}
    if unknown:
        raise InputError(f"{path}: unknown keys {sorted(unknown)}; see docs/markersets.md")
    feet = {}
    for side in ("left", "right"):
        old = base.foot(side)
        table = data.get(side, {})
        if not isinstance(table, dict):
            raise InputError(f"{path}: [{side}] must be a table")
        feet[side] = FootMarkers(
            heel=_names(table["heel"], f"{side}.heel", str(path)) if "heel" in table else old.heel,
            toe=_names(table["toe"], f"{side}.toe", str(path)) if "toe" in table else old.toe,
            cluster=_names(table["cluster"], f"{side}.cluster", str(path))
            if "cluster" in table
            else old.cluster,
            toe_calibration_marker=_names(
                table["toe_calibration_marker"], f"{side}.toe_calibration_marker", str(path)
            )
            if "toe_calibration_marker" in table
            else old.toe_calibration_marker,
            heel_calibration_marker=_names(
                table["heel_calibration_marker"], f"{side}.heel_calibration_marker", str(path)
            )
            if "heel_calibration_marker" in table
            else old.heel_calibration_marker,
        )
    com = data.get("com", {})
    sacrum = (
        tuple((n,) for n in _names(com["sacrum"], "com.sacrum", str(path)))
        if "sacrum" in com
        else base.sacrum
    )
    pelvis = (
        tuple((n,) for n in _names(com["pelvis"], "com.pelvis", str(path)))
        if "pelvis" in com
        else base.pelvis
    )
    plat = data.get("platform", {})
    platform = (
        _names(plat["markers"], "platform.markers", str(path))
        if "markers" in plat
        else base.platform
    )
    try:
        method = ToePointMethod(data.get("toe_point", base.toe_point.value))
    except ValueError:
        allowed = ", ".join(m.value for m in ToePointMethod)
        raise InputError(
            f"{path}: toe_point = {data.get('toe_point')!r}; allowed {allowed}"
        ) from None
    ratio = float(data.get("heel_to_toe_marker_ratio", base.heel_to_toe_marker_ratio))
    if not 0.5 <= ratio <= 1.0:
        raise InputError(f"{path}: heel_to_toe_marker_ratio = {ratio}; allowed [0.5, 1]")
    foot_length = data.get("foot_length_m")
    if foot_length is not None and not 0.05 <= float(foot_length) <= 0.40:
        raise InputError(f"{path}: foot_length_m = {foot_length}; allowed [0.05, 0.40] m")
    if method is ToePointMethod.FOOT_LENGTH and foot_length is None:
        raise InputError(f"{path}: toe_point = 'foot-length' needs foot_length_m")
    return MarkerSet(
        name=str(data.get("name", path.stem)),
        left=feet["left"],
        right=feet["right"],
        sacrum=sacrum,
        pelvis=pelvis,
        platform=platform,
        toe_point=method,
        heel_to_toe_marker_ratio=ratio,
        foot_length_m=None if foot_length is None else float(foot_length),
        source=f"user mapping file {path}",
    )
