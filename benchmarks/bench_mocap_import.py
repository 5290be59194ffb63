"""Reading + frames + COM of a 60 s, 100 Hz trial (the treadmill file tiled 5x).

The whole file -> StepStates target (<= 1 s) is shared with events/steps (E2); this part
is given half of it. Timings are best of 3; the tiled C3D is written once to a temp dir.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np

from benchmarks.common import Result, best_of

SOURCE = (
    Path(__file__).resolve().parents[1].parent / "shared/data/treadmill/treadmill_no_events.c3d"
)
TILES = 5  # 1206 frames x 5 = 60.3 s at 100 Hz


def make_long_trial(out: Path) -> Path:
    import ezc3d

    c = ezc3d.c3d(str(SOURCE))
    pts = c["data"]["points"]
    analogs = c["data"]["analogs"]
    c["data"]["points"] = np.concatenate([pts] * TILES, axis=2)
    c["data"]["analogs"] = np.concatenate([analogs] * TILES, axis=2)
    c["data"]["meta_points"]["residuals"] = np.concatenate(
        [c["data"]["meta_points"]["residuals"]] * TILES, axis=2
    )
    c["data"]["meta_points"]["camera_masks"] = np.concatenate(
        [c["data"]["meta_points"]["camera_masks"]] * TILES, axis=2
    )
    path = out / "treadmill_60s.c3d"
    c.write(str(path))
    return path


def run() -> list[Result]:
    from gaitfsr.mocap.com import estimate_com
    from gaitfsr.mocap.filtering import clean_markers
    from gaitfsr.mocap.frames import detect_progression
    from gaitfsr.mocap.io.c3d import Backend, Isolation, read_trial
    from gaitfsr.mocap.kinematics_table import kinematics_table
    from gaitfsr.mocap.markersets import PLUG_IN_GAIT
    from gaitfsr.mocap.rigid import foot_points

    if not SOURCE.is_file():
        return []
    with tempfile.TemporaryDirectory() as tmp:
        path = make_long_trial(Path(tmp))
        trial = read_trial(path)
        assert 59.0 < trial.time_s[-1] - trial.time_s[0] < 61.0

        def pipeline() -> None:
            t = read_trial(path)
            clean, _ = clean_markers(t.markers, t.time_s, t.rate_hz)
            from dataclasses import replace

            tc = replace(t, markers=clean)
            prog = detect_progression(tc, PLUG_IN_GAIT)
            estimate_com(tc, PLUG_IN_GAIT, prog)
            foot_points(tc, PLUG_IN_GAIT, "left")
            foot_points(tc, PLUG_IN_GAIT, "right")

        read_numpy = best_of(lambda: read_trial(path))
        read_ezc3d = best_of(
            lambda: read_trial(path, backend=Backend.EZC3D, isolation=Isolation.IN_PROCESS)
        )
        read_child = best_of(
            lambda: read_trial(path, backend=Backend.EZC3D, isolation=Isolation.CHILD)
        )
        full = best_of(pipeline)
        table = best_of(lambda: kinematics_table(trial, PLUG_IN_GAIT))
    return [
        Result("mocap: read 60 s C3D (numpy reader)", read_numpy, "s", 0.3, False,
               reference=read_ezc3d, reference_name="ezc3d in-process"),
        Result("mocap: read 60 s C3D (ezc3d, forked child)", read_child, "s", 3.0, False,
               reference=read_ezc3d, reference_name="ezc3d in-process"),
        Result("mocap: read + filter + frames + COM + feet, 60 s", full, "s", 0.5, False),
        Result("mocap: kinematics table (read trial given), 60 s", table, "s", 0.5, False),
    ]  # fmt: skip
