"""``gaitfsr events TRIAL``: heel strikes and toe-offs, on the file's own clock."""

from __future__ import annotations

import argparse
from collections import Counter

from rich.console import Console
from rich.table import Table

from gaitfsr.cli.common import emit_json
from gaitfsr.cli.flags import add_json_flag
from gaitfsr.mocap.events import EventMethod, detect_events
from gaitfsr.mocap.io.c3d import read_trial

CLI_METHODS = (EventMethod.AUTO, EventMethod.FORCEPLATE, EventMethod.KINEMATIC)

EPILOG = """examples:
  gaitfsr events walk.c3d
  gaitfsr events treadmill.c3d --method kinematic --json

Times are on the file's clock (C3D event times include the first frame's offset).
auto: kinematic detection, each event replaced by a force-plate one where a plate saw it.
"""


def register(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    parser = sub.add_parser(
        "events",
        help="detect heel strikes and toe-offs (force plates or kinematics)",
        description="Detect gait events in a C3D or TRC trial (docs/events.md).",
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("trial", help="a C3D or TRC file")
    parser.add_argument(
        "--method",
        default=EventMethod.AUTO.value,
        choices=[m.value for m in CLI_METHODS]
        + [EventMethod.ZENI.value, EventMethod.FOOT_VELOCITY.value],
        help="auto (default), forceplate or kinematic; zeni and foot-velocity for comparison",
    )
    add_json_flag(parser)
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    trial = read_trial(args.trial)  # C3D (with its force plates) or TRC, by suffix
    method = EventMethod.parse(args.method)
    events = detect_events(trial, method)
    rows = [
        {"side": e.side, "event": e.event, "time_s": round(e.time_s, 5), "method": e.source}
        for e in events
    ]
    if args.json:
        emit_json({"method": method.value, "events": rows})
        return 0
    table = Table(title=f"{args.trial}: {len(rows)} events ({method.value})")
    for col in ("time_s", "side", "event", "method"):
        table.add_column(col, justify="right" if col == "time_s" else "left")
    for r in rows:
        table.add_row(f"{r['time_s']:.4f}", str(r["side"]), str(r["event"]), str(r["method"]))
    console = Console()
    console.print(table)
    counts = Counter((r["side"], r["event"]) for r in rows)
    console.print(", ".join(f"{s} {e}: {n}" for (s, e), n in sorted(counts.items())))
    return 0
