"""Event timing on the shared real recordings, against the files' own events.

Pinned at the accuracy reached (small margin) so it cannot silently get worse. The
kinematic detector is the independent test; force-plate detection is reported too.
Figures (ms) are in docs/events.md.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from gaitfsr.errors import InputError
from gaitfsr.mocap.events import HEEL_STRIKE, TOE_OFF, EventMethod, detect_events
from gaitfsr.mocap.io.c3d import read_trial
from gaitfsr.mocap.io.trial import Event, Trial

pytestmark = pytest.mark.realdata

CHILDREN = ("NP1001a16", "NP1002a07", "NP1003a09", "NP1004a05")


def errors_ms(detected: tuple[Event, ...], reference: list[Event], kind: str) -> np.ndarray:
    """Detected minus reference (ms) for each reference event of ``kind`` matched
    within 150 ms to a detected event of the same side."""
    out = []
    for ref in reference:
        if ref.event != kind:
            continue
        cands = np.array([e.time_s for e in detected if e.side == ref.side and e.event == kind])
        if cands.size:
            d = cands[np.argmin(np.abs(cands - ref.time_s))] - ref.time_s
            if abs(d) < 0.15:
                out.append(1000.0 * d)
    return np.asarray(out)


@pytest.fixture(scope="module")
def treadmill(shared_data: Path) -> tuple[Trial, list[Event]]:
    trial = read_trial(shared_data / "treadmill" / "treadmill_no_events.c3d")
    assert trial.events == ()
    reference = list(read_trial(shared_data / "treadmill" / "treadmill_events.c3d").events)
    return trial, reference


@pytest.fixture(scope="module")
def children(shared_data: Path) -> list[tuple[Trial, list[Event]]]:
    out = []
    for name in CHILDREN:
        trial = read_trial(shared_data / "overground" / f"walkNorm_{name}.c3d")
        ref = [e for e in trial.events if e.source in ("file:mFS", "file:mFO")]
        assert len(ref) == 2
        out.append((trial, ref))
    return out


# (method, kind) -> (min matched, max MAE ms, max |bias| ms)
TREADMILL_PINS = {
    ("kinematic", HEEL_STRIKE): (22, 12.0, 9.0),
    ("kinematic", TOE_OFF): (21, 6.0, 5.0),
    ("forceplate", HEEL_STRIKE): (20, 11.0, 7.0),
    ("forceplate", TOE_OFF): (20, 24.0, 21.0),
}
CHILDREN_PINS = {
    ("kinematic", HEEL_STRIKE): (4, 17.0, 17.0),
    ("kinematic", TOE_OFF): (4, 15.0, 15.0),
    ("forceplate", HEEL_STRIKE): (4, 19.0, 19.0),
    ("forceplate", TOE_OFF): (4, 25.0, 25.0),
}


@pytest.mark.parametrize(("method", "kind"), list(TREADMILL_PINS))
def test_treadmill_event_timing(
    treadmill: tuple[Trial, list[Event]], method: str, kind: str
) -> None:
    trial, reference = treadmill
    err = errors_ms(detect_events(trial, method), reference, kind)
    n_min, mae_max, bias_max = TREADMILL_PINS[(method, kind)]
    assert err.size >= n_min
    assert np.mean(np.abs(err)) <= mae_max
    assert abs(np.mean(err)) <= bias_max


@pytest.mark.parametrize(("method", "kind"), list(CHILDREN_PINS))
def test_children_event_timing(
    children: list[tuple[Trial, list[Event]]], method: str, kind: str
) -> None:
    err = np.concatenate(
        [errors_ms(detect_events(trial, method), ref, kind) for trial, ref in children]
    )
    n_min, mae_max, bias_max = CHILDREN_PINS[(method, kind)]
    assert err.size >= n_min
    assert np.mean(np.abs(err)) <= mae_max
    assert abs(np.mean(err)) <= bias_max


def test_kinematic_beats_published_zeni_on_the_treadmill(
    treadmill: tuple[Trial, list[Event]],
) -> None:
    trial, reference = treadmill
    zeni = errors_ms(detect_events(trial, EventMethod.ZENI), reference, HEEL_STRIKE)
    ours = errors_ms(detect_events(trial, EventMethod.KINEMATIC), reference, HEEL_STRIKE)
    assert np.mean(zeni) < -20.0  # Zeni's heel strike is early here, as published
    assert np.mean(np.abs(ours)) < 0.5 * np.mean(np.abs(zeni))


def test_forceplate_sides_follow_the_feet(treadmill: tuple[Trial, list[Event]]) -> None:
    trial, reference = treadmill
    events = detect_events(trial, EventMethod.FORCEPLATE)
    # every detected heel strike lies within 40 ms of a reference one of the same side
    for e in events:
        if e.event == HEEL_STRIKE:
            same = [r.time_s for r in reference if r.side == e.side and r.event == HEEL_STRIKE]
            assert min(abs(np.array(same) - e.time_s)) < 0.04


def test_auto_prefers_plates_and_fills_in_with_kinematics(
    treadmill: tuple[Trial, list[Event]],
) -> None:
    trial, reference = treadmill
    events = detect_events(trial, EventMethod.AUTO)
    sources = {e.source for e in events}
    assert sources == {"forceplate", "kinematic"}
    assert len(events) == len(reference)


def test_empty_sacrum_gives_way_to_the_pelvis_markers(shared_data: Path) -> None:
    """FunctionalWalk.c3d has a SACR label that is NaN in every frame beside real PSIS/ASIS
    markers: kinematic detection uses those, and finds both feet's events near the file's."""
    trial = read_trial(shared_data / "overground" / "FunctionalWalk.c3d")
    assert not np.isfinite(trial.markers["SACR"]).any()
    found = detect_events(trial, EventMethod.KINEMATIC)
    reference = [e for e in trial.events if e.event in (HEEL_STRIKE, TOE_OFF)]
    assert {e.side for e in found} == {"left", "right"}
    for ref in reference:
        near = [e for e in found if e.side == ref.side and e.event == ref.event]
        assert near and min(abs(e.time_s - ref.time_s) for e in near) < 0.05, ref


def test_all_nan_foot_marker_error_names_file_and_marker(shared_data: Path) -> None:
    import dataclasses

    trial = read_trial(shared_data / "overground" / "FunctionalWalk.c3d")
    markers = dict(trial.markers)
    markers["LHEE"] = np.full_like(markers["LHEE"], np.nan)
    with pytest.raises(InputError, match=r"FunctionalWalk\.c3d: the left heel marker \(LHEE\)"):
        detect_events(dataclasses.replace(trial, markers=markers), EventMethod.KINEMATIC)
