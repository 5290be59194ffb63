"""Marker-set presets and the user TOML mapping."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from gaitfsr.errors import InputError
from gaitfsr.mocap.io.trial import Trial
from gaitfsr.mocap.markersets import (
    PLUG_IN_GAIT,
    THESIS_PLATES,
    ToePointMethod,
    detect_preset,
    load_markerset,
    pick,
    pick_group,
    relabel,
)


def _trial(names: list[str]) -> Trial:
    n = 4
    return Trial(
        path="t.c3d",
        time_s=np.arange(n) / 100.0,
        markers={k: np.zeros((n, 3)) for k in names},
        rate_hz=100.0,
    )


def test_presets_by_name_and_detection() -> None:
    assert load_markerset("plug-in-gait") is PLUG_IN_GAIT
    assert load_markerset("thesis-plates") is THESIS_PLATES
    pig = _trial(["LHEE", "RHEE", "LTOE", "RTOE", "LASIS", "RASIS", "LPSIS", "RPSIS"])
    assert detect_preset(pig) is PLUG_IN_GAIT
    assert pick_group(pig, PLUG_IN_GAIT.pelvis) == ("LASIS", "RASIS", "LPSIS", "RPSIS")
    plates = _trial(["LFH", "LFA", "LFM", "LFL", "RFH", "RFA", "RFM", "RFL"])
    assert detect_preset(plates) is THESIS_PLATES
    with pytest.raises(InputError, match="--markers"):
        detect_preset(_trial(["A", "B"]))


def test_missing_required_marker_names_role_and_alternatives() -> None:
    with pytest.raises(InputError, match=r"left heel marker.*LHEE"):
        pick(_trial(["RHEE"]), PLUG_IN_GAIT.left.heel, "left heel")


def test_user_toml_mapping(tmp_path: Path) -> None:
    f = tmp_path / "lab.toml"
    f.write_text(
        'name = "lab"\ntoe_point = "foot-length"\nfoot_length_m = 0.26\n'
        '[left]\nheel = "L_HEEL"\ntoe = ["L_TOE", "LTOE"]\n'
        '[right]\nheel = "R_HEEL"\n'
        '[com]\nsacrum = ["S1", "S2", "S3", "S4"]\n'
        '[platform]\nmarkers = ["P1", "P2", "P3"]\n'
    )
    ms = load_markerset(f)
    assert ms.left.heel == ("L_HEEL",) and ms.left.toe == ("L_TOE", "LTOE")
    assert ms.right.toe == PLUG_IN_GAIT.right.toe  # inherited from the base preset
    assert ms.sacrum == (("S1",), ("S2",), ("S3",), ("S4",))
    assert ms.platform == ("P1", "P2", "P3")
    assert ms.toe_point is ToePointMethod.FOOT_LENGTH and ms.foot_length_m == 0.26


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("toe_point = 'nose'", "toe_point"),
        ("colour = 1", "unknown keys"),
        ("toe_point = 'foot-length'", "needs foot_length_m"),
        ("foot_length_m = 2.6", r"allowed \[0.05, 0.40\]"),
        ("[left]\nheel = 3", "left.heel"),
        ("this is = = not toml", "not valid TOML"),
    ],
)
def test_bad_mapping_files(tmp_path: Path, text: str, match: str) -> None:
    f = tmp_path / "bad.toml"
    f.write_text(text)
    with pytest.raises(InputError, match=match):
        load_markerset(f)
    with pytest.raises(InputError, match="neither a preset"):
        load_markerset(tmp_path / "nope.toml")


def test_relabel_copies_a_mappings_labels_under_the_base_presets_names(tmp_path: Path) -> None:
    f = tmp_path / "lab.toml"
    f.write_text(
        '[left]\nheel = "L_HEEL"\ntoe = ["L_TOE", "LTOE"]\n'
        '[right]\nheel = ["R_HEEL", "RHEE_ALT"]\ntoe = "R_TOE"\n'
        '[com]\nsacrum = ["S1"]\n'
        '[platform]\nmarkers = ["P1", "P2", "P3"]\n'
    )
    names = ["L_HEEL", "RHEE_ALT", "R_TOE", "S1", "P1", "P2", "P3"]
    trial = Trial(  # each label its own value, to see which one lands where
        path="t.c3d",
        time_s=np.arange(4) / 100.0,
        markers={k: np.full((4, 3), float(i)) for i, k in enumerate(names)},
        rate_hz=100.0,
    )
    out = relabel(trial, load_markerset(f)).markers
    expected = {
        "LHEE": "L_HEEL",
        "RHEE": "RHEE_ALT",  # the first alternative present
        "RTOE": "R_TOE",
        "SACR": "S1",
        "PLT1": "P1",
        "PLT2": "P2",
        "PLT3": "P3",
    }
    for preset_name, own in expected.items():
        np.testing.assert_array_equal(out[preset_name], trial.markers[own])
    assert "LTOE" not in out  # neither of the left toe's labels is in the trial
    assert set(names) <= set(out)  # the file's own labels stay
