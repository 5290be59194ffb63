"""Live against offline: the shared recordings replayed at 4x real time over loopback.

Issue 18's goals: >= 95 % of assess's steps found live, toe-off times within 20 ms, x_nd
and v_nd within 0.02, M_L/M_U within 0.02. The reference is ``assess --events
kinematic``: a marker stream carries no force plates, so live sees the events that the
markers give (``auto`` would put force-plate toe-offs, 15-25 ms apart, in their place).
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from live_helpers import agreement, offline_steps, replay_and_listen

from gaitfsr.live.lsl import Faults
from gaitfsr.mocap.io.c3d import read_trial

pytestmark = [pytest.mark.realdata, pytest.mark.slow]


@pytest.mark.parametrize("which", ["treadmill", "children"])
def test_replay_at_4x_agrees_with_assess(
    which: str, request: pytest.FixtureRequest, tmp_path: Path
) -> None:
    trial: Path = request.getfixturevalue(which)
    ref = offline_steps(trial, tmp_path / "assess")
    run = replay_and_listen(trial, speed=4.0)
    rows = [json.loads(line) for line in run.lines]
    assert run.replay.frames_dropped == 0
    assert [r["step"] for r in rows] == list(range(len(rows)))
    assert all(r["valid"] for r in rows), [r["reason"] for r in rows]
    a = agreement(rows, ref)
    assert a.fraction >= 0.95, a
    assert a.max_dt_s <= 0.020, a
    assert a.max_dx <= 0.02 and a.max_dv <= 0.02, a
    assert a.max_dml <= 0.02 and a.max_dmu <= 0.02, a
    assert run.live.summary["n_steps"] == len(rows)
    assert not run.live.interrupted


def test_drops_and_an_outage_invalidate_only_the_affected_steps(
    treadmill: Path, tmp_path: Path
) -> None:
    """5 % of frames dropped at random and one 2 s outage (the outlet closes and comes
    back): the run completes, the steps that overlap the outage are invalid with the
    reason, and every other step is valid and still agrees with assess.

    Replayed at 2x, not the clean replay's 4x: the inlet's pick-up after the outage
    takes wall-clock time, which a faster replay turns into more of the trial lost (at
    4x, one run in eight on a loaded machine found 14 of the 15 steps away from the
    outage)."""
    outage_at, outage_s = 5.0, 2.0
    ref = offline_steps(treadmill, tmp_path / "assess")
    run = replay_and_listen(
        treadmill,
        speed=2.0,
        faults=Faults(drop_fraction=0.05, outage_at_s=outage_at, outage_s=outage_s, seed=7),
        idle_timeout_s=10.0,
    )
    rows = [json.loads(line) for line in run.lines]
    assert run.replay.outages == 1
    assert run.live.summary["silences"] >= 1  # the stream stopped ...
    assert (
        rows[-1]["toe_off_time_s"] > float(read_trial(treadmill).time_s[-1]) - 2.0
    )  # ... and was picked up again
    assert run.live.summary["dropped_frames"] >= 0.9 * run.replay.frames_dropped
    t0 = float(read_trial(treadmill).time_s[0])  # outage times count from the first frame
    lo, hi = t0 + outage_at, t0 + outage_at + outage_s
    invalid = [r for r in rows if not r["valid"]]
    assert invalid, "the outage invalidated no step"
    assert len(invalid) <= 2, [r["reason"] for r in invalid]
    for r in invalid:
        end = r["end_time_s"] if r["end_time_s"] is not None else float("inf")
        assert r["toe_off_time_s"] < hi + 0.5 and end > lo, r
        assert "outage" in r["reason"] or "gap" in r["reason"], r["reason"]
    away = [
        r for r in ref if float(r["end_time_s"]) < lo - 0.1 or float(r["toe_off_time_s"]) > hi + 0.5
    ]
    a = agreement(rows, away)
    assert a.fraction >= 0.95, a
    assert a.max_dt_s <= 0.020, a
    assert a.max_dx <= 0.02 and a.max_dv <= 0.02, a
    assert a.max_dml <= 0.02 and a.max_dmu <= 0.02, a
