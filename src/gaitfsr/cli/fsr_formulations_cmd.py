"""``gaitfsr fsr formulations``: the named formulations ``--formulation NAME`` accepts."""

from __future__ import annotations

import argparse

from rich.console import Console
from rich.table import Table

from gaitfsr.cli.common import emit_json
from gaitfsr.cli.flags import add_json_flag
from gaitfsr.fsr.ocp.problem import formulation_presets


def register(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    p = sub.add_parser(
        "formulations",
        help="list the named FSR formulations (presets of --formulation)",
        description=(
            "The named sets of modelling choices that --formulation takes in place of a "
            "file (fsr compute, fsr sweep, assess, cohort). The first is the default; "
            "--json prints every field of each (the names of a formulation file)."
        ),
        epilog="example: gaitfsr fsr formulations --json",
    )
    add_json_flag(p)
    p.set_defaults(func=run_formulations)


def run_formulations(args: argparse.Namespace) -> int:
    presets = formulation_presets()
    if args.json:
        emit_json(
            {
                "default": presets[0].name,
                "presets": [
                    {
                        "name": p.name,
                        "description": p.description,
                        "formulation": p.formulation.to_dict(),
                    }
                    for p in presets
                ],
            }
        )
        return 0
    table = Table(title="FSR formulations (--formulation NAME)")
    table.add_column("name")
    table.add_column("what it is")
    for i, p in enumerate(presets):
        table.add_row(p.name + (" (default)" if i == 0 else ""), p.description)
    Console().print(table)
    return 0
