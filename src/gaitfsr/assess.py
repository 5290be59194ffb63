"""``gaitfsr assess``: one recorded trial to steps.csv, summary.json and report.html.

Pipeline (thesis §3.4, §4.3-4.4):

1. read the trial (C3D or TRC, :func:`gaitfsr.mocap.c3d.read_trial`); height and mass
   come from the file's metadata, overridden by the caller's values; without either the
   trial is refused with an :class:`InputError` asking for them;
2. per-step COM states relative to the BOS (``mocap/steps.py``), each step with its
   perturbation condition (``mocap/platform.py``) and validity;
3. the FSR each step is tested against (:class:`FSRSpec`): the thesis's Table 2 model for
   the detected condition (its generic 1.8 m / 80 kg body), the subject's own FSR solved
   by collocation (its swings starting from the toe-off state measured in the trial,
   :class:`ToeOffChoice`, under the chosen formulation), or precomputed limits from a
   folder;
4. all measures (``measures/trial_measures.py``): Table 3 aggregates, b_min,avg,
   variability (or unavailable with the reason), FSR inclusion at toe-off;
5. the three output files, written only into ``out_dir``.
"""

from __future__ import annotations

import csv
import hashlib
import json
import math
import os
import re
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from enum import Enum
from pathlib import Path
from typing import TYPE_CHECKING, Any
from warnings import catch_warnings, simplefilter

import numpy as np
import numpy.typing as npt

from gaitfsr.errors import ComputationError, InputError, InputWarning
from gaitfsr.fsr.fit import fit_region_limit
from gaitfsr.fsr.limits import FSRLimits
from gaitfsr.fsr.problem import Limit
from gaitfsr.jsonio import atomic_write_text, require_writable, to_json
from gaitfsr.measures.states import PerturbationCondition, StepStates
from gaitfsr.measures.trial_measures import TrialMeasures
from gaitfsr.mocap.events import EventMethod
from gaitfsr.mocap.markersets import MarkerSet
from gaitfsr.mocap.toe_off_state import ToeOffWarning, measure_toe_off_state
from gaitfsr.mocap.trial import Event, Trial
from gaitfsr.model.anthropometry import require_plausible_height, require_plausible_mass
from gaitfsr.model.perturbation import Perturbation
from gaitfsr.model.toe_off import ToeOffState

if TYPE_CHECKING:
    from gaitfsr.cohort_run import ManifestRow
    from gaitfsr.fsr.problem import FSRFormulation

#: File types ``assess`` reads (lower-case suffixes).
TRIAL_SUFFIXES: tuple[str, ...] = (".c3d", ".trc")
#: The output files of one trial, in ``out_dir``.
OUTPUT_FILES: tuple[str, ...] = ("steps.csv", "summary.json", "report.html")
#: Version of summary.json's layout.
SUMMARY_SCHEMA = 1

FloatArray = npt.NDArray[np.float64]


class FSRChoice(Enum):
    """Where the FSR limits come from (``--fsr``)."""

    THESIS = "thesis"
    SUBJECT = "subject"
    DIRECTORY = "directory"


@dataclass(frozen=True, slots=True)
class FSRSpec:
    """``--fsr thesis|subject|DIR`` parsed: the choice and, for a folder, its path."""

    choice: FSRChoice
    directory: Path | None = None

    @classmethod
    def parse(cls, value: str | Path | FSRSpec) -> FSRSpec:
        if isinstance(value, FSRSpec):
            return value
        text = str(value).strip()
        if text.lower() == FSRChoice.THESIS.value:
            return cls(FSRChoice.THESIS)
        if text.lower() == FSRChoice.SUBJECT.value:
            return cls(FSRChoice.SUBJECT)
        folder = Path(text).expanduser()
        if folder.is_dir():
            return cls(FSRChoice.DIRECTORY, folder.resolve())
        raise InputError(
            f"--fsr {text!r}: give 'thesis' (the thesis's Table 2 limits), 'subject' (the "
            "subject's own FSR, computed and cached) or an existing folder of FSR results "
            "(from `gaitfsr fsr sweep --out DIR`)"
        )

    @property
    def label(self) -> str:
        if self.choice is FSRChoice.DIRECTORY:
            return f"folder {self.directory}"
        return str(self.choice.value)


class ToeOffChoice(Enum):
    """Where the subject FSR's toe-off state comes from (``--toe-off``)."""

    #: measured in the assessed trial(s) (``mocap/toe_off_state.py``); the formulation's
    #: default box when it cannot be (no leg markers, fewer than 3 toe-offs)
    MEASURED = "measured"
    #: the formulation's own default box
    DEFAULT = "default"

    @classmethod
    def parse(cls, value: str | ToeOffChoice) -> ToeOffChoice:
        if isinstance(value, ToeOffChoice):
            return value
        for member in cls:
            if member.value == str(value).strip().lower():
                return member
        raise InputError(
            f"--toe-off {value!r}: choose 'measured' (from the assessed trials) or 'default' "
            "(the formulation's own toe-off box)"
        )


def load_formulation_spec(spec: str | Path | FSRFormulation | None) -> FSRFormulation:
    """A formulation file's choices (``fsr/formulation_file.py``), the formulation given,
    or the default one."""
    from gaitfsr.fsr.problem import FSRFormulation  # lazy: fsr.problem loads CasADi

    if spec is None:
        return FSRFormulation()
    if isinstance(spec, FSRFormulation):
        return spec
    from gaitfsr.fsr.formulation_file import load_formulation

    return load_formulation(spec)


def formulation_with_toe_off(
    formulation: FSRFormulation, toe_off: ToeOffState | None
) -> FSRFormulation:
    """``formulation`` with its swings starting from ``toe_off`` (unchanged when None)."""
    return formulation if toe_off is None else formulation.with_(toe_off=toe_off)


def measure_trials_toe_off(
    trials: Sequence[Trial], events: Sequence[Sequence[Event] | None] | None = None
) -> tuple[ToeOffState | None, list[str]]:
    """One participant's toe-off state over ``trials`` and the warnings it gave (why the
    default box is kept, trials left out); never raises for a trial it cannot measure."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", ToeOffWarning)
        try:
            state = measure_toe_off_state(trials, events=events)
        except InputError as exc:
            names = ", ".join(Path(t.path).name for t in trials)
            return None, [
                f"toe-off state not measured in {names} ({exc}); the formulation's default "
                "toe-off box is kept"
            ]
    notes = [str(w.message) for w in caught if issubclass(w.category, ToeOffWarning)]
    return state, notes


def measure_files_toe_off(paths: Sequence[str | Path]) -> tuple[ToeOffState | None, list[str]]:
    """:func:`measure_trials_toe_off` over trial files (or folders of them), read as
    ``assess`` reads them (``gaitfsr fsr compute --toe-off-from``)."""
    from gaitfsr.mocap.c3d import read_trial

    files = [f for p in paths for f in find_trials(p)]
    return measure_trials_toe_off([read_trial(f) for f in files])


def find_trials(path: str | Path) -> tuple[Path, ...]:
    """The trial files at ``path``: the file itself, or a folder's C3D/TRC files (sorted).

    A missing path, a file of another type or a folder without trials is an
    :class:`InputError` saying what was looked for.
    """
    target = Path(path).expanduser()
    if not target.exists():
        raise InputError(f"trial {target}: no such file or folder; check the path")
    allowed = ", ".join(TRIAL_SUFFIXES)
    if target.is_dir():
        trials = sorted(
            p for p in target.iterdir() if p.is_file() and p.suffix.lower() in TRIAL_SUFFIXES
        )
        if not trials:
            raise InputError(
                f"folder {target} holds no trials (no {allowed} files); give a trial file "
                "or a folder that contains some"
            )
        return tuple(trials)
    if target.suffix.lower() not in TRIAL_SUFFIXES:
        raise InputError(f"trial {target}: unsupported file type {target.suffix!r}; use {allowed}")
    return (target,)


def body_values(
    path: Path,
    file_height_m: float | None,
    file_mass_kg: float | None,
    height_m: float | None,
    mass_kg: float | None,
) -> tuple[float, float, str]:
    """Height and mass to use (flags override the file), with where they came from.

    Missing both in the flags and in the file: :class:`InputError` asking for them.
    """
    height = height_m if height_m is not None else file_height_m
    mass = mass_kg if mass_kg is not None else file_mass_kg
    missing = []
    if height is None:
        missing.append(("height", "--height M"))
    if mass is None:
        missing.append(("mass", "--mass KG"))
    if missing:
        raise InputError(
            f"{path.name}: the file carries no subject {' or '.join(n for n, _ in missing)}; "
            f"give {' and '.join(f for _, f in missing)} (height in metres, mass in kg)"
        )
    assert height is not None and mass is not None
    h = require_plausible_height(height, "height (m)")
    m = require_plausible_mass(mass, "mass (kg)")
    sources = []
    sources.append("height from " + ("--height" if height_m is not None else "file"))
    sources.append("mass from " + ("--mass" if mass_kg is not None else "file"))
    return h, m, ", ".join(sources)


@dataclass(frozen=True, slots=True, eq=False)
class AssessmentResult:
    """One trial's assessment: the summary (as written to summary.json) and the files.

    ``summary`` holds JSON-ready values only (see ``docs/guide-assess.md`` for its keys);
    ``files`` maps ``steps``/``summary``/``report`` to the written paths (empty when no
    ``out_dir`` was given); ``replaced`` lists those that existed before and were
    overwritten (reruns rewrite their outputs; the command says which it replaced).
    """

    trial_path: Path
    summary: Mapping[str, Any]
    files: Mapping[str, Path] = field(default_factory=dict)
    replaced: tuple[Path, ...] = ()

    def to_dict(self) -> dict[str, Any]:
        return {**self.summary, "files": {k: str(v) for k, v in self.files.items()}}

    def text_summary(self) -> str:
        """A few lines for the terminal: the headline numbers and where the report is."""
        lines = [f"{self.trial_path.name}:"]
        for label, value in self.summary.get("headline", {}).items():
            lines.append(f"  {label}: {value}")
        for warning in self.summary.get("warnings", []):
            lines.append(f"  warning: {warning}")
        if "report" in self.files:
            lines.append(f"  report: {self.files['report']}")
        return "\n".join(lines)


#: steps.csv columns, in order (docs/guide-assess.md describes each).
STEP_COLUMNS: tuple[str, ...] = (
    "step",
    "stance_side",
    "toe_off_time_s",
    "heel_strike_time_s",
    "end_time_s",
    "perturbation_kind",
    "perturbation_frequency_hz",
    "perturbation_amplitude_m",
    "perturbation_amplitude_rad",
    "toe_off_x_nd",
    "toe_off_v_nd",
    "toe_off_inside_fsr",
    "gap_nd",
    "M_L",
    "M_U",
    "b_min_m",
    "valid",
    "reason",
)

#: Table 3's measures as shown to a reader: (key, label, thesis reference).
TABLE3_ROWS: tuple[tuple[str, str, str], ...] = (
    ("M_L_avg", "M_L,avg (mean distance to the lower ExFSR limit)", "Table 3, §4.3.1"),
    ("M_U_avg", "M_U,avg (mean distance to the upper ExFSR limit)", "Table 3, §4.3.1"),
    ("M_L_neg_pct", "M_L,neg (steps below the lower limit)", "Table 3"),
    ("M_U_neg_pct", "M_U,neg (steps above the upper limit)", "Table 3"),
    ("M_neg_pct", "M_neg (steps outside the ExFSR)", "Table 3"),
    ("toe_off_inside_pct", "Toe-off states inside the FSR", "§3.4"),
    ("b_min_avg_m", "b_min,avg (XCOM margin of stability)", "Eq. 4.1, Table 3"),
    ("b_min_avg_nd", "b_min,avg in foot lengths", "Eq. 4.1"),
    ("b_tau_avg_s", "b_tau at b_min (time to boundary)", "Eq. 2.11"),
    ("GCT_MAD_s", "GCT MAD (gait cycle time)", "Table 3"),
    ("GCT_nMAD_pct", "GCT nMAD%", "Table 3"),
    ("GCT_CV_pct", "GCT CV%", "§2.7.1"),
    ("SPP_MAD_pct", "SPP MAD (swing phase percentage)", "Table 3"),
    ("SPP_nMAD_pct", "SPP nMAD%", "Table 3"),
    ("SPP_CV_pct", "SPP CV%", "§2.7.1"),
)


def _finite_or_none(value: object) -> object:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def step_rows(states: StepStates, measures: TrialMeasures) -> list[dict[str, object]]:
    """One row per step (valid or not) for steps.csv: events, condition, toe-off state,
    FSR inclusion, M_L(n), M_U(n), b_min and validity with its reason."""
    by_index = {int(str(r["index"])): r for r in measures.steps}
    rows: list[dict[str, object]] = []
    for step in states.steps:
        m = by_index.get(step.index, {})
        x0, v0 = step.toe_off_state if step.x_nd.size else (math.nan, math.nan)
        valid = bool(m.get("valid", step.valid))
        rows.append(
            {
                "step": step.index,
                "stance_side": step.stance_side.value,
                "toe_off_time_s": step.toe_off_time_s,
                "heel_strike_time_s": step.heel_strike_time_s,
                "end_time_s": step.end_time_s,
                "perturbation_kind": step.condition.kind.value,
                "perturbation_frequency_hz": step.condition.frequency_hz,
                "perturbation_amplitude_m": step.condition.amplitude_m,
                "perturbation_amplitude_rad": step.condition.amplitude_rad,
                "toe_off_x_nd": x0,
                "toe_off_v_nd": v0,
                "toe_off_inside_fsr": m.get("toe_off_inside"),
                "gap_nd": step.gap_nd,
                "M_L": m.get("M_L", math.nan),
                "M_U": m.get("M_U", math.nan),
                "b_min_m": m.get("b_min_m", math.nan),
                "valid": valid,
                "reason": str(m.get("reason", step.reason)) if not valid else "",
            }
        )
    return rows


def write_steps_csv(rows: Sequence[Mapping[str, object]], path: Path) -> Path:
    """steps.csv: the columns of :data:`STEP_COLUMNS`; empty cells for unavailable values."""
    with path.open("w", newline="", encoding="utf-8") as handle:
        writer = csv.writer(handle)
        writer.writerow(STEP_COLUMNS)
        for row in rows:
            cells = []
            for name in STEP_COLUMNS:
                value = _finite_or_none(row.get(name))
                cells.append("" if value is None else value)
            writer.writerow(cells)
    return path


def _condition_counts(states: StepStates) -> list[dict[str, object]]:
    """The distinct perturbation conditions of the steps, most frequent first."""
    counts: dict[PerturbationCondition, int] = {}
    for step in states.steps:
        counts[step.condition] = counts.get(step.condition, 0) + 1
    ordered = sorted(counts.items(), key=lambda kv: -kv[1])
    return [{**c.to_dict(), "n_steps": n} for c, n in ordered]


_NUMBER = re.compile(r"[-+]?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?")


def condense_warnings(warnings: Sequence[str]) -> list[str]:
    """Warnings in order, repeats dropped, and those differing only in their numbers
    (e.g. the same range warning for many steps' slightly different frequencies) merged
    into the first one with a count, so a reader sees each problem once."""
    groups: dict[str, list[str]] = {}
    for text in warnings:
        groups.setdefault(_NUMBER.sub("#", text), [])
        if text not in groups[_NUMBER.sub("#", text)]:
            groups[_NUMBER.sub("#", text)].append(text)
    out = []
    for members in groups.values():
        extra = len(members) - 1
        out.append(members[0] + (f" (and {extra} more like it)" if extra else ""))
    return out


def build_summary(
    trial_path: Path,
    subject: Mapping[str, object],
    states: StepStates,
    measures: TrialMeasures,
    fsr: FSRSpec,
    perturbation: Mapping[str, object],
    warnings: Sequence[str] = (),
) -> dict[str, Any]:
    """summary.json's content (see docs/guide-assess.md for every key)."""
    all_measures = measures.to_dict()["measures"]
    assert isinstance(all_measures, dict)
    variability = {k: v for k, v in all_measures.items() if k.startswith(("GCT", "SPP"))}
    table3 = {k: v for k, v in all_measures.items() if k not in variability}
    invalid = [{"step": e.index, "reason": e.reason} for e in measures.excluded]
    every_warning = condense_warnings([*measures.warnings, *warnings])
    inclusion = all_measures.get("toe_off_inside_pct", {})
    headline = {}
    for key in ("M_L_avg", "M_U_avg", "M_neg_pct", "toe_off_inside_pct", "b_min_avg_m"):
        entry = all_measures.get(key, {})
        value = entry.get("value") if isinstance(entry, dict) else None
        unit = entry.get("unit", "") if isinstance(entry, dict) else ""
        headline[key] = (
            f"{value:.3g} {unit}".strip()
            if isinstance(value, float)
            else f"unavailable: {entry.get('reason', '') if isinstance(entry, dict) else ''}"
        )
    return {
        "schema_version": SUMMARY_SCHEMA,
        "trial": str(trial_path),
        "subject": dict(subject),
        "normalization": states.normalization.to_dict(),
        "leg_length_m": states.leg_length_m,
        "states_source": states.source,
        "fsr_source": {"choice": fsr.choice.value, "limits": measures.fsr_source},
        "perturbation": dict(perturbation),
        "n_steps": len(states.steps),
        "n_valid_steps": len(states.steps) - len(invalid),
        "measures": table3,
        "variability": variability,
        "toe_off_fsr_inclusion": inclusion,
        "invalid_steps": invalid,
        "warnings": every_warning,
        "headline": headline,
        "cohort_values": {
            **{k: _finite_or_none(v) for k, v in measures.flat().items()},
            "n_steps": len(states.steps),
            "n_valid_steps": len(states.steps) - len(invalid),
        },
    }


def _read(path: Path, height_m: float | None, mass_kg: float | None) -> tuple[Trial, str]:
    """Read the trial, then apply the flags over the file's subject metadata."""
    from gaitfsr.mocap.c3d import read_trial

    with catch_warnings():  # the reader's notes reach the summary's warnings instead
        simplefilter("ignore", InputWarning)
        trial = read_trial(path)
    height, mass, source = body_values(
        path, trial.subject.height_m, trial.subject.mass_kg, height_m, mass_kg
    )
    if (height, mass) != (trial.subject.height_m, trial.subject.mass_kg):
        trial = replace(trial, subject=replace(trial.subject, height_m=height, mass_kg=mass))
    empty = [name for name, xyz in trial.markers.items() if not np.isfinite(xyz).any()]
    if empty:
        # a label with no sample at all is as good as absent: dropping it lets the pipeline
        # fall back to the markers that exist (e.g. pelvis markers for an empty SACR)
        kept = {k: v for k, v in trial.markers.items() if k not in empty}
        trial = replace(trial, markers=kept)
        source += f"; {len(empty)} labels without any sample ignored ({', '.join(empty[:6])}"
        source += ", ...)" if len(empty) > 6 else ")"
    return trial, source


def relabel(trial: Trial, markers: MarkerSet) -> Trial:
    """The trial with a user marker set's labels renamed to its base preset's names.

    The per-step pipeline recognizes the presets' labels (``mocap/markersets.py``); a user
    mapping (``--markers FILE.toml``) says which of the file's labels play those roles,
    so each found label is copied under the preset's first name for its role. Labels
    that are absent are left for the pipeline to report by role.
    """
    from gaitfsr.mocap.markersets import PLUG_IN_GAIT, THESIS_PLATES, pick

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


@dataclass(frozen=True, slots=True, eq=False)
class PlatformRecord:
    """The platform's motion (when it has markers) and the whole trial's condition."""

    condition: PerturbationCondition
    time_s: FloatArray | None = None
    vertical_m: FloatArray | None = None
    pitch_rad: FloatArray | None = None
    note: str = ""


def _has_gait_events(trial: Trial) -> bool:
    """Whether the file's events include heel strikes and toe-offs of both feet."""
    kinds = {(e.side, e.event) for e in trial.events}
    return all(
        (side, ev) in kinds for side in ("left", "right") for ev in ("heel_strike", "toe_off")
    )


def platform_record(trial: Trial) -> PlatformRecord:
    """Whole-trial perturbation from the platform markers (``mocap/platform.py``)."""
    from gaitfsr.mocap.events import platform_cluster, sagittal_axes
    from gaitfsr.mocap.platform import characterize, platform_motion

    cluster = platform_cluster(trial)
    if cluster is None:
        return PlatformRecord(
            PerturbationCondition(),
            note="no platform markers: the trial is assessed as unperturbed walking",
        )
    axes = sagittal_axes(trial)
    motion = platform_motion(trial.time_s, cluster, axes.forward, axes.up)
    return PlatformRecord(characterize(motion), motion.time_s, motion.vertical_m, motion.pitch_rad)


def limits_resolver(
    spec: FSRSpec,
    trial: Trial,
    platform: PlatformRecord,
    strength: str,
    formulation: FSRFormulation | None = None,
    toe_off: ToeOffState | None = None,
    nlp_solver: str = "ipopt",
) -> tuple[Callable[[PerturbationCondition], FSRLimits], str]:
    """The FSR of a step's condition for the chosen source, and the source's name.

    ``thesis``: Table 2's model at each step's condition; a folder: the sweep results in
    it (``fsr/computed_source.py``) at each step's condition; ``subject``: the subject's
    own FSR at the whole trial's condition (one collocation solve, cached), under
    ``formulation`` with its swings starting from ``toe_off`` (None: the formulation's
    own toe-off box), each point solved by ``nlp_solver``.
    """
    from gaitfsr.fsr.tables import TABLE2_SOURCE
    from gaitfsr.measures.trial_measures import limits_for_condition

    if spec.choice is FSRChoice.SUBJECT:
        height, mass = trial.subject.height_m, trial.subject.mass_kg
        assert height is not None and mass is not None  # resolved by _read
        fixed = subject_limits(
            height, mass, strength, platform.condition, formulation, toe_off, nlp_solver
        )
        return (lambda _condition: fixed), fixed.source
    source = TABLE2_SOURCE if spec.choice is FSRChoice.THESIS else str(spec.directory)
    cache: dict[PerturbationCondition, FSRLimits] = {}

    def resolve(condition: PerturbationCondition) -> FSRLimits:
        if condition not in cache:
            cache[condition] = limits_for_condition(condition, source)
        return cache[condition]

    return resolve, source


#: Where ``--fsr subject`` keeps the FSRs it computed (override: $GAITFSR_CACHE_DIR).
CACHE_ENV = "GAITFSR_CACHE_DIR"
#: Bump when what a cached subject FSR means changes (grid, solver, fit, key layout).
SUBJECT_FSR_VERSION = "subject-fsr-3"


def _cache_dir() -> Path:
    configured = os.environ.get(CACHE_ENV)
    return Path(configured) if configured else Path.home() / ".cache" / "gaitfsr" / "subject-fsr"


def _perturbation_of(condition: PerturbationCondition) -> Perturbation:
    """The sinusoidal BOS motion of a detected condition (zero phase, as in Table 1)."""
    from gaitfsr.model.perturbation import NO_PERTURBATION, Axis, Sinusoid, sum_of_sinusoids

    parts = []
    if condition.amplitude_m > 0 and condition.frequency_hz > 0:
        parts.append(Sinusoid(Axis.VERTICAL, condition.amplitude_m, condition.frequency_hz))
    if condition.amplitude_rad > 0 and condition.frequency_hz > 0:
        parts.append(Sinusoid(Axis.PITCH, condition.amplitude_rad, condition.frequency_hz))
    return sum_of_sinusoids(parts) if parts else NO_PERTURBATION


def subject_fsr_key(
    body: dict[str, Any],
    perturbation: Perturbation,
    formulation: FSRFormulation,
    toe_off: ToeOffState | None,
    nlp_solver: str = "ipopt",
) -> dict[str, Any]:
    """What a cached subject FSR depends on: version, body, perturbation, every
    modelling choice of the formulation, the toe-off state its swings start from, and
    the NLP solver when it is not IPOPT (so that IPOPT's keys stay as they were)."""
    key = {
        "version": SUBJECT_FSR_VERSION,
        "body": body,
        "perturbation": perturbation.to_dict(),
        "formulation": formulation.to_dict(),
        "toe_off": None if toe_off is None else toe_off.to_dict(),
    }
    if nlp_solver != "ipopt":
        key["nlp_solver"] = nlp_solver
    return key


def subject_limits(
    height_m: float,
    mass_kg: float,
    strength: str,
    condition: PerturbationCondition,
    formulation: FSRFormulation | None = None,
    toe_off: ToeOffState | None = None,
    nlp_solver: str = "ipopt",
) -> FSRLimits:
    """The subject's own FSR (``--fsr subject``): collocation, fitted by Eq. 3.5, cached.

    The body is Winter's table scaled to the subject's height and mass with the given
    strength profile; the perturbation is the whole trial's detected condition (one FSR
    for every step); ``formulation`` (default: ``FSRFormulation()``) holds the modelling
    choices, and ``toe_off`` (a measured :class:`ToeOffState`) replaces its toe-off box;
    None keeps the formulation's own, and the result's warnings say so. ``nlp_solver``
    (:attr:`~gaitfsr.fsr.collocation.SolverOptions.nlp_solver`) solves each point. A
    cached result is reused when :func:`subject_fsr_key` (version, body, perturbation,
    formulation, toe-off state, solver) is unchanged.
    """
    from gaitfsr.fsr.collocation import SolverOptions
    from gaitfsr.fsr.limits import PolynomialLimit
    from gaitfsr.model.anthropometry import winter

    body = winter(height_m, mass_kg, strength)
    perturbation = _perturbation_of(condition)
    effective = formulation_with_toe_off(load_formulation_spec(formulation), toe_off)
    options = SolverOptions(nlp_solver=nlp_solver)  # an unknown name fails before any solve
    key_data = subject_fsr_key(body.to_dict(), perturbation, effective, toe_off, nlp_solver)
    key = hashlib.sha256(to_json(key_data).encode()).hexdigest()[:20]
    path = _cache_dir() / f"{key}.json"
    cached: dict[str, Any] | None = None
    if path.is_file():
        try:
            cached = json.loads(path.read_text(encoding="utf-8"))
        except ValueError:
            cached = None
    if cached is None:
        from gaitfsr.fsr.region import compute_fsr

        result = compute_fsr(body, perturbation, formulation=effective, solver=options)
        solved = {lim.value: result.solved(lim) for lim in (Limit.LOWER, Limit.UPPER)}
        missing = [name for name, (x, _) in solved.items() if x.size < 3]
        if missing:
            raise ComputationError(
                f"the subject's FSR could not be fitted: too few boundary points solved for "
                f"the {' and '.join(missing)} limit ({result.n_solved} of "
                f"{len(result.points)} points solved); use --fsr thesis"
            )
        # the points, not their fits, are kept: a change of the fit needs no new solves
        cached = {
            **key_data,
            "points": {
                name: [[float(a), float(b)] for a, b in zip(x, v, strict=True)]
                for name, (x, v) in solved.items()
            },
            "n_solved": result.n_solved,
            "n_points": len(result.points),
        }
        atomic_write_text(path, to_json(cached))
    source = f"subject FSR (collocation, {height_m:g} m, {mass_kg:g} kg, {strength}; {path})"
    lo, up = (
        fit_region_limit(lim, *np.asarray(cached["points"][lim.value], dtype=float).T).coefficients
        for lim in (Limit.LOWER, Limit.UPPER)
    )
    lower = PolynomialLimit(lo[0], lo[1], lo[2], source=source)
    upper = PolynomialLimit(up[0], up[1], up[2], source=source)
    note = (
        "subject FSR: the formulation's default toe-off box, not a measured toe-off state"
        if toe_off is None
        else f"subject FSR: toe-off state {toe_off.source}"
    )
    return FSRLimits(
        lower,
        upper,
        source,
        {"kind": condition.kind.value, "frequency_hz": condition.frequency_hz},
        (note, strength_note(height_m, strength)),
    )


#: Below this height a walker is most likely a child (Anderson et al. 2007 tested adults).
ADULT_HEIGHT_MIN_M = 1.5


def strength_note(height_m: float, strength: str) -> str:
    """What the subject FSR assumed about joint strength, said in its warnings."""
    text = (
        f"subject FSR: joint strength is Anderson et al. (2007)'s {strength} profile, "
        "scaled by body weight x height"
    )
    if height_m < ADULT_HEIGHT_MIN_M:
        text += (
            f"; at {height_m:g} m this is most likely a child, and Anderson et al. measured "
            "adults (18 years and over): a child's strength is assumed, not measured, so its "
            "FSR is as uncertain as that assumption"
        )
    return text


def steps_toe_offs(states: StepStates) -> tuple[Event, ...]:
    """The toe-offs that start the steps (the swing foot's, glossary), as events."""
    return tuple(
        Event(
            "left" if step.stance_side.value == "right" else "right",
            "toe_off",
            step.toe_off_time_s,
            "step",
        )
        for step in states.steps
    )


def assess_trial(
    path: str | Path,
    height_m: float | None = None,
    mass_kg: float | None = None,
    markers: str | Path | None = None,
    fsr: str | Path | FSRSpec = "thesis",
    out_dir: str | Path | None = None,
    events: EventMethod | str = EventMethod.AUTO,
    strength: str = "young-male",
    progress: Callable[[str], None] | None = None,
    formulation: str | Path | FSRFormulation | None = None,
    toe_off: str | ToeOffChoice | ToeOffState = ToeOffChoice.MEASURED,
    perturbation: PerturbationCondition | None = None,
    nlp_solver: str = "ipopt",
) -> AssessmentResult:
    """Assess one trial (see the module docstring); write the outputs when ``out_dir``.

    ``perturbation``: the trial's condition as the study names it (a cohort manifest's
    ``perturbation`` column); it replaces the one detected from platform markers for every
    step and the FSR source, and a platform that disagrees in kind is a warning.

    ``events``: how heel strikes and toe-offs are found (``mocap/events.py``; ``auto``
    uses force plates where they saw the event, kinematics elsewhere). ``strength``: the
    joint-strength profile of ``--fsr subject`` (Anderson et al. 2007 groups; the thesis's
    generic body is young-male). ``formulation`` (``--fsr subject`` only): a formulation
    file or an ``FSRFormulation``, default ``FSRFormulation()``. ``toe_off`` (``--fsr
    subject`` only): ``measured`` (at the toe-offs that start this trial's steps),
    ``default`` (the formulation's own box), or a :class:`ToeOffState` measured elsewhere
    (the cohort's per-participant state). ``nlp_solver`` (``--fsr subject`` only): the
    NLP solver of its boundary points, ``ipopt`` or ``fatrop`` (docs/fsr.md). ``progress``
    is called with the name of each stage as it starts.
    Raises :class:`InputError` for a bad path, missing height/mass, unknown markers or
    FSR folder; :class:`ComputationError` when a computation cannot be done.
    """
    from gaitfsr.mocap.markersets import load_markerset

    def stage(name: str) -> None:
        if progress is not None:
            progress(name)

    trials = find_trials(path)
    if Path(path).is_dir():
        raise InputError(
            f"{path} is a folder of {len(trials)} trials; assess_trial takes one trial file "
            "(the `gaitfsr assess` command takes folders)"
        )
    trial_path = trials[0]
    spec = FSRSpec.parse(fsr)
    method = EventMethod.parse(events)
    toe_off_choice = toe_off if isinstance(toe_off, ToeOffState) else ToeOffChoice.parse(toe_off)
    if formulation is not None and spec.choice is not FSRChoice.SUBJECT:
        raise InputError(
            f"--formulation applies to the subject's own FSR (--fsr subject); --fsr "
            f"{spec.label} uses precomputed limits"
        )
    form = load_formulation_spec(formulation) if spec.choice is FSRChoice.SUBJECT else None
    # checked before the (slower) read, so a typo fails at once
    if height_m is not None:
        require_plausible_height(height_m, "--height (m)")
    if mass_kg is not None:
        require_plausible_mass(mass_kg, "--mass (kg)")
    mset = load_markerset(markers) if markers is not None else None
    target = Path(out_dir) if out_dir is not None else None
    if target is not None:
        require_writable(target, "--out", folder=True)

    from gaitfsr.measures.trial_measures import compute_trial_measures
    from gaitfsr.mocap.steps import step_states

    stage("read")
    trial, body_source = _read(trial_path, height_m, mass_kg)
    if mset is not None:
        trial = relabel(trial, mset)
    stage("steps")
    foot_length = mset.foot_length_m if mset is not None else None
    warnings: list[str] = list(trial.notes)  # what the reader believed, and why
    try:
        states = step_states(
            trial, method=method, height_m=trial.subject.height_m, foot_length_m=foot_length
        )
    except InputError as exc:
        if not _has_gait_events(trial):
            raise InputError(f"{trial_path.name}: {exc}") from exc
        # detection impossible (e.g. a marker it needs is missing), but the file carries
        # its own heel-strike and toe-off events: use those, and say so
        warnings.append(
            f"{method.value} event detection failed ({exc}); the file's own events were used"
        )
        states = step_states(
            trial,
            events=trial.events,
            height_m=trial.subject.height_m,
            foot_length_m=foot_length,
        )
    platform = platform_record(trial)
    detected = platform.condition
    if perturbation is not None:
        states = replace(
            states, steps=tuple(replace(st, condition=perturbation) for st in states.steps)
        )
        if platform.time_s is not None and detected.kind is not perturbation.kind:
            warnings.append(
                f"the platform markers show a {detected.kind.value} perturbation, the "
                f"study names {perturbation.kind.value}: the named one was used"
            )
        platform = replace(platform, condition=perturbation, note="")
    stage("measures")
    state: ToeOffState | None = None
    if spec.choice is FSRChoice.SUBJECT:
        if isinstance(toe_off_choice, ToeOffState):
            state = toe_off_choice
        elif toe_off_choice is ToeOffChoice.MEASURED:
            state, notes = measure_trials_toe_off([trial], events=[steps_toe_offs(states)])
            warnings.extend(notes)
    limits_of, source_name = limits_resolver(
        spec, trial, platform, strength, form, state, nlp_solver
    )
    measures = compute_trial_measures(states, limits=limits_of)
    measures = replace(measures, fsr_source=source_name)
    if platform.note:
        warnings.append(platform.note)
    subject = {
        "height_m": trial.subject.height_m,
        "mass_kg": trial.subject.mass_kg,
        "leg_length_m": states.leg_length_m,
        "source": body_source,
        "markers": mset.name if mset is not None else "detected preset",
    }
    if perturbation is not None:
        how = "named by the study (cohort manifest column 'perturbation')"
    elif platform.time_s is not None:
        how = "platform markers, dominant sinusoid (mocap/platform.py)"
    else:
        how = "none: no platform markers"
    found = {
        **platform.condition.to_dict(),
        "method": how,
        "per_step": _condition_counts(states),
    }
    if perturbation is not None and platform.time_s is not None:
        found["detected"] = detected.to_dict()
    summary = build_summary(trial_path, subject, states, measures, spec, found, warnings)
    if spec.choice is FSRChoice.SUBJECT:
        summary["fsr_source"]["toe_off"] = (
            state.to_dict()
            if state is not None
            else {"source": "the formulation's default toe-off box"}
        )
        summary["fsr_source"]["nlp_solver"] = nlp_solver
    rows = step_rows(states, measures)
    files: dict[str, Path] = {}
    replaced: tuple[Path, ...] = ()
    if target is not None:
        stage("report")
        replaced = tuple(target / n for n in OUTPUT_FILES if (target / n).exists())
        target.mkdir(parents=True, exist_ok=True)
        files["steps"] = write_steps_csv(rows, target / "steps.csv")
        files["summary"] = target / "summary.json"
        files["summary"].write_text(to_json(summary) + "\n", encoding="utf-8")
        files["report"] = write_assessment_report(
            target / "report.html", summary, rows, states, limits_of, platform
        )
    return AssessmentResult(trial_path, summary, files, replaced)


def write_assessment_report(
    path: Path,
    summary: Mapping[str, Any],
    rows: Sequence[Mapping[str, Any]],
    states: StepStates,
    limits_of: Callable[[PerturbationCondition], FSRLimits],
    platform: PlatformRecord,
) -> Path:
    """report.html with every figure the data allow; a figure that cannot be drawn is
    replaced by a note saying why (never silently missing)."""
    from gaitfsr.report.assess_figures import ReportInputs, report_figures
    from gaitfsr.report.html import assessment_report, write_report

    figures, notes = report_figures(
        ReportInputs(
            rows,
            states,
            limits_of,
            platform.condition,
            platform.time_s,
            platform.vertical_m,
            platform.pitch_rad,
        )
    )
    return write_report(assessment_report(summary, rows, figures, notes), path)


def assess_for_cohort(
    row: ManifestRow,
    trial_dir: Path,
    fsr: FSRSpec,
    formulation: FSRFormulation | None = None,
    toe_off: ToeOffChoice = ToeOffChoice.MEASURED,
    toe_off_states: Mapping[str, ToeOffState | None] | None = None,
    nlp_solver: str = "ipopt",
) -> dict[str, Any]:
    """The cohort runner's per-trial function: assess into ``trial_dir``, return scalars.

    Module-level (picklable) so worker processes can run it; the returned values are the
    summary's flat ``cohort_values`` (one column each in cohort.csv). ``toe_off_states``:
    each participant's pooled toe-off state (None: the default box), used when ``toe_off``
    is ``measured``; a participant not in it is measured from this trial alone.
    """
    choice: ToeOffChoice | ToeOffState = toe_off
    if toe_off is ToeOffChoice.MEASURED and toe_off_states and row.participant in toe_off_states:
        pooled = toe_off_states[row.participant]
        choice = pooled if pooled is not None else ToeOffChoice.DEFAULT
    result = assess_trial(
        row.trial,
        height_m=row.height_m,
        mass_kg=row.mass_kg,
        fsr=fsr,
        out_dir=trial_dir,
        formulation=formulation if fsr.choice is FSRChoice.SUBJECT else None,
        toe_off=choice,
        perturbation=row.perturbation,
        nlp_solver=nlp_solver,
    )
    return dict(result.summary.get("cohort_values", {}))
