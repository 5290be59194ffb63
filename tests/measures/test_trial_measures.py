"""TrialMeasures: everything computed, unavailable-with-reason, warnings carried."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from measures_builders import make_states, make_step, walking_trial

from gaitfsr.fsr.published.tables import fsr_limits
from gaitfsr.measures.exfsr import exfsr_measures
from gaitfsr.measures.trial_measures import MEASURE_UNITS, compute_trial_measures
from gaitfsr.measures.xcom import xcom_measures
from gaitfsr.model.perturbation import PerturbationKind
from gaitfsr.model.perturbation_condition import PerturbationCondition

LOW = PerturbationCondition(PerturbationKind.VERTICAL, 1.0, amplitude_m=0.01)


def _with_condition(states, condition):  # type: ignore[no-untyped-def]
    return make_states(
        [
            make_step(
                s.index,
                s.x_nd,
                s.v_nd,
                t0_s=float(s.time_s[0]),
                gap_nd=s.gap_nd,
                bos_front_nd=s.bos_front_nd,
                condition=condition,
            )
            for s in states.steps
        ]
    )


def test_all_measures_of_a_trial() -> None:
    states = _with_condition(walking_trial(20), LOW)
    tm = compute_trial_measures(states)
    assert all(v.available for v in tm.values), [v for v in tm.values if not v.available]
    assert [v.name for v in tm.values] == list(MEASURE_UNITS)
    ref = exfsr_measures(states, fsr_limits("vertical", 1.0, amplitude_m=0.01))
    assert tm.value("M_L_avg").value == pytest.approx(ref.m_l_avg)
    assert tm.value("b_min_avg_m").value == pytest.approx(xcom_measures(states).b_min_avg_m)
    assert tm.fsr_source == "thesis-table2"
    text = json.dumps(tm.to_dict(), allow_nan=False)
    data = json.loads(text)
    assert data["schema_version"] == 1 and len(data["steps"]) == 20
    assert data["measures"]["GCT_MAD_s"]["unit"] == "s"


def test_too_few_strides_is_unavailable_with_reason_and_rest_goes_on() -> None:
    states = _with_condition(walking_trial(4), LOW)
    tm = compute_trial_measures(states)
    gct = tm.value("GCT_nMAD_pct")
    assert not gct.available and "need at least 3" in gct.reason
    assert tm.value("M_U_avg").available and tm.value("b_min_avg_m").available
    assert math.isnan(tm.flat()["SPP_MAD_pct"])
    assert json.loads(json.dumps(tm.to_dict()))["measures"]["SPP_MAD_pct"]["value"] is None


def test_bad_step_shows_in_output() -> None:
    base = _with_condition(walking_trial(8), LOW)
    steps = list(base.steps)
    x = steps[3].x_nd.copy()
    x[2] = np.nan
    steps[3] = make_step(3, x, steps[3].v_nd, t0_s=float(steps[3].time_s[0]), condition=LOW)
    tm = compute_trial_measures(make_states(steps))
    assert [e.index for e in tm.excluded] == [3]
    row = tm.steps[3]
    assert row["valid"] is False and "NaN" in str(row["reason"])
    assert any("step 3" in w for w in tm.warnings)
    out = tm.to_dict()
    assert out["excluded_steps"] == [{"index": 3, "reason": "COM state has NaN samples"}]
    assert tm.exfsr is not None and 3 not in tm.exfsr.step_index


def test_beyond_range_warning_reaches_the_output() -> None:
    high = PerturbationCondition(PerturbationKind.ROTATION, 4.0, amplitude_rad=0.05)
    tm = compute_trial_measures(_with_condition(walking_trial(6), high))
    assert any("4 Hz" in w for w in tm.warnings)
    assert any("4 Hz" in w for w in tm.to_dict()["warnings"])  # type: ignore[union-attr]


def test_source_without_the_condition_makes_exfsr_unavailable() -> None:
    tm = compute_trial_measures(_with_condition(walking_trial(6), LOW), fsr_source="thesis-table1")
    m = tm.value("M_L_avg")
    assert not m.available and "thesis-table1" in m.reason
    assert tm.value("b_min_avg_m").available


def test_unperturbed_and_combined_conditions() -> None:
    for cond in (
        PerturbationCondition(),
        PerturbationCondition(PerturbationKind.COMBINED, 1.0, 0.01, math.radians(0.6)),
    ):
        tm = compute_trial_measures(_with_condition(walking_trial(6), cond))
        assert tm.value("M_neg_pct").available


def test_unknown_source_makes_exfsr_unavailable(tmp_path) -> None:  # type: ignore[no-untyped-def]
    tm = compute_trial_measures(
        _with_condition(walking_trial(6), LOW), fsr_source=str(tmp_path / "missing")
    )
    m = tm.value("M_U_avg")
    assert not m.available and "unknown FSR source" in m.reason
    assert tm.value("GCT_MAD_s").available
