"""The subject FSR on real steps (issue 14's goals), recomputed from the recordings: every
shared recording with subject metadata, each against its subject's own FSR (the grounded
default formulation, started from the trial's own measured toe-off state).

The same loop, with the normative toe-off state and the thesis's tables beside it, is
``benchmarks/validation_real_steps.py`` (docs/measures.md's table)."""

from __future__ import annotations

from pathlib import Path

import pytest

from gaitfsr.pipeline.assess import assess_trial

RECORDINGS = (
    "treadmill/treadmill_events.c3d",
    "overground/FunctionalWalk.c3d",
    "overground/PiG_Motion-FlatFoot-Full.c3d",
    "overground/walkNorm_NP1001a16.c3d",
    "overground/walkNorm_NP1002a07.c3d",
    "overground/walkNorm_NP1003a09.c3d",
    "overground/walkNorm_NP1004a05.c3d",
)
#: What the recordings reach (docs/measures.md, "The FSR on real steps": 83.6 % of 55
#: toe-off states inside, 9.1 % of the steps leaving their ExFSR), held as a regression
#: floor two states below (the normative toe-off state gives 65.5 %, the thesis's tables
#: 0 %). The issue's goals are >= 90 % (not reached: the fastest walkers start their steps
#: above what one swing can stop; docs/fsr.md, "The upper limit at a real toe-off") and
#: <= 20 % (thesis ch. 4: 11.1 %).
INCLUSION_FLOOR_PCT = 80.0
M_NEG_CEILING_PCT = 20.0


def _value(summary: dict[str, object], key: str) -> float:
    table = summary["toe_off_fsr_inclusion"] if key == "toe_off_inside_pct" else None
    if table is None:
        measures = summary["measures"]
        assert isinstance(measures, dict)
        table = measures[key]
    assert isinstance(table, dict) and isinstance(table.get("value"), float), (key, table)
    return float(table["value"])


@pytest.mark.slow
@pytest.mark.realdata
def test_real_steps_lie_inside_their_subjects_own_fsr(
    shared_data: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("GAITFSR_CACHE_DIR", str(tmp_path / "subject-fsr"))
    steps = inside = negative = 0.0
    for rec in RECORDINGS:
        summary = dict(assess_trial(shared_data / rec, fsr="subject").summary)
        n = int(summary["n_valid_steps"])
        steps += n
        inside += n * _value(summary, "toe_off_inside_pct") / 100.0
        negative += n * _value(summary, "M_neg_pct") / 100.0
    assert steps >= 50  # every recording contributed its steps
    assert 100.0 * inside / steps >= INCLUSION_FLOOR_PCT
    assert 100.0 * negative / steps <= M_NEG_CEILING_PCT
