"""GCT and SPP from a real treadmill recording's own gait events (../shared/data)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from gaitfsr.measures.variability import gait_cycle_times_s, swing_phase_pct, variability_summary

pytestmark = pytest.mark.realdata


def test_treadmill_events_give_plausible_gct_and_spp(shared_data: Path) -> None:
    from gaitfsr.mocap.io.c3d import read_trial

    trial = read_trial(shared_data / "treadmill" / "treadmill_events.c3d")
    for side in ("left", "right"):
        hs = np.sort(
            [e.time_s for e in trial.events if e.side == side and e.event == "heel_strike"]
        )
        to = np.sort([e.time_s for e in trial.events if e.side == side and e.event == "toe_off"])
        gct = gait_cycle_times_s(hs)
        spp = swing_phase_pct(hs, to)
        assert gct.size >= 8
        # second formulation: stance = first toe-off after each heel strike; SPP = 100 - stance%
        nxt = to[np.searchsorted(to, hs[:-1], side="right")]
        stance_pct = 100.0 * (nxt - hs[:-1]) / gct
        np.testing.assert_allclose(spp, 100.0 - stance_pct, atol=1e-9)
        # ~1.08 m/s treadmill walking: cycle ~1.1 s, swing ~35-40 % of it
        assert 0.9 < float(np.median(gct)) < 1.4
        assert 30.0 < float(np.median(spp)) < 45.0
        summary = variability_summary(gct, spp)
        assert 0.0 < summary.gct_cv_pct < 5.0
