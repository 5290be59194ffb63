"""Trial -> StepStates against the synthetic ground truth and hand-made kinematics."""

from __future__ import annotations

import dataclasses
import itertools
import math
from pathlib import Path

import numpy as np
import pytest

from gaitfsr.errors import InputError
from gaitfsr.mocap.io.c3d import read_trial
from gaitfsr.mocap.io.trial import Event, Subject
from gaitfsr.mocap.states import Side
from gaitfsr.mocap.steps import TrialKinematics, step_states, steps_from_kinematics
from gaitfsr.mocap.synthetic import SyntheticSpec, low_perturbation, synthesize, synthesize_c3d
from gaitfsr.model.perturbation import PerturbationKind
from gaitfsr.units import G, Normalization

SPEC = SyntheticSpec(duration_s=15.0, perturbation=low_perturbation(True), first_frame=12, seed=7)


@pytest.fixture(scope="module")
def synthetic_file(tmp_path_factory: pytest.TempPathFactory):
    path = tmp_path_factory.mktemp("steps") / "walk.c3d"
    truth = synthesize_c3d(path, SPEC)
    return path, truth


def truth_steps(truth):
    kin = TrialKinematics(
        time_s=truth.time_s,
        com_m=truth.com_m,
        heel_m=truth.heel_point_m,
        toe_m=truth.toe_point_m,
        forward=truth.forward,
        up=truth.up,
        foot_length_m=truth.foot_length_m,
        foot_length_source="model",
        gap=np.zeros(truth.time_s.size, dtype=bool),
        source="ground truth",
    )
    norm = Normalization(truth.height_m, truth.foot_length_m)
    return steps_from_kinematics(kin, truth.events, norm, 0.9, truth.condition)


def test_hand_made_step_is_exact() -> None:
    """Standing toe still at 0, COM gliding at 1 m/s, swing heel lands 0.1 m ahead."""
    t = np.arange(0.0, 1.0, 0.01)
    fwd, up = np.array([1.0, 0.0, 0.0]), np.array([0.0, 0.0, 1.0])
    com = np.column_stack([-0.3 + t, np.zeros_like(t), np.full_like(t, 1.0)])
    fl = 0.25
    toe_r = np.zeros((t.size, 3))
    heel_r = toe_r - np.array([fl, 0.0, 0.0])
    # left foot swings from behind to land at heel x = 0.1 at t = 0.6
    heel_l = np.column_stack(
        [np.interp(t, [0, 0.6], [-0.6, 0.1]), np.zeros_like(t), np.where(t < 0.6, 0.05, 0.0)]
    )
    toe_l = heel_l + np.array([fl, 0.0, 0.0])
    kin = TrialKinematics(
        t,
        com,
        {"left": heel_l, "right": heel_r},
        {"left": toe_l, "right": toe_r},
        fwd,
        up,
        fl,
        "user",
        np.zeros(t.size, dtype=bool),
        "hand",
    )
    events = [
        Event("left", "toe_off", 0.05),
        Event("left", "heel_strike", 0.6),
        Event("right", "toe_off", 0.8),
    ]
    norm = Normalization(1.8, fl, "user")
    (step,) = steps_from_kinematics(kin, events, norm, 0.95).steps
    assert step.valid, step.reason
    assert step.stance_side is Side.RIGHT
    np.testing.assert_allclose(step.x_nd, (-0.3 + step.time_s) / fl, atol=1e-12)
    np.testing.assert_allclose(step.v_nd, 1.0 / math.sqrt(G * 1.8), rtol=1e-9)
    assert step.gap_nd == pytest.approx(0.1 / fl)
    after = step.time_s >= 0.6
    np.testing.assert_allclose(step.bos_front_nd[~after], 0.0)
    np.testing.assert_allclose(step.bos_front_nd[after], (0.1 + fl) / fl)


def test_file_pipeline_matches_the_ground_truth(synthetic_file) -> None:
    path, truth = synthetic_file
    trial = read_trial(path)
    got = step_states(trial, events=trial.events)
    want = truth_steps(truth)
    assert got.normalization.foot_length_m == pytest.approx(truth.foot_length_m, rel=0.01)
    assert got.normalization.foot_length_source == "measured"
    assert got.normalization.body_height_m == pytest.approx(truth.height_m)
    assert len(got.steps) == len(want.steps) >= 20
    for a, b in zip(got.steps, want.steps, strict=True):
        assert a.valid and b.valid, (a.reason, b.reason)
        assert a.stance_side is b.stance_side
        n = min(a.time_s.size, b.time_s.size)
        # tolerances: COM proxy offset and 6 Hz filtering
        assert np.max(np.abs(a.x_nd[:n] - b.x_nd[:n])) < 0.03
        assert np.max(np.abs(a.v_nd[:n] - b.v_nd[:n])) < 0.03
        assert a.gap_nd == pytest.approx(b.gap_nd, abs=0.03)
        assert a.condition.kind is PerturbationKind.VERTICAL
        assert a.condition.frequency_hz == pytest.approx(1.0, rel=0.02)
        assert a.condition.amplitude_m == pytest.approx(0.01, rel=0.05)
    sides = [s.stance_side for s in got.steps]
    assert all(x is not y for x, y in itertools.pairwise(sides))


def test_detected_events_give_nearly_the_same_states(synthetic_file) -> None:
    path, _ = synthetic_file
    trial = read_trial(path)
    given = step_states(trial, events=trial.events)
    detected = step_states(trial, method="kinematic")
    assert abs(len(detected.steps) - len(given.steps)) <= 1
    assert len(detected.valid_steps) >= len(given.valid_steps) - 1
    assert "events kinematic" in detected.source


def test_long_gap_makes_the_step_invalid_with_its_reason() -> None:
    trial, _ = synthesize(SPEC)
    heel = trial.markers["LFH"].copy()
    heel[500:560] = np.nan  # 0.6 s, far beyond the 0.1 s that are bridged
    gappy = dataclasses.replace(trial, markers={**trial.markers, "LFH": heel})
    states = step_states(gappy, events=trial.events)
    bad = states.invalid_steps
    assert bad and all("marker gap" in s.reason for s in bad)
    t_gap = trial.time_s[500]
    assert any(s.toe_off_time_s <= t_gap <= s.end_time_s for s in bad)
    assert len(states.valid_steps) >= len(states.steps) - 3


def test_missing_heel_strike_is_an_invalid_step() -> None:
    trial, _ = synthesize(SPEC)
    events = list(trial.events)
    drop = [e for e in events if e.event == "heel_strike"][5]
    events.remove(drop)
    states = step_states(trial, events=events)
    bad = states.invalid_steps
    assert len(bad) == 1
    assert "heel strike" in bad[0].reason and math.isnan(bad[0].gap_nd)


def test_missing_height_and_no_walking_are_input_errors() -> None:
    trial, _ = synthesize(SPEC)
    anonymous = dataclasses.replace(trial, subject=Subject())
    with pytest.raises(InputError, match="--height"):
        step_states(anonymous, events=trial.events)
    assert step_states(anonymous, events=trial.events, height_m=1.75).leg_length_m == (
        pytest.approx(0.530 * 1.75)
    )
    with pytest.raises(InputError, match="no step"):
        step_states(trial, events=[e for e in trial.events if e.event == "heel_strike"])


def test_user_foot_length_is_recorded(synthetic_file: tuple[Path, object]) -> None:
    path, _ = synthetic_file
    states = step_states(read_trial(path), foot_length_m=0.25, method="kinematic")
    assert states.normalization.foot_length_m == 0.25
    assert states.normalization.foot_length_source == "user"


def test_a_step_lost_to_a_gap_at_the_end_is_listed_invalid() -> None:
    trial, _ = synthesize(SPEC)
    cut = trial.time_s >= trial.time_s[-1] - 1.5
    heel = trial.markers["RFH"].copy()
    heel[cut] = np.nan
    gappy = dataclasses.replace(trial, markers={**trial.markers, "RFH": heel})
    events = [e for e in trial.events if e.time_s < trial.time_s[cut][0]]
    states = step_states(gappy, events=events)
    last = states.steps[-1]
    assert not last.valid
    assert "no next toe-off" in last.reason and "marker gap" in last.reason
    assert all(s.valid for s in states.steps[:-2])


@pytest.mark.realdata
def test_gappy_plug_in_gait_file_reports_its_lost_step(shared_data: Path) -> None:
    trial = read_trial(shared_data / "overground" / "PlugInC3D.c3d", subject=Subject(1.75, 70.0))
    states = step_states(trial, method="kinematic")
    assert len(states.valid_steps) == 4
    (bad,) = states.invalid_steps
    assert "marker gap" in bad.reason
    assert "0.530 H" in states.source  # no leg length in the file


def test_states_do_not_depend_on_the_lab_axes_or_the_clock_offset() -> None:
    """Rotating the lab (walking along +x, y up) or delaying the file's first frame
    changes nothing in the normalized states."""
    spec = dataclasses.replace(SPEC, duration_s=8.0)
    trial, _ = synthesize(spec)
    base = step_states(trial, events=trial.events)
    # lab rotated: x <- -y (forward), y <- z (up), z <- x
    rot = np.array([[0.0, -1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]])
    turned = dataclasses.replace(
        trial, markers={k: v @ rot.T for k, v in trial.markers.items()}, path="turned"
    )
    later, _ = synthesize(dataclasses.replace(spec, first_frame=spec.first_frame + 700))
    for other in (
        step_states(turned, events=trial.events),
        step_states(later, events=later.events),
    ):
        assert len(other.steps) == len(base.steps)
        for a, b in zip(base.steps, other.steps, strict=True):
            np.testing.assert_allclose(a.x_nd, b.x_nd, atol=1e-9)
            np.testing.assert_allclose(a.v_nd, b.v_nd, atol=1e-9)
            assert a.gap_nd == pytest.approx(b.gap_nd, abs=1e-9)
    shifted = step_states(later, events=later.events)
    assert shifted.steps[0].toe_off_time_s == pytest.approx(base.steps[0].toe_off_time_s + 7.0)


def test_a_given_platform_motion_replaces_the_trials_own(synthetic_file) -> None:
    """``platform``: the motion the caller derived is the one the steps' conditions read;
    None reads none; by default the trial's platform markers are read."""
    from gaitfsr.mocap.platform import trial_platform_motion

    path, truth = synthetic_file
    trial = read_trial(path)
    own = step_states(trial, events=trial.events)
    given = step_states(trial, events=trial.events, platform=trial_platform_motion(trial))
    none = step_states(trial, events=trial.events, platform=None)
    assert [s.condition for s in given.steps] == [s.condition for s in own.steps]
    assert {s.condition.kind for s in own.valid_steps} == {truth.condition.kind}
    assert {s.condition.kind for s in none.steps} == {PerturbationKind.NONE}
    for a, b in zip(own.steps, none.steps, strict=True):  # the states do not depend on it
        np.testing.assert_array_equal(a.x_nd, b.x_nd)
        np.testing.assert_array_equal(a.v_nd, b.v_nd)
