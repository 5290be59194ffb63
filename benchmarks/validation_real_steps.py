"""The FSR on real steps (issue 14): toe-off inclusion and whole-step measures of the shared
recordings, each against its subject's own computed FSR.

Usage: ``python -m benchmarks.validation_real_steps [--write]``. For every recording with
subject metadata (treadmill_events, FunctionalWalk, PiG_Motion-FlatFoot-Full and
walkNorm_NP1001-1004 in ``../shared/data``), three FSR sources:

- the subject's own FSR (its height and mass, Winter's anthropometry, the grounded default
  formulation) started from its **own toe-off state** (joints and HAT), measured at the
  contralateral toe-offs of the trial (``mocap/toe_off_state.py``, ``mocap/hat_state.py``);
- the same with the **normative** toe-off state (``--toe-off default``);
- the thesis's Tables 1-2 (``--fsr thesis``).

Per source: the share of valid toe-off states inside the FSR, M_neg (share of steps that
leave their ExFSR), and M_L,avg / M_U,avg. Subject FSRs are computed by ``assess --fsr
subject`` and kept in its cache (``$GAITFSR_CACHE_DIR``; this script uses
``benchmarks/out/subject-fsr`` unless the variable is set), so a rerun is quick.
``--write`` replaces the table in ``docs/measures.md`` between its markers.
"""

from __future__ import annotations

import math
import os
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
SHARED = ROOT.parent / "shared" / "data"
RECORDINGS: tuple[str, ...] = (
    "treadmill/treadmill_events.c3d",
    "overground/FunctionalWalk.c3d",
    "overground/PiG_Motion-FlatFoot-Full.c3d",
    "overground/walkNorm_NP1001a16.c3d",
    "overground/walkNorm_NP1002a07.c3d",
    "overground/walkNorm_NP1003a09.c3d",
    "overground/walkNorm_NP1004a05.c3d",
)
#: (label, assess_trial keyword arguments)
SOURCES: tuple[tuple[str, dict[str, Any]], ...] = (
    ("subject FSR, own toe-off state", {"fsr": "subject", "toe_off": "measured"}),
    ("subject FSR, normative toe-off state", {"fsr": "subject", "toe_off": "default"}),
    ("thesis Tables 1-2", {"fsr": "thesis"}),
)
#: The issue's goals: toe-off inclusion and M_neg over all the recordings' valid steps.
INCLUSION_GOAL_PCT = 90.0
M_NEG_GOAL_PCT = 20.0


@dataclass(frozen=True)
class Row:
    recording: str
    source: str
    n_valid: int
    inside_pct: float
    m_neg_pct: float
    m_l_avg: float
    m_u_avg: float
    seconds: float


def _value(summary: dict[str, Any], key: str) -> float:
    entry = summary["measures"].get(key) if key != "toe_off_inside_pct" else None
    if entry is None:
        entry = summary.get("toe_off_fsr_inclusion") or summary["measures"].get(key, {})
    value = entry.get("value") if isinstance(entry, dict) else None
    return float(value) if isinstance(value, int | float) else math.nan


def assess_all(recordings: tuple[str, ...] = RECORDINGS) -> list[Row]:
    from gaitfsr.pipeline.assess import assess_trial

    os.environ.setdefault("GAITFSR_CACHE_DIR", str(ROOT / "benchmarks" / "out" / "subject-fsr"))
    rows = []
    for rec in recordings:
        path = SHARED / rec
        for label, kwargs in SOURCES:
            t0 = time.perf_counter()
            result = assess_trial(path, **kwargs)
            summary = dict(result.summary)
            rows.append(
                Row(
                    recording=path.stem,
                    source=label,
                    n_valid=int(summary["n_valid_steps"]),
                    inside_pct=_value(summary, "toe_off_inside_pct"),
                    m_neg_pct=_value(summary, "M_neg_pct"),
                    m_l_avg=_value(summary, "M_L_avg"),
                    m_u_avg=_value(summary, "M_U_avg"),
                    seconds=time.perf_counter() - t0,
                )
            )
            print(rows[-1], flush=True)
    return rows


def pooled(rows: list[Row], source: str) -> tuple[float, float, int]:
    """Step-weighted toe-off inclusion and M_neg of one source over all recordings."""
    chosen = [r for r in rows if r.source == source and r.n_valid > 0]
    n = sum(r.n_valid for r in chosen)
    if n == 0:
        return math.nan, math.nan, 0
    inside = sum(r.inside_pct * r.n_valid for r in chosen if math.isfinite(r.inside_pct)) / n
    neg = sum(r.m_neg_pct * r.n_valid for r in chosen if math.isfinite(r.m_neg_pct)) / n
    return inside, neg, n


def table(rows: list[Row]) -> str:
    out = [
        "| recording | FSR | valid steps | toe-off inside % | M_neg % | M_L,avg | M_U,avg |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        out.append(
            f"| {r.recording} | {r.source} | {r.n_valid} | {r.inside_pct:.0f} | "
            f"{r.m_neg_pct:.0f} | {r.m_l_avg:.3f} | {r.m_u_avg:.3f} |"
        )
    out.append("")
    out.append("| FSR | steps | toe-off inside % (goal >= 90) | M_neg % (goal <= 20) |")
    out.append("|---|---|---|---|")
    for label, _ in SOURCES:
        inside, neg, n = pooled(rows, label)
        out.append(f"| {label} | {n} | {inside:.1f} | {neg:.1f} |")
    return "\n".join(out)


def write_into_docs(text: str, path: Path) -> None:
    doc = path.read_text()
    begin, end = "<!-- validation:begin -->", "<!-- validation:end -->"
    head, rest = doc.split(begin, 1)
    _, tail = rest.split(end, 1)
    path.write_text(f"{head}{begin}\n{text}\n{end}{tail}")


def main(argv: list[str]) -> int:
    if not SHARED.is_dir():
        print(f"no shared recordings at {SHARED}", file=sys.stderr)
        return 2
    rows = assess_all()
    text = table(rows)
    print(text)
    if "--write" in argv:
        write_into_docs(text, ROOT / "docs" / "measures.md")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
