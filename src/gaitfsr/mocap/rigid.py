"""Rigid marker clusters: least-squares segment frames and virtual landmarks.

A cluster of m >= 3 markers fixed on a segment (the thesis's foot, sacral and platform
plates, §2.6) gives the segment's pose at every frame. The pose is the least-squares
rigid transform (Söderkvist & Wedin 1993, SVD) carrying the cluster's reference shape,
recorded in a calibration frame, onto the current markers:

    P_G(t) = R(t) · P_L + O(t)                                   (Eq. 2.6)

R(t) is ``local -> global`` (its columns are the local axes in lab coordinates, Eq. 2.5).
The local frame is the cluster's calibration-frame centroid with lab-parallel axes, so
R(t0) = I. A virtual landmark (the toe point) is fixed in the local frame from one
calibration frame, P_L = R(t0)^T (P_G(t0) - O(t0)), and reconstructed at every frame
with Eq. 2.6 (Eq. 2.8). With one marker of four missing the remaining three still fix
the pose; with fewer than three the frame is invalid (NaN), never guessed.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from gaitfsr.errors import InputError
from gaitfsr.mocap.io.trial import Trial
from gaitfsr.mocap.markersets import MarkerSet, ToePointMethod, pick
from gaitfsr.types import BoolArray, FloatArray

#: Fewest markers that fix a rigid pose.
MIN_MARKERS = 3


@dataclass(frozen=True, slots=True, eq=False)
class ClusterFrames:
    """Per-frame pose of a cluster. ``rotation_lab_local`` (n, 3, 3) maps local to lab,
    ``origin_m`` (n, 3); ``rms_residual_m`` (n,) is the fit's RMS marker error; frames with
    fewer than three markers are NaN and ``valid`` False."""

    rotation_lab_local: FloatArray
    origin_m: FloatArray
    rms_residual_m: FloatArray
    valid: BoolArray
    reference_local_m: FloatArray

    def to_lab(self, point_local_m: npt.ArrayLike) -> FloatArray:
        """Eq. 2.6 for a point fixed in the local frame: (3,) -> (n, 3)."""
        p = np.asarray(point_local_m, dtype=float).reshape(3)
        out: FloatArray = np.einsum("nij,j->ni", self.rotation_lab_local, p) + self.origin_m
        return out

    def to_local(self, points_lab_m: FloatArray) -> FloatArray:
        """Inverse of Eq. 2.6 per frame: (n, 3) lab -> (n, 3) local."""
        rel = np.asarray(points_lab_m, dtype=float) - self.origin_m
        out: FloatArray = np.einsum("nji,nj->ni", self.rotation_lab_local, rel)
        return out


def rigid_fit(reference: FloatArray, current: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Least-squares R, t with current ≈ R @ reference + t (Söderkvist & Wedin 1993).

    ``reference`` (m, 3), ``current`` (..., m, 3) with no NaN; returns R (..., 3, 3) and
    t (..., 3). The SVD of the cross-covariance with the reflection guard det(R) = +1.
    """
    ref = np.asarray(reference, dtype=float)
    cur = np.asarray(current, dtype=float)
    ref_c = ref.mean(axis=0)
    cur_c = cur.mean(axis=-2)
    h = np.einsum("mi,...mj->...ij", ref - ref_c, cur - cur_c[..., None, :])
    u, _, vt = np.linalg.svd(h)
    v = np.swapaxes(vt, -1, -2)
    ut = np.swapaxes(u, -1, -2)
    d = np.sign(np.linalg.det(v @ ut))
    d = np.where(d == 0, 1.0, d)
    fix = np.zeros(h.shape)
    fix[..., 0, 0] = 1.0
    fix[..., 1, 1] = 1.0
    fix[..., 2, 2] = d
    rot = v @ fix @ ut
    t = cur_c - np.einsum("...ij,j->...i", rot, ref_c)
    return rot, t


def cluster_frames(
    markers_m: FloatArray,
    reference_local_m: FloatArray | None = None,
    calibration_frame: int | None = None,
    name: str = "cluster",
) -> ClusterFrames:
    """Poses of a cluster from ``markers_m`` (n, m, 3), NaN where a marker is missing.

    ``reference_local_m`` (m, 3) is the cluster's shape in its local frame; without it
    the shape is taken from ``calibration_frame`` (default: the first frame with every
    marker), centred on its centroid, axes parallel to the lab's (so R = I there).
    """
    x = np.asarray(markers_m, dtype=float)
    if x.ndim != 3 or x.shape[2] != 3 or x.shape[1] < MIN_MARKERS:
        raise InputError(
            f"{name}: markers must be (n_frames, m >= {MIN_MARKERS}, 3), got {x.shape}"
        )
    n, m, _ = x.shape
    present = np.isfinite(x).all(axis=2)  # (n, m)
    if reference_local_m is None:
        full = np.flatnonzero(present.all(axis=1))
        if calibration_frame is None:
            if full.size == 0:
                raise InputError(
                    f"{name}: no frame has all {m} cluster markers, so the cluster's shape "
                    "is unknown; give a calibration frame or the reference shape"
                )
            calibration_frame = int(full[0])
        if not 0 <= calibration_frame < n or not present[calibration_frame].all():
            raise InputError(
                f"{name}: calibration frame {calibration_frame} must lie in [0, {n}) and "
                "have every cluster marker"
            )
        ref = x[calibration_frame] - x[calibration_frame].mean(axis=0)
    else:
        ref = np.asarray(reference_local_m, dtype=float)
        if ref.shape != (m, 3) or not np.isfinite(ref).all():
            raise InputError(f"{name}: reference shape must be finite ({m}, 3), got {ref.shape}")
    rot = np.full((n, 3, 3), np.nan)
    org = np.full((n, 3), np.nan)
    rms = np.full(n, np.nan)
    patterns, inverse = np.unique(present, axis=0, return_inverse=True)
    inverse = inverse.reshape(-1)
    for k, pattern in enumerate(patterns):
        if pattern.sum() < MIN_MARKERS:
            continue
        rows = np.flatnonzero(inverse == k)
        sub_ref = ref[pattern]
        sub_cur = x[rows][:, pattern, :]
        r, t = rigid_fit(sub_ref, sub_cur)
        rot[rows] = r
        org[rows] = t
        fitted = np.einsum("nij,mj->nmi", r, sub_ref) + t[:, None, :]
        rms[rows] = np.sqrt(np.mean(np.sum((fitted - sub_cur) ** 2, axis=2), axis=1))
    return ClusterFrames(
        rotation_lab_local=rot,
        origin_m=org,
        rms_residual_m=rms,
        valid=np.isfinite(rms),
        reference_local_m=ref,
    )


def calibrate_point(frames: ClusterFrames, frame: int, point_lab_m: npt.ArrayLike) -> FloatArray:
    """Eq. 2.8: a lab point seen at ``frame`` -> its fixed local coordinates (3,)."""
    if not 0 <= frame < frames.valid.size or not frames.valid[frame]:
        raise InputError(f"calibration frame {frame} has no valid cluster pose")
    p = np.asarray(point_lab_m, dtype=float).reshape(3)
    if not np.isfinite(p).all():
        raise InputError(f"the calibration point is missing (NaN) at frame {frame}")
    out: FloatArray = frames.rotation_lab_local[frame].T @ (p - frames.origin_m[frame])
    return out


def virtual_marker(
    frames: ClusterFrames, calibration_track_m: FloatArray, name: str = "virtual marker"
) -> tuple[FloatArray, FloatArray]:
    """Reconstruct a landmark tracked only in some frames (e.g. a toe marker removed after
    a calibration trial) at every frame (Eq. 2.8).

    Its local position is the median over the frames where both it and the pose exist
    (one frame suffices). Returns (trajectory (n, 3), local point (3,)).
    """
    track = np.asarray(calibration_track_m, dtype=float)
    ok = frames.valid & np.isfinite(track).all(axis=1)
    if not ok.any():
        raise InputError(
            f"{name}: never seen together with a valid cluster pose; record at least one "
            "calibration frame with it"
        )
    local = np.median(frames.to_local(np.where(ok[:, None], track, 0.0))[ok], axis=0)
    return frames.to_lab(local), local


# --------------------------------------------------------------------------- feet


@dataclass(frozen=True, slots=True, eq=False)
class FootPoints:
    """A foot's heel and toe points (n, 3), lab metres, and how the toe point was found.

    ``foot_length_m`` is FL = heel point to toe point (glossary): measured (median over
    frames) unless ``foot_length_source`` is ``"user"``.
    """

    side: str
    heel_m: FloatArray
    toe_m: FloatArray
    foot_length_m: float
    foot_length_source: str
    toe_method: str
    note: str
    markers: tuple[str, ...] = ()


def foot_points(trial: Trial, markerset: MarkerSet, side: str) -> FootPoints:
    """Heel and toe points of one foot by the marker set's :class:`ToePointMethod`.

    - toe-marker-offset (Plug-in-Gait): toe = HEE + (TOE - HEE) / r, r = the marker set's
      ``heel_to_toe_marker_ratio`` (TOE sits on the MT2 head, r of the foot length from
      the heel; docs/markersets.md);
    - foot-length: toe = HEE + FL * unit(TOE - HEE) with the user's FL (``foot_length_m``);
    - calibrated (plates): the toe is a virtual point of the foot cluster (Eq. 2.8), from
      the calibration toe marker, or FL along the plate's heel -> anterior marker axis;
      the heel point is a virtual point from the heel calibration marker when there is
      one, else the plate's heel marker H (through the rigid fit);
    - marker: the toe label already marks the anterior edge.
    """
    foot = markerset.foot(side)
    method = markerset.toe_point
    heel_name = pick(trial, foot.heel, f"{side} heel")
    assert heel_name is not None
    heel = trial.markers[heel_name]
    user_fl = markerset.foot_length_m
    used = [heel_name]
    if method is ToePointMethod.CALIBRATED:
        names = tuple(n for n in foot.cluster if n in trial.markers)
        if len(names) < MIN_MARKERS:
            raise InputError(
                f"{trial.path}: the {side} foot plate needs >= 3 of {', '.join(foot.cluster)}; "
                f"found {', '.join(names) or 'none'}. Map them with --markers FILE.toml"
            )
        frames = cluster_frames(
            np.stack([trial.markers[n] for n in names], axis=1), name=f"{side} foot plate"
        )
        used += [n for n in names if n not in used]
        heel_calib = pick(trial, foot.heel_calibration_marker, "", required=False)
        if heel_calib is not None:
            heel, heel_local = virtual_marker(
                frames, trial.markers[heel_calib], f"{side} heel ({heel_calib})"
            )
            used.append(heel_calib)
        else:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)
                heel_local = np.nanmedian(frames.to_local(heel), axis=0)
            heel = frames.to_lab(heel_local) if heel_name in names else heel
        calib = pick(trial, foot.toe_calibration_marker, "", required=False)
        if calib is not None:
            toe, _ = virtual_marker(frames, trial.markers[calib], f"{side} toe ({calib})")
            used.append(calib)
            note = f"virtual toe from calibration marker {calib} (Eq. 2.8)"
            if heel_calib is not None:
                note += f"; virtual heel from {heel_calib}"
        elif user_fl is not None:
            ant = next((n for n in names if n != heel_name), names[0])
            axis = frames.reference_local_m[names.index(ant)] - heel_local
            local = heel_local + user_fl * axis / np.linalg.norm(axis)
            toe = frames.to_lab(local)
            note = f"FL = {user_fl:g} m (user) along the plate's {heel_name} -> {ant} axis"
        else:
            raise InputError(
                f"{trial.path}: the {side} toe point needs a calibration marker "
                f"({', '.join(foot.toe_calibration_marker) or 'toe_calibration_marker'}) "
                "or foot_length_m in the marker mapping (docs/markersets.md)"
            )
    else:
        toe_name = pick(trial, foot.toe, f"{side} toe")
        assert toe_name is not None
        toe_marker = trial.markers[toe_name]
        used.append(toe_name)
        if method is ToePointMethod.MARKER:
            toe = toe_marker
            note = f"toe marker {toe_name} on the anterior edge"
        elif method is ToePointMethod.FOOT_LENGTH:
            if user_fl is None:
                raise InputError("toe_point = 'foot-length' needs foot_length_m (m)")
            d = toe_marker - heel
            toe = heel + user_fl * d / np.linalg.norm(d, axis=1, keepdims=True)
            note = f"{heel_name} + FL ({user_fl:g} m, user) along {heel_name} -> {toe_name}"
        else:
            r = markerset.heel_to_toe_marker_ratio
            toe = heel + (toe_marker - heel) / r
            note = (
                f"{heel_name} + ({toe_name} - {heel_name}) / {r:g}: {toe_name} on the MT2 head "
                f"at {100 * r:g}% of the foot length"
            )
    for name, xyz in (("heel", heel), ("toe", toe)):
        if not np.isfinite(xyz).any():
            raise InputError(
                f"{trial.path}: the {side} {name} point is missing (NaN) in every frame; "
                "check the markers or map others with --markers FILE.toml"
            )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        measured = float(np.nanmedian(np.linalg.norm(toe - heel, axis=1)))
    fl, source = (user_fl, "user") if user_fl is not None else (measured, "measured")
    return FootPoints(side, heel, toe, fl, source, method.value, note, tuple(used))
