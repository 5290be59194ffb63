"""C3D import against the real recordings in ../shared/data (read in place)."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from gaitfsr.errors import InputError, InputWarning
from gaitfsr.mocap.io.c3d import Backend, Isolation, check_c3d_structure, read_trial

pytestmark = pytest.mark.realdata

ALL_FILES = [
    "treadmill/treadmill_events.c3d",
    "treadmill/treadmill_no_events.c3d",
    "overground/FunctionalWalk.c3d",
    "overground/PiG_Motion-FlatFoot-Full.c3d",
    "overground/PlugInC3D.c3d",
    "overground/walkNorm_NP1001a16.c3d",
    "overground/walkNorm_NP1002a07.c3d",
    "overground/walkNorm_NP1003a09.c3d",
    "overground/walkNorm_NP1004a05.c3d",
]


@pytest.mark.parametrize("name", ALL_FILES)
def test_every_file_loads_in_metres_on_its_own_clock(shared_data: Path, name: str) -> None:
    trial = read_trial(shared_data / name)
    assert trial.n_frames > 100
    # time_s is first_frame / rate: evenly spaced at the file's rate
    np.testing.assert_allclose(np.diff(trial.time_s), 1.0 / trial.rate_hz, rtol=1e-9)
    # events (absolute C3D times) fall inside the recorded frames
    for ev in trial.events:
        assert trial.time_s[0] - 1e-6 <= ev.time_s <= trial.time_s[-1] + 1e-6
    # marker heights in metres: heels near the floor, pelvis around 0.5-1.2 m up
    heel = next(trial.markers[n] for n in ("LHEE", "RHEE") if n in trial.markers)
    assert 0.0 < np.nanmedian(np.abs(heel).max(axis=1)) < 20.0
    z_heel = np.nanmedian(heel[:, 2])
    assert -0.05 < z_heel < 0.2


def test_treadmill_metadata_events_and_plates(shared_data: Path) -> None:
    trial = read_trial(shared_data / "treadmill/treadmill_events.c3d")
    assert trial.rate_hz == 100.0
    assert trial.n_frames == 1206
    assert trial.time_s[0] == pytest.approx(0.44)  # ezc3d first frame 44 (TRIAL start 45)
    assert trial.subject.height_m == pytest.approx(1.7197, abs=1e-3)
    assert trial.subject.mass_kg == pytest.approx(55.33, abs=1e-2)
    assert trial.subject.left_leg_length_m == pytest.approx(0.8987, abs=1e-3)
    assert len(trial.events) == 43
    kinds = {(e.side, e.event) for e in trial.events}
    assert kinds == {(s, k) for s in ("left", "right") for k in ("heel_strike", "toe_off")}
    assert all(e.source in ("file:Foot Strike", "file:Foot Off") for e in trial.events)
    assert len(trial.force_plates) == 2
    plate = trial.force_plates[0]
    assert plate.force_n.shape == (12060, 3)
    np.testing.assert_allclose(np.diff(plate.time_s[:3]), 1e-3)
    # body weight ~ 55 kg * g shared by the two plates during walking
    total_fz = np.abs(sum(p.force_n[:, 2] for p in trial.force_plates))
    assert np.median(total_fz) == pytest.approx(55.33 * 9.81, rel=0.1)
    assert "CentreOfMass" not in trial.markers
    assert "PELO" in trial.points and "PELO" not in trial.markers


def test_labels2_and_measured_events(shared_data: Path) -> None:
    trial = read_trial(shared_data / "overground/walkNorm_NP1004a05.c3d")
    # LHEE/RHEE live in LABELS2 of this file
    assert "RHEE" in trial.markers
    sources = sorted(e.source for e in trial.events)
    assert sources == ["file:eFO", "file:eFS", "file:mFO", "file:mFS"]
    assert trial.subject.height_m == pytest.approx(1.385)


def test_dec_file_without_metadata(shared_data: Path) -> None:
    trial = read_trial(shared_data / "overground/PlugInC3D.c3d")  # DEC processor type
    assert trial.rate_hz == 60.0
    assert trial.subject.height_m is None and trial.subject.mass_kg is None
    gap = np.isnan(trial.markers["LHEE"][:, 0]).mean()
    assert gap == pytest.approx(0.41, abs=0.01)


def test_child_and_in_process_agree(shared_data: Path) -> None:
    path = shared_data / "overground/PiG_Motion-FlatFoot-Full.c3d"
    a = read_trial(path, backend=Backend.EZC3D, isolation=Isolation.CHILD)
    b = read_trial(path, backend=Backend.EZC3D, isolation=Isolation.IN_PROCESS)
    assert a.markers.keys() == b.markers.keys()
    for k in a.markers:
        np.testing.assert_array_equal(a.markers[k], b.markers[k])
    assert a.events == b.events


@pytest.mark.parametrize("name", ALL_FILES)
def test_numpy_reader_matches_ezc3d(shared_data: Path, name: str) -> None:
    """Our numpy data reader against ezc3d, the reference implementation."""
    ours = read_trial(shared_data / name)
    ref = read_trial(shared_data / name, backend=Backend.EZC3D, isolation=Isolation.IN_PROCESS)
    assert ours.markers.keys() == ref.markers.keys() and ours.points.keys() == ref.points.keys()
    for k in ref.markers:
        np.testing.assert_allclose(ours.markers[k], ref.markers[k], rtol=1e-12, atol=1e-12)
    for k in ref.points:
        np.testing.assert_allclose(ours.points[k], ref.points[k], rtol=1e-12, atol=1e-12)
    np.testing.assert_array_equal(ours.time_s, ref.time_s)
    assert ours.rate_hz == ref.rate_hz and ours.analog_rate_hz == ref.analog_rate_hz
    assert ours.events == ref.events and ours.subject == ref.subject
    assert ours.analogs.keys() == ref.analogs.keys()
    for k in ref.analogs:
        np.testing.assert_allclose(ours.analogs[k], ref.analogs[k], rtol=1e-12, atol=1e-9)
    for a, b in zip(ours.force_plates, ref.force_plates, strict=True):
        np.testing.assert_allclose(a.force_n, b.force_n, atol=1e-9)


def test_structure_check_reports_truncation(shared_data: Path, tmp_path: Path) -> None:
    data = (shared_data / "overground/PlugInC3D.c3d").read_bytes()
    layout = check_c3d_structure(shared_data / "overground/PlugInC3D.c3d")
    assert layout.processor == "dec" and layout.n_frames == 281
    bad = tmp_path / "cut.c3d"
    bad.write_bytes(data[: len(data) // 2])
    with pytest.raises(InputError, match="truncated"):
        read_trial(bad)


def test_not_a_c3d_file(tmp_path: Path) -> None:
    bad = tmp_path / "notes.c3d"
    bad.write_bytes(b"hello" * 400)
    with pytest.raises(InputError, match="not a C3D file"):
        read_trial(bad)
    with pytest.raises(InputError, match="no such file"):
        read_trial(tmp_path / "missing.c3d")


@pytest.mark.parametrize(
    "name", ["treadmill/treadmill_events.c3d", "overground/walkNorm_NP1003a09.c3d"]
)
def test_vectorized_plates_match_ezc3d_extraction(shared_data: Path, name: str) -> None:
    """Our type-2/4 plate computation against ezc3d's own force-plate module."""
    from gaitfsr.mocap.io.c3d import _plates, _raw_c3d

    path = str(shared_data / name)
    trial = read_trial(path)
    raw = _raw_c3d(path, True)
    reference = _plates(path, raw["platforms"], trial.time_s[0], raw["analog_rate"])
    assert len(reference) == len(trial.force_plates) >= 2
    n_loaded = 0
    for ours, ref in zip(trial.force_plates, reference, strict=True):
        np.testing.assert_allclose(ours.force_n, ref.force_n, atol=1e-9)
        loaded = np.abs(ours.force_n[:, 2]) > 20.0
        n_loaded += int(loaded.sum())
        np.testing.assert_allclose(ours.cop_m[loaded], ref.cop_m[loaded], atol=1e-9)
        assert np.isnan(ours.cop_m[np.abs(ours.force_n[:, 2]) < 10.0]).all()
    assert n_loaded > 300


def _rewrite(shared_data: Path, tmp_path: Path, edit: str) -> Path:
    """A copy of a real file re-written by ezc3d after one edit."""
    import ezc3d

    c = ezc3d.c3d(str(shared_data / "overground/PiG_Motion-FlatFoot-Full.c3d"))
    if edit == "metres-labelled-mm":
        pts = c["data"]["points"]
        pts[:3] /= 1000.0
        c["data"]["points"] = pts
    elif edit == "height-in-metres":
        c["parameters"]["PROCESSING"]["Height"]["value"] = np.array([1.505])
    elif edit == "unknown-unit":
        c["parameters"]["POINT"]["UNITS"]["value"] = ["furlong"]
    out = tmp_path / f"{edit}.c3d"
    c.write(str(out))
    return out


@pytest.mark.parametrize(
    ("edit", "match"),
    [
        ("metres-labelled-mm", "metres labelled as mm"),
        ("height-in-metres", "PROCESSING:HEIGHT = 1.505 mm"),
        ("unknown-unit", "POINT:UNITS = 'furlong'"),
    ],
)
def test_unit_mix_ups_are_named(shared_data: Path, tmp_path: Path, edit: str, match: str) -> None:
    path = _rewrite(shared_data, tmp_path, edit)
    with pytest.raises(InputError, match=match) as info:
        read_trial(path)
    assert str(path) in str(info.value)
    if edit == "height-in-metres":  # an explicit subject replaces the bad metadata
        from gaitfsr.mocap.io.trial import Subject

        trial = read_trial(path, subject=Subject(height_m=1.505, mass_kg=47.5))
        assert trial.subject.height_m == 1.505


# --------------------------------------------------------------------------- frame range
# The header's frame range, POINT:FRAMES, Vicon's TRIAL range and the data section's length
# all say how many frames there are, and the first frame sets the clock of EVENT:TIMES.

PLUG_IN = "overground/PlugInC3D.c3d"  # 281 frames at 60 Hz, TRIAL 1..281, 8 events


def _same_trial(a: object, b: object) -> None:
    from gaitfsr.mocap.io.trial import Trial

    assert isinstance(a, Trial) and isinstance(b, Trial)
    assert a.n_frames == b.n_frames and a.rate_hz == b.rate_hz
    np.testing.assert_array_equal(a.time_s, b.time_s)
    assert a.markers.keys() == b.markers.keys()
    for k in a.markers:
        np.testing.assert_array_equal(a.markers[k], b.markers[k])
    assert a.events == b.events


@pytest.mark.parametrize("no_trial", [False, True])
def test_a_stale_header_last_frame_is_outvoted_with_a_warning(
    shared_data: Path, edit_c3d: Callable[..., Path], no_trial: bool
) -> None:
    original = read_trial(shared_data / PLUG_IN)
    path = edit_c3d(PLUG_IN, last=100, no_trial=no_trial)
    with pytest.warns(InputWarning, match=r"frame counts disagree .*header 1\.\.100 = 100"):
        trial = read_trial(path)
    _same_trial(trial, original)
    assert len(trial.notes) == 1 and str(path) in trial.notes[0]
    assert "read 281 frames, the count of POINT:FRAMES" in trial.notes[0]
    if no_trial:  # the header is the only source of the first frame, and the note says so
        assert "first frame 1 from the header, the only one given" in trial.notes[0]
    with pytest.warns(InputWarning):  # ezc3d believes POINT:FRAMES too: the same trial
        _same_trial(read_trial(path, backend=Backend.EZC3D), original)


@pytest.mark.filterwarnings("ignore::gaitfsr.errors.InputWarning")  # those not matched
@pytest.mark.parametrize(("first", "last"), [(60000, 281), (0, 0), (200, 281)])
def test_a_header_first_frame_that_is_not_the_data_s(
    shared_data: Path, edit_c3d: Callable[..., Path], first: int, last: int
) -> None:
    original = read_trial(shared_data / PLUG_IN)
    with pytest.warns(InputWarning, match="first frame 1 from TRIAL:ACTUAL_START_FIELD"):
        trial = read_trial(edit_c3d(PLUG_IN, first=first, last=last))
    _same_trial(trial, original)  # same clock: the events are where they were
    # without a TRIAL range nothing says where the data start
    path = edit_c3d(PLUG_IN, first=first, last=last, no_trial=True)
    if first == 200:  # a range that is not the data's but could be the clock's
        with pytest.warns(InputWarning, match="first frame 200 from the header"):
            read_trial(path)
        return
    with pytest.raises(InputError, match=r"first frame of the 281 cannot be told") as info:
        read_trial(path)
    assert str(path) in str(info.value) and f"header {first}..{last}" in str(info.value)
    assert "1 frames" not in str(info.value)


def test_point_frames_outvoted_by_the_header_and_the_data(
    shared_data: Path, edit_c3d: Callable[..., Path]
) -> None:
    original = read_trial(shared_data / PLUG_IN)
    for frames in (100, 500, 0):
        path = edit_c3d(PLUG_IN, frames=frames)
        with pytest.warns(InputWarning, match=rf"POINT:FRAMES {frames}, header 1\.\.281 = 281"):
            _same_trial(read_trial(path), original)
    # ezc3d reads POINT:FRAMES' 100 frames: refused rather than a different trial
    with pytest.raises(InputError, match="ezc3d read 100 frames"):
        read_trial(edit_c3d(PLUG_IN, frames=100), backend=Backend.EZC3D)


def test_frame_counts_the_data_cannot_settle_are_an_error(edit_c3d: Callable[..., Path]) -> None:
    path = edit_c3d(PLUG_IN, last=100, frames=200, no_trial=True)
    with pytest.raises(
        InputError,
        match=r"frame counts disagree \(POINT:FRAMES 200, header 1\.\.100 = 100, data section "
        r"281\) and the data section settles none",
    ):
        read_trial(path)
    # header and POINT:FRAMES agree on 100, the data hold 281: the declared 100 are read
    with pytest.warns(InputWarning, match=r"data section holds more frames than declared"):
        trial = read_trial(edit_c3d(PLUG_IN, last=100, frames=100, no_trial=True))
    assert trial.n_frames == 100


def test_header_and_trial_ranges_of_the_same_length_but_different_starts(
    edit_c3d: Callable[..., Path],
) -> None:
    with pytest.raises(InputError, match=r"header 5\.\.285, TRIAL 1\.\.281"):
        read_trial(edit_c3d(PLUG_IN, first=5, last=285))


@pytest.mark.parametrize(
    ("fields", "match"),
    [
        ({"point_rate": 120.0}, r"header's frame rate is 60 Hz but POINT:RATE says 120 Hz"),
        ({"header_rate": 120.0, "point_rate": 120.0}, r"give 2400 Hz analog, ANALOG:RATE says"),
    ],
)
def test_rates_that_disagree_are_an_error(
    edit_c3d: Callable[..., Path], fields: dict[str, float], match: str
) -> None:
    with pytest.raises(InputError, match=match):
        read_trial(edit_c3d(PLUG_IN, **fields))


def test_events_on_another_clock_are_ignored_with_a_warning(
    edit_c3d: Callable[..., Path],
) -> None:
    # a consistent range 1001..1281 without TRIAL: the data start at 16.7 s, the events
    # (1.1-3.1 s) were recorded on another clock
    path = edit_c3d(PLUG_IN, first=1001, last=1281, no_trial=True)
    with pytest.warns(InputWarning, match=r"none of the file's 8 events .* were ignored"):
        trial = read_trial(path)
    assert trial.events == () and trial.time_s[0] == pytest.approx(1000 / 60)


def test_a_folder_given_as_a_trial(tmp_path: Path) -> None:
    with pytest.raises(InputError, match=r"is a folder, not a trial file"):
        read_trial(tmp_path)
