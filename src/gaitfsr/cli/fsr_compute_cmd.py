"""``gaitfsr fsr compute``: the FSR of a body under a BOS perturbation (thesis §3.3.1).

Exit codes: 0 when at least one point solved, 2 for bad input, 3 when none solved.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import sys
from pathlib import Path
from typing import Any

import numpy as np

from gaitfsr.cli.common import add_body_options, add_json_flag, emit_json, parse_range
from gaitfsr.errors import EXIT_COMPUTATION_FAILED, EXIT_OK, InputError, Interrupted
from gaitfsr.model.anthropometry import winter
from gaitfsr.model.perturbation import (
    NO_PERTURBATION,
    Axis,
    Perturbation,
    Sinusoid,
    recorded,
)

PERTURBATION_CHOICES = ("none", "vertical", "rotation", "combined", "file")

EXAMPLES = """examples:
  gaitfsr fsr compute --perturbation rotation --frequency-hz 1 --amplitude-deg 5 \\
      --height 1.7 --mass 65 --out fsr.json
  gaitfsr fsr compute --formulation lab.toml --positions=-2:-1:5 --json
  gaitfsr fsr compute --height 1.68 --mass 60 --toe-off-from S07/walk*.c3d --out s07.json

lab.toml (any FSRFormulation field; docs/fsr.md lists them with their sources):
  friction_coefficient = 0.8
  [toe_off]   # your measured toe-off: right ankle, knee, hip, left hip, knee, ankle
  joint_angles_deg = [-2.0, 12.0, 20.0, -8.0, 38.0, -12.0]
  angle_tolerance_deg = [inf, 5, 5, 5, 5, 8]
  joint_rates_rad_s = [0.0, 1.0, -1.1, 2.4, 4.7, -4.5]
  rate_tolerance_rad_s = [inf, 0.8, 0.8, 0.8, 1.0, 1.2]
  source = "lab S07, mean of 12 toe-offs"
"""


def register(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    p = sub.add_parser(
        "compute",
        help="compute the FSR limits by direct collocation (thesis Eq. 3.3-3.5)",
        description=(
            "Solve the lower (backward) and upper (forward) FSR limit at each position "
            "x_nd (foot lengths from the stance toe) and fit Eq. 3.5 to each limit."
        ),
        epilog=EXAMPLES,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--perturbation", default="none", help="|".join(PERTURBATION_CHOICES))
    p.add_argument("--frequency-hz", type=float, default=None, help="sinusoid frequency, Hz")
    p.add_argument("--amplitude-m", type=float, default=None, help="vertical amplitude, m")
    p.add_argument("--amplitude-deg", type=float, default=None, help="rotation amplitude, deg")
    p.add_argument("--phase-deg", type=float, default=0.0, help="sinusoid phase, deg")
    p.add_argument(
        "--perturbation-file",
        default=None,
        help="CSV recorded track (columns time_s, vertical_m, pitch_rad) or JSON sum of "
        'sinusoids {"sinusoids": [{"axis", "amplitude", "frequency_hz", "phase_rad"}]}',
    )
    add_body_options(p)
    p.add_argument(
        "--positions",
        default="-2.25:0:10",
        help="x_nd grid START:STOP:COUNT, both ends included (default -2.25:0:10)",
    )
    p.add_argument("--limits", default="lower,upper", help="lower, upper or lower,upper")
    p.add_argument(
        "--no-refine",
        action="store_true",
        help="collocation: do not re-solve points that look like poorer local optima "
        "than their neighbours",
    )
    p.add_argument(
        "--no-seed-anchors",
        action="store_true",
        help="collocation, under a perturbation: solve each limit's first point from the "
        "guesses only, not also from the unperturbed solution there",
    )
    p.add_argument("--mesh", type=int, default=None, help="collocation intervals (default 20)")
    p.add_argument(
        "--workers",
        type=int,
        default=None,
        help="collocation: processes, one limit each (default: every core, at most 2; "
        "1 solves both limits in this process; the answers are the same)",
    )
    p.add_argument(
        "--toe-reaction",
        default=None,
        help="hard (default): compressive stance-toe reaction as a constraint; soft: the "
        "thesis's penalty (overrides the --formulation file's)",
    )
    p.add_argument(
        "--formulation",
        default=None,
        metavar="FILE",
        help="modelling choices (TOML or JSON; FSRFormulation's fields, e.g. your own "
        "toe-off posture; or a result JSON to repeat its choices): docs/fsr.md",
    )
    p.add_argument(
        "--toe-off-from",
        nargs="+",
        default=None,
        metavar="TRIAL",
        help="start the swings from the toe-off state measured in these trials (C3D/TRC "
        "files or folders, one participant, Plug-in-Gait leg markers): joint angles and "
        "rates at each contralateral toe-off, box mean +/- 2 SD with floors of 3 deg and "
        "0.5 rad/s, the stance ankle free (docs/mocap.md). Replaces the formulation's "
        "toe-off box (--formulation's or the default); with fewer than 3 toe-offs or no "
        "leg markers that box is kept and a warning says so",
    )
    p.add_argument(
        "--solver",
        choices=("collocation", "evolutionary"),
        default="collocation",
        help="collocation (default) or evolutionary: the thesis's GA on forward simulation "
        "(fsr/evolutionary.py; slow, for comparison)",
    )
    p.add_argument("--out", default=None, help="write the result to FILE (.json or .npz)")
    add_json_flag(p)
    p.set_defaults(func=run)


def _need(value: float | None, flag: str, kind: str) -> float:
    if value is None:
        raise InputError(f"--perturbation {kind} needs {flag}")
    if not math.isfinite(value):
        raise InputError(f"{flag} must be finite, got {value!r}")
    return float(value)


def perturbation_from_args(args: argparse.Namespace) -> Perturbation:
    """Build the BOS perturbation from the flags (amplitudes: m, deg at the CLI)."""
    kind = str(args.perturbation).strip().lower()
    if kind not in PERTURBATION_CHOICES:
        raise InputError(
            f"--perturbation {args.perturbation!r} unknown; choose one of "
            + ", ".join(PERTURBATION_CHOICES)
        )
    if kind == "none":
        return NO_PERTURBATION
    if kind == "file":
        if not args.perturbation_file:
            raise InputError("--perturbation file needs --perturbation-file FILE")
        return perturbation_from_file(Path(args.perturbation_file))
    phase = math.radians(float(args.phase_deg))
    freq = _need(args.frequency_hz, "--frequency-hz", kind)
    parts = []
    if kind in ("vertical", "combined"):
        parts.append(
            Sinusoid(Axis.VERTICAL, _need(args.amplitude_m, "--amplitude-m", kind), freq, phase)
        )
    if kind in ("rotation", "combined"):
        amp = math.radians(_need(args.amplitude_deg, "--amplitude-deg", kind))
        parts.append(Sinusoid(Axis.PITCH, amp, freq, phase))
    return Perturbation(tuple(parts))


def perturbation_from_file(path: Path) -> Perturbation:
    """A recorded track (CSV) or a sum of sinusoids (JSON)."""
    if not path.is_file():
        raise InputError(f"--perturbation-file {str(path)!r} does not exist")
    if path.suffix.lower() == ".json":
        try:
            data = json.loads(path.read_text())
            parts = tuple(
                Sinusoid(
                    Axis(str(s["axis"])),
                    float(s["amplitude"]),
                    float(s["frequency_hz"]),
                    float(s.get("phase_rad", 0.0)),
                )
                for s in data["sinusoids"]
            )
            pivot = tuple(float(v) for v in data.get("pivot_xy_m", (0.0, 0.0)))
        except (KeyError, TypeError, ValueError, json.JSONDecodeError) as exc:
            raise InputError(
                f"{path}: expected JSON {{'sinusoids': [{{'axis': 'vertical'|'pitch', "
                f"'amplitude', 'frequency_hz', 'phase_rad'}}]}}: {exc}"
            ) from exc
        return Perturbation(parts, pivot_xy_m=(pivot[0], pivot[1]))
    with path.open(newline="") as fh:
        rows = list(csv.DictReader(row for row in fh if not row.startswith("#")))
    needed = ("time_s", "vertical_m", "pitch_rad")
    if not rows or any(k not in rows[0] for k in needed):
        raise InputError(f"{path}: a recorded track needs CSV columns {', '.join(needed)}")
    try:
        cols = {k: np.array([float(r[k]) for r in rows]) for k in needed}
    except ValueError as exc:
        raise InputError(f"{path}: non-numeric value in the track: {exc}") from exc
    return recorded(cols["time_s"], cols["vertical_m"], cols["pitch_rad"])


def run(args: argparse.Namespace) -> int:
    from gaitfsr.fsr.problem import FSRFormulation, Limit, ReactionConstraint
    from gaitfsr.fsr.region import DEFAULT_N_INTERVALS, FSRPoint, compute_fsr

    body = winter(args.height, args.mass, args.strength, args.strength_scale)
    perturbation = perturbation_from_args(args)
    positions = parse_range(args.positions)
    limits = [Limit.parse(v) for v in str(args.limits).split(",") if v.strip()]
    formulation = FSRFormulation()
    if args.formulation is not None:
        from gaitfsr.fsr.formulation_file import load_formulation

        formulation = load_formulation(args.formulation)
    if args.toe_reaction is not None:
        reaction = str(args.toe_reaction).strip().lower()
        if reaction not in ("hard", "soft"):
            raise InputError(f"--toe-reaction must be hard or soft, got {args.toe_reaction!r}")
        formulation = formulation.with_(toe_reaction=ReactionConstraint(reaction))
    if args.toe_off_from:
        from gaitfsr.assess import formulation_with_toe_off, measure_files_toe_off

        state, notes = measure_files_toe_off(args.toe_off_from)
        for note in notes:
            print(f"gaitfsr fsr compute: warning: {note}", file=sys.stderr)
        if state is not None:
            print(f"gaitfsr fsr compute: toe-off state {state.source}", file=sys.stderr)
        formulation = formulation_with_toe_off(formulation, state)
    mesh = DEFAULT_N_INTERVALS if args.mesh is None else int(args.mesh)
    if not 4 <= mesh <= 200:
        raise InputError(f"--mesh must lie in [4, 200] intervals, got {mesh}")
    from gaitfsr.fsr.executors import default_workers

    workers = max(1, min(default_workers(), len(limits))) if args.workers is None else args.workers
    if workers < 1:
        raise InputError(f"--workers must be >= 1, got {workers}")
    if args.out is not None and Path(args.out).suffix.lower() not in (".json", ".npz"):
        raise InputError(f"--out {args.out!r}: give a .json or .npz file name")

    from rich.console import Console
    from rich.progress import Progress

    console = Console(stderr=True)
    try:
        with Progress(console=console, transient=True) as bar:
            task = bar.add_task("FSR points", total=len(positions) * len(limits))

            def tick(point: FSRPoint) -> None:
                bar.advance(task)

            if args.solver == "evolutionary":
                from gaitfsr.fsr.evolutionary import compute_fsr_evolutionary

                result = compute_fsr_evolutionary(
                    body,
                    perturbation,
                    positions,
                    limits=[v.value for v in limits],
                    formulation=formulation,
                    progress=tick,
                )
            else:
                result = compute_fsr(
                    body,
                    perturbation,
                    positions,
                    limits=limits,
                    formulation=formulation,
                    n_intervals=mesh,
                    progress=tick,
                    refine=not args.no_refine,
                    seed_anchors=not args.no_seed_anchors,
                    workers=workers,
                )
    except KeyboardInterrupt as exc:
        # the region is written whole or not at all: a rerun is the resume
        raise Interrupted(0) from exc
    if args.out is not None:
        out = Path(args.out)
        if out.suffix.lower() == ".npz":
            result.write_npz(out)
        else:
            result.write_json(out)
    if args.json:
        emit_json(result.to_dict())
    else:
        _print_table(result.to_dict(), console=None)
    if result.n_solved == 0:
        print("gaitfsr fsr compute: error: no boundary point could be solved", file=sys.stderr)
        return EXIT_COMPUTATION_FAILED
    return EXIT_OK


def _print_table(data: dict[str, Any], console: Any) -> None:
    from rich.console import Console
    from rich.table import Table

    table = Table(title="FSR boundary points (v_nd at x_nd)")
    for col in ("limit", "x_nd", "v_nd", "status", "time (s)", "message"):
        table.add_column(col)
    for p in data["points"]:
        v = "" if p["v_nd"] is None else f"{p['v_nd']:.4f}"
        table.add_row(
            p["limit"], f"{p['x_nd']:.3f}", v, p["status"], f"{p['solve_time_s']:.2f}", p["message"]
        )
    out = console or Console()
    out.print(table)
    for name, coef in data["fit"].items():
        if coef is not None:
            out.print(f"{name}: v_nd = {coef[0]:.4f} x^2 + {coef[1]:.4f} x + {coef[2]:.4f}")
