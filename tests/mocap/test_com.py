"""COM estimates against the recordings' full-body Plug-in-Gait ``CentreOfMass`` point.

Errors are RMS over the trial, along the detected walking direction, after the same
gap filling and 6 Hz low-pass on both sides. The limits pin the accuracy reached (measured
value + ~15 % margin) so that it cannot silently get worse. The proxy offsets were
measured on walkNorm_NP1001a16, so the other files are held out.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from gaitfsr.errors import InputError
from gaitfsr.mocap.com import ComMethod, com_proxy, estimate_com, segmental_com
from gaitfsr.mocap.filtering import clean_markers, fill_gaps, lowpass
from gaitfsr.mocap.frames import detect_progression
from gaitfsr.mocap.io.c3d import read_trial
from gaitfsr.mocap.markersets import PLUG_IN_GAIT, THESIS_PLATES

pytestmark = pytest.mark.realdata

# file: (pelvis proxy pos mm, vel mm/s), (segmental pos mm, vel mm/s) -- limits
LIMITS = {
    "PiG_Motion-FlatFoot-Full.c3d": ((57.0, 122.0), (28.5, 52.0)),
    "walkNorm_NP1001a16.c3d": ((9.0, 65.5), (3.0, 19.0)),
    "walkNorm_NP1002a07.c3d": ((10.0, 72.5), (5.5, 18.5)),
    "walkNorm_NP1003a09.c3d": ((16.5, 54.0), (9.5, 15.0)),
    "walkNorm_NP1004a05.c3d": ((10.5, 65.5), (6.0, 22.0)),
}


def _errors(shared_data: Path, name: str) -> dict[str, tuple[float, float]]:
    trial = read_trial(shared_data / "overground" / name)
    prog = detect_progression(trial)
    clean, _ = clean_markers(trial.markers, trial.time_s, trial.rate_hz)
    tc = replace(trial, markers=clean)
    ref, _ = fill_gaps(trial.points["CentreOfMass"], trial.time_s, "CentreOfMass")
    ref_x = prog.along(lowpass(ref, trial.rate_hz))
    ref_v = np.gradient(ref_x, trial.time_s)
    out = {}
    for key, est in (
        ("proxy", com_proxy(tc, PLUG_IN_GAIT, prog, ComMethod.PELVIS_MARKERS)),
        ("segmental", segmental_com(tc)),
    ):
        x = prog.along(est.position_m)
        v = np.gradient(x, trial.time_s)
        ok = np.isfinite(x - ref_x) & np.isfinite(v - ref_v)
        assert ok.sum() > 0.8 * trial.n_frames
        out[key] = (
            1000 * float(np.sqrt(np.mean((x - ref_x)[ok] ** 2))),
            1000 * float(np.sqrt(np.mean((v - ref_v)[ok] ** 2))),
        )
    return out


@pytest.mark.parametrize("name", sorted(LIMITS))
def test_com_accuracy_against_the_full_body_model(shared_data: Path, name: str) -> None:
    err = _errors(shared_data, name)
    (p_pos, p_vel), (s_pos, s_vel) = LIMITS[name]
    assert err["proxy"][0] < p_pos and err["proxy"][1] < p_vel, err
    assert err["segmental"][0] < s_pos and err["segmental"][1] < s_vel, err
    # the segmental estimate beats the proxy, in position and in velocity
    assert err["segmental"][0] < err["proxy"][0]
    assert err["segmental"][1] < err["proxy"][1]


def test_estimate_com_picks_segmental_and_falls_back(shared_data: Path) -> None:
    trial = read_trial(shared_data / "treadmill/treadmill_events.c3d")
    prog = detect_progression(trial)
    est = estimate_com(trial, PLUG_IN_GAIT, prog)  # no head/arm markers -> proxy
    assert est.method is ComMethod.PELVIS_MARKERS
    with pytest.raises(InputError, match="missing LFHD"):
        estimate_com(trial, PLUG_IN_GAIT, prog, ComMethod.SEGMENTAL)
    with pytest.raises(InputError, match="sacral plate"):
        com_proxy(trial, THESIS_PLATES, prog)
    nameless = replace(trial, subject=replace(trial.subject, height_m=None))
    with pytest.raises(InputError, match="--height"):
        com_proxy(nameless, PLUG_IN_GAIT, prog)


def test_sacral_plate_survives_one_missing_marker(shared_data: Path) -> None:
    trial = read_trial(shared_data / "treadmill/treadmill_events.c3d")
    prog = detect_progression(trial)
    pelvis = ("LASIS", "RASIS", "LPSIS", "RPSIS")
    plate = {f"SAC{k + 1}": trial.markers[n].copy() for k, n in enumerate(pelvis)}
    full = com_proxy(replace(trial, markers={**trial.markers, **plate}), THESIS_PLATES, prog)
    plate["SAC2"][::3] = np.nan
    plate["SAC1"][1::3] = np.nan
    gappy = com_proxy(replace(trial, markers={**trial.markers, **plate}), THESIS_PLATES, prog)
    assert gappy.method is ComMethod.SACRAL_PLATE
    assert np.isfinite(gappy.position_m).all()
    # the rigid fit keeps the plate centre where it was (skin-marker "plate": a few mm)
    assert np.abs(gappy.position_m - full.position_m).max() < 0.01
