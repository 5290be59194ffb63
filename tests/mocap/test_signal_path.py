"""One signal path: events, kinematics and assess's steps filter through filtering.py."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

from gaitfsr.mocap import filtering
from gaitfsr.mocap.events import EventMethod, detect_events
from gaitfsr.mocap.io.trial import Trial
from gaitfsr.mocap.kinematics_table import kinematics_table
from gaitfsr.mocap.steps import step_states, trial_kinematics
from gaitfsr.mocap.synthetic import SyntheticSpec, low_perturbation, synthesize

SPEC = SyntheticSpec(duration_s=8.0, perturbation=low_perturbation(True), seed=5)


def _fresh_trial() -> Trial:
    # a new Trial object each time: the per-trial caches (axes, platform poses) start empty
    trial, _ = synthesize(SPEC)
    return trial


def _gappy(trial: Trial, names: tuple[str, ...]) -> Trial:
    """``trial`` with a short gap (filled) and a long gap (left open) in markers ``names``."""
    markers = dict(trial.markers)
    for name in names:
        xyz = markers[name].copy()
        xyz[150:154] = np.nan  # 0.05 s: within MAX_GAP_S
        xyz[400:440] = np.nan  # 0.41 s: longer
        markers[name] = xyz
    return dataclasses.replace(trial, markers=markers)


@pytest.fixture
def lowpass_calls(monkeypatch: pytest.MonkeyPatch) -> list[int]:
    """Records the sizes of the arrays given to filtering.lowpass (which still filters)."""
    calls: list[int] = []
    real: Callable[..., Any] = filtering.lowpass

    def spy(x: Any, *args: Any, **kwargs: Any) -> Any:
        calls.append(int(np.asarray(x).shape[0]))
        return real(x, *args, **kwargs)

    monkeypatch.setattr(filtering, "lowpass", spy)
    return calls


@pytest.mark.parametrize("path", ["events", "kinematics", "assess"])
def test_every_path_filters_through_filtering_lowpass(lowpass_calls: list[int], path: str) -> None:
    trial = _fresh_trial()
    if path == "events":
        detect_events(trial, EventMethod.KINEMATIC)
    elif path == "kinematics":
        kinematics_table(trial)
    else:  # what gaitfsr.pipeline.assess.assess_trial calls to turn the trial into steps
        step_states(trial, method=EventMethod.KINEMATIC, height_m=SPEC.height_m)
    assert lowpass_calls and set(lowpass_calls) == {trial.n_frames}


def test_a_failing_lowpass_stops_every_path(monkeypatch: pytest.MonkeyPatch) -> None:
    """No path has a filter of its own to fall back on."""

    class Sentinel(Exception):
        pass

    def broken(*args: Any, **kwargs: Any) -> Any:
        raise Sentinel

    monkeypatch.setattr(filtering, "lowpass", broken)
    runs: list[Callable[[Trial], object]] = [
        lambda t: detect_events(t, EventMethod.KINEMATIC),
        kinematics_table,
        lambda t: step_states(t, method=EventMethod.KINEMATIC, height_m=SPEC.height_m),
    ]
    for run in runs:
        with pytest.raises(Sentinel):
            run(_fresh_trial())


@pytest.mark.parametrize("gap_in", [(), ("SAC1", "SAC2")])
def test_assess_and_kinematics_give_identical_filtered_com(gap_in: tuple[str, ...]) -> None:
    """Two of the sacral plate's four markers missing leave the plate's pose unknown."""
    trial = _fresh_trial()
    if gap_in:
        assert set(gap_in) <= set(kinematics_table(trial).com.markers)  # the COM uses them
        trial = _gappy(trial, gap_in)
    table = kinematics_table(trial)
    kin = trial_kinematics(trial)
    com_table = table.com.position_m
    open_gap = ~np.isfinite(com_table).all(axis=1)
    # the same samples are missing (kinematics: NaN; steps: flagged as a long gap) ...
    np.testing.assert_array_equal(kin.gap & open_gap, open_gap)
    if gap_in:
        assert open_gap[400:440].all() and not open_gap[150:154].any()
    # ... and every other sample is the same number
    np.testing.assert_array_equal(kin.com_m[~open_gap], com_table[~open_gap])
