"""The per-step type: the trial-level screen agrees with StepState.check."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from gaitfsr.mocap.states import (
    Side,
    StepState,
    segment_min,
    split_usable,
)


@st.composite
def steps(draw: st.DrawFn) -> tuple[StepState, ...]:
    out = []
    for n in range(draw(st.integers(1, 6))):
        k = draw(st.integers(0, 9))
        t = np.cumsum(
            draw(st.lists(st.sampled_from([0.01, 0.01, 0.0, -0.01]), min_size=k, max_size=k))
        )
        x = np.array(
            draw(st.lists(st.sampled_from([0.1, -0.5, np.nan, np.inf]), min_size=k, max_size=k))
        )
        v = np.array(draw(st.lists(st.sampled_from([0.2, 0.3, np.nan]), min_size=k, max_size=k)))
        out.append(
            StepState(
                index=n,
                stance_side=Side.LEFT,
                time_s=np.asarray(t, dtype=float),
                x_nd=x.astype(float),
                v_nd=v.astype(float),
                bos_front_nd=np.zeros(k),
                toe_off_time_s=0.0,
                heel_strike_time_s=0.0,
                end_time_s=0.0,
                gap_nd=draw(st.sampled_from([0.3, np.nan])),
                valid=draw(st.booleans()),
                reason="given",
            )
        )
    return tuple(out)


@settings(max_examples=150, deadline=None)
@given(steps())
def test_split_usable_agrees_with_check(trial: tuple[StepState, ...]) -> None:
    usable, excluded = split_usable(trial)
    expected_ok = [s.index for s in trial if s.check().valid]
    assert [s.index for s in usable] == expected_ok
    reasons = {e.index: e.reason for e in excluded}
    for s in trial:
        if s.index not in expected_ok:
            assert reasons[s.index] == (s.check().reason or "marked invalid")


def test_segment_min_first_occurrence() -> None:
    values = np.array([3.0, 1.0, 1.0, 5.0, 2.0, 2.0, 0.5])
    mins, at = segment_min(values, np.array([0, 3, 6]))
    np.testing.assert_array_equal(mins, [1.0, 2.0, 0.5])
    np.testing.assert_array_equal(at, [1, 4, 6])
