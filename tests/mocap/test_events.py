"""Event detectors on analytic signals and on transformed synthetic trials."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from gaitfsr.errors import InputError
from gaitfsr.mocap.events import (
    EventMethod,
    ForcePlateDetector,
    contact_intervals,
    detect_events,
    heel_impact_times,
    zeni_times,
)
from gaitfsr.mocap.io.trial import ForcePlate, Trial
from gaitfsr.mocap.markersets import THESIS_PLATES, FootMarkers
from gaitfsr.mocap.synthetic import SyntheticSpec, synthesize
from gaitfsr.model.perturbation import Axis, Perturbation, Sinusoid

SPEC = SyntheticSpec(duration_s=10.0, seed=11)


def test_contact_intervals_interpolate_crossings_above_the_baseline() -> None:
    t = np.arange(0.0, 2.0, 0.001)
    base = -7.0
    # trapezoid: ramps 0.2-0.3 s up to 500 N, holds, ramps down 0.9-1.0 s
    f = np.interp(t, [0, 0.2, 0.3, 0.9, 1.0, 2.0], [0, 0, 500, 500, 0, 0]) + base
    ((start, end, seen0, seen1),) = contact_intervals(t, f)
    assert seen0 and seen1
    assert start == pytest.approx(0.2 + 0.1 * 20 / 500, abs=1e-6)  # 20 N above baseline
    assert end == pytest.approx(1.0 - 0.1 * 15 / 500, abs=1e-6)  # 15 N (hysteresis)


def test_hysteresis_keeps_noise_from_chattering(rng: np.random.Generator) -> None:
    t = np.arange(0.0, 1.0, 0.001)
    f = np.where((t > 0.2) & (t < 0.8), 300.0, 0.0) + rng.uniform(-4, 4, t.size)
    mid = (t > 0.5) & (t < 0.55)
    f[mid] = 17.0 + rng.uniform(-1.5, 1.5, int(mid.sum()))  # between the thresholds
    assert len(contact_intervals(t, f)) == 1


def test_contact_on_at_the_first_sample_is_not_an_event() -> None:
    t = np.arange(0.0, 1.0, 0.001)
    f = np.where(t < 0.4, 400.0, 0.0)
    f[-1] = 0.0
    ((_, end, seen0, seen1),) = contact_intervals(t, f)
    assert not seen0 and seen1
    assert end == pytest.approx(0.4, abs=1e-3)


def test_zeni_times_find_subframe_extrema() -> None:
    t = np.arange(0.0, 5.0, 0.01)
    f = 0.93
    heel = 0.3 * np.sin(2 * math.pi * f * t)
    toe = 0.3 * np.sin(2 * math.pi * f * t - 2.0)
    hs, to = zeni_times(t, heel, toe, 0.5)
    expected_hs = (0.25 + np.arange(hs.size)) / f
    np.testing.assert_allclose(hs, expected_hs, atol=2e-4)
    expected_to = ((0.75 + 2.0 / (2 * math.pi)) % 1.0 + np.arange(to.size)) / f
    np.testing.assert_allclose(to, expected_to, atol=2e-4)


def test_heel_impact_is_where_the_descent_ends() -> None:
    t = np.arange(0.0, 1.0, 0.002)
    t_land = 0.4237
    height = np.where(t < t_land, 0.05 + 0.4 * (t_land - t), 0.05)  # lands at 0.4 m/s
    height = height + 0.001 * np.sin(40 * t) * (t > t_land + 0.05)
    got = heel_impact_times(t, height, np.array([0.3]), 0.3)
    assert got[0] == pytest.approx(t_land, abs=0.004)  # resolution: two samples


def shifted(trial: Trial, velocity: np.ndarray) -> Trial:
    """The same walking seen from a frame moving at constant ``velocity`` (m/s): the
    treadmill's belt becomes the ground (and the platform markers go: no platform)."""
    dt = (trial.time_s - trial.time_s[0])[:, None]
    markers = {k: v + dt * velocity for k, v in trial.markers.items() if not k.startswith("PLT")}
    return dataclasses.replace(trial, markers=markers)


@pytest.mark.parametrize(
    "method", [EventMethod.ZENI, EventMethod.KINEMATIC, EventMethod.FOOT_VELOCITY]
)
def test_kinematic_events_do_not_depend_on_the_belt(method: EventMethod) -> None:
    """Treadmill vs overground: a constant-velocity frame change leaves events alone."""
    trial, truth = synthesize(SPEC)
    overground = shifted(trial, truth.forward * truth.belt_speed_m_s)
    a = detect_events(trial, method)
    b = detect_events(overground, method)
    assert len(a) == len(b)
    for x, y in zip(a, b, strict=True):
        assert (x.side, x.event) == (y.side, y.event)
        assert x.time_s == pytest.approx(y.time_s, abs=2e-3)


@pytest.mark.parametrize(
    ("method", "tol_max_s", "tol_median_s"),
    [
        (EventMethod.ZENI, 0.006, 0.003),
        (EventMethod.FOOT_VELOCITY, 0.006, 0.003),
        (EventMethod.KINEMATIC, 0.03, 0.005),
    ],
)
def test_events_on_a_moving_platform_match_the_still_ones(
    method: EventMethod, tol_max_s: float, tol_median_s: float
) -> None:
    """Same gait, same noise; 2.5 cm at 3 Hz vertical plus 3 deg at 1.3 Hz pitch.

    The heel-impact criterion's zero crossing is flat on synthetic heels (they roll on
    gently after landing), hence its looser maximum.
    """
    still, _ = synthesize(SPEC)
    moving = Perturbation(
        (Sinusoid(Axis.VERTICAL, 0.025, 3.0), Sinusoid(Axis.PITCH, math.radians(3.0), 1.3))
    )
    shaken, _ = synthesize(dataclasses.replace(SPEC, perturbation=moving))
    a = detect_events(still, method)
    b = detect_events(shaken, method)
    assert len(a) == len(b)
    diffs = np.array([abs(x.time_s - y.time_s) for x, y in zip(a, b, strict=True)])
    assert diffs.max() < tol_max_s
    assert np.median(diffs) < tol_median_s


def test_a_trial_without_walking_is_an_input_error() -> None:
    trial, _ = synthesize(SPEC)
    still = {k: np.repeat(v[:1], trial.n_frames, axis=0) for k, v in trial.markers.items()}
    standing = dataclasses.replace(trial, markers=still, path="standing.c3d")
    for method in (EventMethod.KINEMATIC, EventMethod.AUTO):
        with pytest.raises(InputError, match=r"standing\.c3d: no walking"):
            detect_events(standing, method)


def test_bad_method_and_missing_plates_are_input_errors() -> None:
    trial, _ = synthesize(SPEC)
    with pytest.raises(InputError, match="unknown event method"):
        detect_events(trial, "zenith")
    with pytest.raises(InputError, match="no force plates"):
        ForcePlateDetector().detect(trial)


def test_forceplate_side_comes_from_the_foot_over_the_cop() -> None:
    """A plate under the left foot only: its contacts become left events at the truth."""
    trial, truth = synthesize(SPEC)
    t_an = np.arange(trial.time_s[0], trial.time_s[-1], 0.001)
    left = [e for e in truth.events if e.side == "left"]
    fz = np.zeros_like(t_an)
    cop = np.zeros((t_an.size, 3))
    mid = 0.5 * (truth.heel_point_m["left"] + truth.toe_point_m["left"])
    for k in range(3):
        cop[:, k] = np.interp(t_an, truth.time_s, mid[:, k])
    hs = [e.time_s for e in left if e.event == "heel_strike"]
    for h in hs:
        to = min((e.time_s for e in left if e.event == "toe_off" and e.time_s > h), default=None)
        if to is None:
            continue
        on = (t_an >= h) & (t_an <= to)
        fz[on] = 700.0 * np.sin(math.pi * (t_an[on] - h) / (to - h)) ** 0.3
    plate = ForcePlate(t_an, np.outer(fz, truth.up), cop)
    events = ForcePlateDetector().detect(dataclasses.replace(trial, force_plates=(plate,)))
    assert {e.side for e in events} == {"left"}
    got = sorted(e.time_s for e in events if e.event == "heel_strike")
    want = [h for h in hs if h > trial.time_s[0]]
    np.testing.assert_allclose(got, want[: len(got)], atol=0.003)
    assert len(got) >= len(want) - 1


def test_merge_prefers_plates_fills_holes_and_never_doubles_a_stride() -> None:
    from gaitfsr.mocap.events import merge_events
    from gaitfsr.mocap.io.trial import Event

    kin = [
        Event("left", "heel_strike", 1.00, "kinematic"),
        Event("left", "heel_strike", 2.10, "kinematic"),
    ]
    plates = [
        Event("left", "heel_strike", 1.02, "forceplate"),  # refines the first
        Event("left", "heel_strike", 2.40, "forceplate"),  # spurious: 0.3 s from a stride
        Event("left", "heel_strike", 3.20, "forceplate"),  # fills a hole
    ]
    merged = merge_events(plates, kin)
    assert [(e.time_s, e.source) for e in merged] == [
        (1.02, "forceplate"),
        (2.10, "kinematic"),
        (3.20, "forceplate"),
    ]


def test_events_do_not_depend_on_the_lab_axes() -> None:
    trial, _ = synthesize(SPEC)
    rot = np.array([[0.0, -1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]])  # +x fwd, y up
    turned = dataclasses.replace(trial, markers={k: v @ rot.T for k, v in trial.markers.items()})
    for method in (EventMethod.KINEMATIC, EventMethod.FOOT_VELOCITY):
        a, b = detect_events(trial, method), detect_events(turned, method)
        assert [(e.side, e.event) for e in a] == [(e.side, e.event) for e in b]
        np.testing.assert_allclose([e.time_s for e in a], [e.time_s for e in b], atol=1e-6)


def test_a_plate_shared_by_both_feet_splits_the_force_by_the_cop() -> None:
    """Left stance on a plate that the right heel lands on before the left toe-off (a
    crossover): the COP is the force-weighted mean of the left toe and the right heel;
    the left toe-off is where the left share falls below 15 N."""
    trial, truth = synthesize(SPEC)
    hs_l = next(e.time_s for e in truth.events if e.side == "left" and e.event == "heel_strike")
    to_l = next(
        e.time_s
        for e in truth.events
        if e.side == "left" and e.event == "toe_off" and e.time_s > hs_l
    )
    hs_r = next(
        e.time_s
        for e in truth.events
        if e.side == "right" and e.event == "heel_strike" and e.time_s > hs_l
    )
    assert hs_r < to_l
    t = np.arange(trial.time_s[0], trial.time_s[-1], 0.001)
    f_left = np.where(
        (t >= hs_l) & (t <= to_l),
        600 * np.clip(np.sin(np.pi * (t - hs_l) / (to_l - hs_l)), 0, 1) ** 0.5,
        0,
    )
    f_right = np.where(t >= hs_r, np.minimum(400.0, 4000.0 * (t - hs_r)), 0.0)
    f_right[t > to_l + 0.3] = 0.0

    def at(name: str) -> np.ndarray:
        return np.column_stack(
            [np.interp(t, trial.time_s, trial.markers[name][:, k]) for k in range(3)]
        )

    total = f_left + f_right
    with np.errstate(invalid="ignore"):
        cop = (f_left[:, None] * at("LFA") + f_right[:, None] * at("RFH")) / total[:, None]
    cop[total <= 0] = np.nan
    plate = ForcePlate(t, np.outer(total, truth.up), cop)
    events = ForcePlateDetector().detect(dataclasses.replace(trial, force_plates=(plate,)))
    got_to = [e.time_s for e in events if e.side == "left" and e.event == "toe_off"]
    got_hs = [e.time_s for e in events if e.side == "left" and e.event == "heel_strike"]
    assert got_hs == [
        pytest.approx(hs_l + (to_l - hs_l) / np.pi * np.arcsin((20 / 600) ** 2), abs=2e-3)
    ]
    expected_to = to_l - (to_l - hs_l) / np.pi * np.arcsin((15 / 600) ** 2)
    assert got_to == [pytest.approx(expected_to, abs=5e-3)]
    assert not [e for e in events if e.side == "right"]  # the crossover foot gives nothing


def test_events_read_the_labels_of_the_marker_set_they_are_given() -> None:
    """A trial whose markers carry a lab's own names gives the preset trial's events
    when the detector is given a marker set saying which label plays which role."""
    trial, _ = synthesize(SPEC)
    own = {name: f"LAB_{name}" for name in trial.markers}
    renamed = dataclasses.replace(
        trial, markers={own[k]: v for k, v in trial.markers.items()}, force_plates=()
    )

    def mine(names: tuple[str, ...]) -> tuple[str, ...]:
        return tuple(own.get(n, n) for n in names)

    def foot(f: FootMarkers) -> FootMarkers:
        return FootMarkers(heel=mine(f.heel), toe=mine(f.toe), cluster=mine(f.cluster))

    lab_set = dataclasses.replace(
        THESIS_PLATES,
        name="my-lab",
        left=foot(THESIS_PLATES.left),
        right=foot(THESIS_PLATES.right),
        sacrum=tuple(mine(g) for g in THESIS_PLATES.sacrum),
        platform=mine(THESIS_PLATES.platform),
    )
    expected = detect_events(dataclasses.replace(trial, force_plates=()), EventMethod.KINEMATIC)
    got = detect_events(renamed, EventMethod.KINEMATIC, lab_set)
    assert [(e.side, e.event) for e in got] == [(e.side, e.event) for e in expected]
    np.testing.assert_allclose([e.time_s for e in got], [e.time_s for e in expected], atol=1e-12)
    with pytest.raises(InputError, match="no left heel marker"):
        detect_events(renamed, EventMethod.KINEMATIC)  # the preset's labels are not there
