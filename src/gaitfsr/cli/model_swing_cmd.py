"""``gaitfsr model swing``: the segment table and one simulated perturbed swing, as a
picture (the simulation: :mod:`gaitfsr.pipeline.model_swing`)."""

from __future__ import annotations

import argparse
from pathlib import Path

from rich.console import Console

from gaitfsr.cli.common import body_from_args, emit_json, print_segment_table
from gaitfsr.cli.flags import add_body_options, add_json_flag


def register_swing(model_sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Add ``swing`` to the ``gaitfsr model`` group."""
    swing = model_sub.add_parser(
        "swing",
        help="segment table, one simulated perturbed swing, a stick figure",
        description=(
            "Print the body's segment table, simulate one swing phase on a BOS moving "
            "vertically (1 Hz, +-2 cm) under a simple joint-torque law, and write a "
            "stick-figure PNG."
        ),
        epilog="example: gaitfsr model swing --out swing-out --height 1.7 --mass 65",
    )
    swing.add_argument("--out", type=Path, default=Path("swing-out"), help="output directory")
    add_body_options(swing)
    add_json_flag(swing)
    swing.set_defaults(func=run_swing_cmd)


def run_swing_cmd(args: argparse.Namespace) -> int:
    # lazy: CasADi and the simulator load when the command runs (`gaitfsr --help` stays fast)
    from gaitfsr.pipeline.model_swing import simulate_swing

    body = body_from_args(args)
    console = Console(stderr=bool(args.json))
    if not args.json:
        print_segment_table(body, console)
    summary = simulate_swing(body, Path(args.out))
    if args.json:
        emit_json(summary)
    else:
        start, end = summary["toe_off_state"], summary["final_state"]
        console.print(
            f"simulated {summary['simulated_s']:.2f} s of swing; COM state relative to the "
            f"stance toe: toe-off x_nd={start['x_nd']:.3f} v_nd={start['v_nd']:.3f}, "
            f"end x_nd={end['x_nd']:.3f} v_nd={end['v_nd']:.3f}"
        )
        console.print(f"stick figure written to {summary['stick_figure_png']}")
    return 0
