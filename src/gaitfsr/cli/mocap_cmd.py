"""``gaitfsr kinematics TRIAL --out FILE.csv``: per-frame COM, feet and platform."""

from __future__ import annotations

import argparse
import sys
from dataclasses import replace
from pathlib import Path

from rich.console import Console

from gaitfsr.cli.common import emit_json
from gaitfsr.cli.flags import add_body_overrides, add_json_flag, add_markers_flag
from gaitfsr.jsonio import require_writable
from gaitfsr.mocap.com import ComMethod
from gaitfsr.mocap.io.c3d import read_trial
from gaitfsr.mocap.io.trial import Subject, Trial
from gaitfsr.mocap.kinematics_table import kinematics_table
from gaitfsr.mocap.markersets import load_markerset


def register(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    p = sub.add_parser(
        "kinematics",
        help="per-frame COM, heel/toe points and platform motion of a trial (CSV)",
        description=(
            "Read a C3D or TRC trial, fill short marker gaps, low-pass (6 Hz), detect the "
            "walking direction and vertical, estimate the COM and the feet's heel and toe "
            "points, and write one CSV row per frame (columns in docs/mocap.md)."
        ),
        epilog="example: gaitfsr kinematics trial.c3d --out trial_kin.csv --json",
    )
    p.add_argument("trial", help="C3D or TRC file")
    p.add_argument("--out", required=True, help="CSV file to write")
    add_body_overrides(
        p, "body height, m (default: the file's)", "body mass, kg (default: the file's)"
    )
    add_markers_flag(
        p, "marker set: plug-in-gait | thesis-plates | FILE.toml (default: detected)", metavar=None
    )
    p.add_argument(
        "--com-method",
        choices=[m.value for m in ComMethod],
        default=None,
        help="COM estimate (default: segmental where the full body is marked, else proxy)",
    )
    add_json_flag(p)
    p.set_defaults(func=run_kinematics)


def subject_for(trial: Trial, height: float | None, mass: float | None) -> Subject:
    """The file's subject with --height/--mass applied, by assess's one rule
    (:func:`~gaitfsr.pipeline.assess.body_values`)."""
    # lazy: assess loads the report's plotting, which `gaitfsr --help` need not wait for
    from gaitfsr.pipeline.assess import body_values

    s = trial.subject
    h, m, _ = body_values(Path(trial.path), s.height_m, s.mass_kg, height, mass, NAMES)
    return replace(s, height_m=h, mass_kg=m)


#: How the body's range check names --height and --mass in this command's messages.
NAMES = ("--height", "--mass")


def run_kinematics(args: argparse.Namespace) -> int:
    out = require_writable(Path(args.out))  # before the trial is read and processed
    given = None
    if args.height is not None and args.mass is not None:
        # both given: the file's metadata is not used (checked once, by subject_for)
        given = Subject(height_m=args.height, mass_kg=args.mass)
    trial = read_trial(args.trial, subject=given)
    trial = replace(trial, subject=subject_for(trial, args.height, args.mass))
    ms = load_markerset(args.markers) if args.markers else None
    method = ComMethod(args.com_method) if args.com_method else None
    table = kinematics_table(trial, ms, method)
    existed = out.exists()
    table.write_csv(out)
    if existed:  # reruns rewrite their output, but never silently
        print(f"gaitfsr kinematics: warning: replaced {out}", file=sys.stderr)
    summary = {"trial": trial.path, "out": args.out, "rate_hz": trial.rate_hz, **table.summary()}
    if args.json:
        emit_json(summary)
    else:
        console = Console()
        prog = table.progression
        console.print(
            f"{trial.path}: {trial.n_frames} frames at {trial.rate_hz:g} Hz, "
            f"{prog.locomotion.value}, {prog.speed_m_s:.2f} m/s ({prog.method})"
        )
        console.print(f"COM: {table.com.method.value} ({table.com.source})")
        for f in table.feet:
            console.print(
                f"{f.side} foot: FL {f.foot_length_m:.3f} m ({f.foot_length_source}); {f.note}"
            )
        for iv in table.invalid:
            console.print(f"invalid {iv.name} {iv.start_s:.3f}-{iv.stop_s:.3f} s: {iv.reason}")
        console.print(f"wrote {args.out}")
    return 0
