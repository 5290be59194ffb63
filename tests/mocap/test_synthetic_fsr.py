"""Synthetic gait against the FSR and against real gait (thesis §3.4, Fig. 9).

The thesis found 89.5 % of non-disabled people's toe-off COM states inside the FSR at low
perturbation and 71.4 % at high. The synthetic cohort's toe-off states (ground-truth
events) are checked to be physiological against an independent reference, the shared
real treadmill recording (same speed range, the lab's own events), and to give a
plausible inclusion that drops when the perturbation is stronger (docs/events.md,
"Synthetic trials": figures measured on 20 s trials).
"""

from __future__ import annotations

import math
from functools import cache
from pathlib import Path

import numpy as np
import pytest

from gaitfsr.fsr.published.limits import FSRLimits
from gaitfsr.fsr.published.tables import fsr_limits
from gaitfsr.mocap.io.c3d import read_trial
from gaitfsr.mocap.states import StepStates
from gaitfsr.mocap.steps import step_states
from gaitfsr.mocap.synthetic import SyntheticSpec, cohort_specs, synthesize
from gaitfsr.model.perturbation_condition import PerturbationCondition
from gaitfsr.units import G

DURATION_S = 20.0


def _limits(c: PerturbationCondition) -> FSRLimits:
    return fsr_limits(
        c.kind, c.frequency_hz, amplitude_m=c.amplitude_m, amplitude_rad=c.amplitude_rad
    )


def _toe_off(states: StepStates) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(x_nd, v_nd, inside the step's own-condition FSR) at each valid step's toe-off."""
    steps = [s for s in states.steps if s.valid]
    x = np.array([s.toe_off_state[0] for s in steps])
    v = np.array([s.toe_off_state[1] for s in steps])
    inside = np.array(
        [
            bool(_limits(s.condition).contains(x[i : i + 1], v[i : i + 1])[0])
            for i, s in enumerate(steps)
        ]
    )
    return x, v, inside


@cache
def _cohort() -> dict[str, tuple[SyntheticSpec, np.ndarray, np.ndarray, np.ndarray]]:
    out = {}
    for spec in cohort_specs(duration_s=DURATION_S):
        trial, truth = synthesize(spec)
        out[spec.name] = (spec, *_toe_off(step_states(trial, truth.events)))
    return out


def _pooled_inclusion_pct(level: str) -> float:
    inside = [r[3] for name, r in _cohort().items() if f"-{level}-" in name]
    return float(100.0 * np.mean(np.concatenate(inside)))


def test_low_perturbation_toe_off_inclusion_follows_walking_speed() -> None:
    """Low perturbation (1 Hz, 1 cm / 0.6 deg), five participants, ground-truth events:
    40.7 % of toe-off states inside their conditions' FSR (thesis: 89.5 %). The toe-off
    states sit at x_nd -1.40, where the thesis's upper limit is v_nd 0.27; v_nd is the
    walking speed in body units (+0.015), so inclusion is decided by speed / sqrt(g H):
    the slowest participant (S04, 1.00 m/s at 1.75 m: 0.241) is inside at >= 90 %, the
    two fastest (S01 0.274, S03 0.291) at <= 10 %. Real gait at these speeds agrees: the
    shared treadmill recording (0.263) has 0 of 20 inside (docs/events.md)."""
    pct = _pooled_inclusion_pct("low")
    assert 25.0 < pct < 60.0
    low = {n.split("-")[0]: r for n, r in _cohort().items() if "-low-" in n}
    froude = {p: r[0].belt_speed_m_s / math.sqrt(G * r[0].height_m) for p, r in low.items()}
    by_speed = sorted(froude, key=froude.__getitem__)
    per = {
        p: 100.0 * np.mean([r[3].mean() for n, r in _cohort().items() if n.startswith(f"{p}-low")])
        for p in froude
    }
    assert per[by_speed[0]] >= 90.0
    assert per[by_speed[-1]] <= 10.0 and per[by_speed[-2]] <= 10.0
    assert per[by_speed[0]] == max(per.values())


def test_high_perturbation_lowers_the_toe_off_inclusion() -> None:
    """High perturbation (3 Hz, 2.5 cm below g / 3 deg): the FSR shrinks (Table 2) and
    the pooled inclusion falls, 40.7 % -> 31.1 % (thesis: 89.5 % -> 71.4 %; the synthetic
    gait does not become more variable under perturbation, real gait does)."""
    low, high = _pooled_inclusion_pct("low"), _pooled_inclusion_pct("high")
    assert high < low - 5.0


def test_com_is_faster_than_average_at_toe_off_as_in_real_gait(shared_data: Path) -> None:
    """Pendular exchange (Cavagna, Heglund & Taylor 1977; Winter 2009): the COM is lowest and
    fastest in double support, highest and slowest at mid single support, so at the
    toe-off that ends double support v exceeds the walking speed. Checked on the real
    treadmill recording (0.267 vs 0.263) and on every synthetic trial (+0.008..+0.018)."""
    real = read_trial(shared_data / "treadmill" / "treadmill_events.c3d")
    _x, v_real, _ = _toe_off(step_states(real, real.events))
    assert np.mean(v_real) > 1.08 / math.sqrt(G * 1.72)
    for spec, _x, v, _inside in _cohort().values():
        assert np.mean(v) > spec.belt_speed_m_s / math.sqrt(G * spec.height_m)


def test_toe_off_velocity_is_the_walking_speed_in_body_units() -> None:
    """On a treadmill the standing toe rides the belt: v at toe-off is the walking speed,
    v_nd = speed / sqrt(g H), up to the COM's within-step speed swing (+-0.11 m/s)."""
    for spec, _x, v, _inside in _cohort().values():
        expected = spec.belt_speed_m_s / math.sqrt(G * spec.height_m)
        assert np.mean(v) == pytest.approx(expected, abs=0.12 / math.sqrt(G * spec.height_m))


def test_toe_off_states_match_the_real_treadmill_recording(shared_data: Path) -> None:
    """Independent reference: the shared treadmill recording (1.72 m, 1.08 m/s, its own
    Foot Off events) has x_nd -1.28 +- 0.03, v_nd 0.267 at toe-off; the synthetic
    participant closest to it in speed per sqrt(height) (S05) must lie within 0.25 foot
    lengths in x_nd and 0.03 in v_nd (measured: -1.41, 0.277)."""
    real = read_trial(shared_data / "treadmill" / "treadmill_events.c3d")
    x_real, v_real, _ = _toe_off(step_states(real, real.events))
    assert x_real.size >= 15
    froude_real = 1.08 / math.sqrt(G * 1.72)
    _spec, x, v, _ = min(
        _cohort().values(),
        key=lambda r: abs(r[0].belt_speed_m_s / math.sqrt(G * r[0].height_m) - froude_real),
    )
    assert abs(np.mean(x) - np.mean(x_real)) < 0.25
    assert abs(np.mean(v) - np.mean(v_real)) < 0.03
