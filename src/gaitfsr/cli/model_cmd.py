"""``gaitfsr model info``: the scaled body's segment table."""

from __future__ import annotations

import argparse

from gaitfsr.cli.common import body_from_args, emit_json, print_segment_table
from gaitfsr.cli.flags import add_body_options, add_json_flag
from gaitfsr.cli.model_swing_cmd import register_swing


def register(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    model = sub.add_parser("model", help="the seven-segment body model")
    model_sub = model.add_subparsers(dest="model_command", metavar="SUBCOMMAND")
    model_sub.required = True
    info = model_sub.add_parser(
        "info",
        help="segment table scaled to a body",
        description="Print the body's segments (Winter 2009) scaled to height and mass.",
        epilog="example: gaitfsr model info --height 1.8 --mass 80 --strength older-female --json",
    )
    add_body_options(info)
    add_json_flag(info)
    info.set_defaults(func=run_info)

    register_swing(model_sub)  # after info: --help order


def run_info(args: argparse.Namespace) -> int:
    body = body_from_args(args)
    if args.json:
        emit_json(body.to_dict())
    else:
        print_segment_table(body)
    return 0
