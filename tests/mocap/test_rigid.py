"""Rigid clusters: exact recovery of random rigid motions (Söderkvist & Wedin)."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from gaitfsr.errors import InputError
from gaitfsr.mocap.io.c3d import read_trial
from gaitfsr.mocap.io.trial import Trial
from gaitfsr.mocap.markersets import PLUG_IN_GAIT, THESIS_PLATES
from gaitfsr.mocap.rigid import (
    calibrate_point,
    cluster_frames,
    foot_points,
    rigid_fit,
    virtual_marker,
)

PLATE = np.array([[0.0, 0.0, 0.0], [0.12, 0.01, 0.0], [0.05, 0.04, 0.01], [0.06, -0.04, 0.02]])
seeds = st.integers(min_value=0, max_value=2**31 - 1)


def _motion(seed: int, n: int) -> tuple[np.ndarray, np.ndarray]:
    rots = Rotation.random(n, random_state=seed).as_matrix()
    t = np.random.default_rng(seed).uniform(-2.0, 2.0, (n, 3))
    return rots, t


@settings(max_examples=40, deadline=None)
@given(seed=seeds)
def test_random_rigid_motions_recovered_exactly(seed: int) -> None:
    rots, t = _motion(seed, 20)
    cur = np.einsum("nij,mj->nmi", rots, PLATE) + t[:, None, :]
    r, tt = rigid_fit(PLATE, cur)
    np.testing.assert_allclose(r, rots, atol=1e-9)
    np.testing.assert_allclose(tt, t, atol=1e-9)
    np.testing.assert_allclose(np.linalg.det(r), 1.0, atol=1e-12)


@settings(max_examples=40, deadline=None)
@given(seed=seeds, missing=st.integers(min_value=0, max_value=3))
def test_one_missing_marker_of_four_still_recovers_the_frame(seed: int, missing: int) -> None:
    rots, t = _motion(seed, 30)
    cur = np.einsum("nij,mj->nmi", rots, PLATE) + t[:, None, :]
    toe_local = np.array([0.2, 0.0, -0.03])
    toe = np.einsum("nij,j->ni", rots, toe_local) + t
    # calibration in frame 0, then marker `missing` is lost in every other frame
    cur[1:, missing, :] = np.nan
    frames = cluster_frames(cur, calibration_frame=0)
    assert frames.valid.all()
    local = calibrate_point(frames, 0, toe[0])
    np.testing.assert_allclose(frames.to_lab(local), toe, atol=1e-9)
    np.testing.assert_allclose(frames.rms_residual_m, 0.0, atol=1e-9)


def test_two_missing_markers_make_the_frame_invalid_not_guessed() -> None:
    rots, t = _motion(7, 5)
    cur = np.einsum("nij,mj->nmi", rots, PLATE) + t[:, None, :]
    cur[2, :2] = np.nan
    frames = cluster_frames(cur)
    assert frames.valid.tolist() == [True, True, False, True, True]
    assert np.isnan(frames.origin_m[2]).all()


def test_noisy_cluster_is_least_squares(rng: np.random.Generator) -> None:
    rots, t = _motion(3, 200)
    cur = np.einsum("nij,mj->nmi", rots, PLATE) + t[:, None, :]
    noisy = cur + rng.normal(0.0, 0.001, cur.shape)
    frames = cluster_frames(noisy, reference_local_m=PLATE - PLATE.mean(axis=0))
    centre = np.einsum("nij,j->ni", rots, PLATE.mean(axis=0)) + t
    err = np.linalg.norm(frames.origin_m - centre, axis=1)
    assert np.sqrt(np.mean(err**2)) < 0.001  # centroid noise ~ 1 mm / sqrt(4) * sqrt(3)
    assert 0.0005 < np.median(frames.rms_residual_m) < 0.0015


def test_virtual_marker_from_a_calibration_frame(rng: np.random.Generator) -> None:
    rots, t = _motion(11, 50)
    cur = np.einsum("nij,mj->nmi", rots, PLATE) + t[:, None, :]
    toe_local = np.array([0.25, 0.01, -0.02])
    truth = np.einsum("nij,j->ni", rots, toe_local) + t
    seen = np.full_like(truth, np.nan)
    seen[:3] = truth[:3]  # toe marker only in a short calibration period
    frames = cluster_frames(cur)
    track, _ = virtual_marker(frames, seen)
    np.testing.assert_allclose(track, truth, atol=1e-9)
    with pytest.raises(InputError, match="calibration frame"):
        virtual_marker(frames, np.full_like(truth, np.nan))


def test_bad_shapes() -> None:
    with pytest.raises(InputError, match="m >= 3"):
        cluster_frames(np.zeros((10, 2, 3)))
    with pytest.raises(InputError, match="no frame has all"):
        cluster_frames(np.full((10, 4, 3), np.nan))


@pytest.mark.realdata
@pytest.mark.parametrize("name", ["walkNorm_NP1001a16.c3d", "walkNorm_NP1003a09.c3d"])
def test_pig_toe_point_lies_just_beyond_the_hallux_marker(shared_data: Path, name: str) -> None:
    """Independent check: these files also mark the hallux (HLX); the estimated anterior
    edge must lie ahead of it along the foot, by less than a toe's length."""
    trial = read_trial(shared_data / "overground" / name)
    for side, s in (("left", "L"), ("right", "R")):
        fp = foot_points(trial, PLUG_IN_GAIT, side)
        assert fp.toe_method == "toe-marker-offset" and "0.74" in fp.note
        axis = fp.toe_m - fp.heel_m
        axis /= np.linalg.norm(axis, axis=1, keepdims=True)
        ahead = np.nanmedian(np.sum((fp.toe_m - trial.markers[s + "HLX"]) * axis, axis=1))
        assert 0.0 < ahead < 0.03
        # FL against Winter's 0.152 H (HEE sits behind the heel skin: a few % longer)
        assert fp.foot_length_m / trial.subject.height_m == pytest.approx(0.16, abs=0.012)


def test_plate_toe_from_calibration_marker_and_from_foot_length() -> None:
    rots, t = _motion(5, 40)
    plate = {
        f"LF{k}": np.einsum("nij,j->ni", rots, p) + t for k, p in zip("HAML", PLATE, strict=True)
    }
    toe_local = PLATE[0] + np.array([0.21, 0.02, -0.03])
    toe = np.einsum("nij,j->ni", rots, toe_local) + t
    calib = np.full_like(toe, np.nan)
    calib[0] = toe[0]
    right = {k.replace("LF", "RF"): v for k, v in plate.items()}
    trial = Trial(
        path="plates.c3d",
        time_s=np.arange(40) / 100.0,
        markers={**plate, **right, "LTOEV": calib, "RTOEV": calib},
        rate_hz=100.0,
    )
    fp = foot_points(trial, THESIS_PLATES, "left")
    np.testing.assert_allclose(fp.toe_m, toe, atol=1e-9)
    assert fp.foot_length_m == pytest.approx(np.linalg.norm(toe_local - PLATE[0]))
    given = replace(THESIS_PLATES, foot_length_m=0.25)
    no_calib = replace(trial, markers={**plate, **right})
    fl = foot_points(no_calib, given, "left")
    assert fl.foot_length_source == "user"
    np.testing.assert_allclose(np.linalg.norm(fl.toe_m - fl.heel_m, axis=1), 0.25, atol=1e-9)
    with pytest.raises(InputError, match="calibration marker"):
        foot_points(no_calib, THESIS_PLATES, "left")


def test_cluster_poses_recover_a_known_rotation_with_one_marker_missing(
    rng: np.random.Generator,
) -> None:
    ref = rng.normal(size=(4, 3))
    angle = 0.3
    r = np.array(
        [[math.cos(angle), -math.sin(angle), 0], [math.sin(angle), math.cos(angle), 0], [0, 0, 1]]
    )
    moved = (ref - ref.mean(0)) @ r.T + ref.mean(0) + np.array([0.1, 0.2, 0.3])
    clusters = np.stack([ref, moved])
    clusters[1, 2] = np.nan
    poses = cluster_frames(clusters)  # the platform's poses (platform.py)
    rot, origin = poses.rotation_lab_local, poses.origin_m
    np.testing.assert_allclose(rot[1], r, atol=1e-12)
    np.testing.assert_allclose(origin[1], ref.mean(0) + np.array([0.1, 0.2, 0.3]), atol=1e-12)
