"""``gaitfsr fsr ...``: the feasible stability region group; each sub-command is a module."""

from __future__ import annotations

import argparse
import importlib

#: Modules registering ``fsr`` sub-commands (each has ``register(fsr_subparsers)``).
FSR_SUBCOMMAND_MODULES: tuple[str, ...] = (
    "gaitfsr.cli.fsr_compute_cmd",
    "gaitfsr.cli.fsr_table_cmd",
    "gaitfsr.cli.fsr_sweep_cmd",
    "gaitfsr.cli.fsr_formulations_cmd",
)


def register(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    fsr = sub.add_parser("fsr", help="feasible stability regions: compute, tables, sweeps")
    fsr_sub = fsr.add_subparsers(dest="fsr_command", metavar="SUBCOMMAND")
    fsr_sub.required = True
    for name in FSR_SUBCOMMAND_MODULES:
        importlib.import_module(name).register(fsr_sub)
