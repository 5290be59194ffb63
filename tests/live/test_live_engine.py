"""The live engine without LSL: the frame buffer, the settings, the stream layout and a
synthetic perturbed trial pushed frame by frame (the perturbation found from the
platform markers over the last three periods, the steps as offline)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from gaitfsr.errors import InputError
from gaitfsr.live.engine import FrameBuffer, LiveProcessor, LiveSettings
from gaitfsr.live.lsl import StreamClock, marker_stream_info, parse_layout, pylsl_module
from gaitfsr.mocap.io.trial import Trial
from gaitfsr.mocap.steps import step_states
from gaitfsr.mocap.synthetic import SyntheticSpec, low_perturbation, synthesize
from gaitfsr.model.perturbation_condition import PerturbationCondition
from gaitfsr.pipeline.assess import PlatformRecord, limits_resolver, steps_toe_offs
from gaitfsr.pipeline.options import FSRSpec


def test_buffer_marks_skipped_frames_dropped_and_ignores_repeats() -> None:
    buf = FrameBuffer(2, 100.0, capacity=50)
    xyz = np.ones((2, 3))
    statuses = [
        buf.append(10.0 + k / 100.0 + 1e-4, xyz * k, arrival_s=float(k))
        for k in (0, 1, 2, 5, 5, 6)  # 3 and 4 never arrive, 5 arrives twice
    ]
    assert statuses == ["ok", "ok", "ok", "ok", "duplicate", "ok"]
    rows = buf.window(1.0)
    assert len(buf) == 7
    assert buf.dropped(rows).tolist() == [False, False, False, True, True, False, False]
    assert np.isnan(buf.xyz(rows)[3]).all()
    assert np.allclose(buf.times(rows), 10.0 + np.arange(7) / 100.0 + 1e-4)
    assert buf.dropped_total == 2
    assert buf.arrival_at(10.03) == 5.0  # the first frame that did arrive


def test_buffer_keeps_its_capacity_and_restarts_after_a_long_outage() -> None:
    buf = FrameBuffer(1, 100.0, capacity=20)
    for k in range(100):
        buf.append(k / 100.0, np.full((1, 3), k), 0.0)
    assert len(buf) == 20
    assert buf.xyz(buf.window(1.0))[-1, 0, 0] == 99
    assert buf.append(5.0, np.zeros((1, 3)), 0.0) == "reset"  # 400 frames missing
    assert len(buf) == 1 and buf.resets == 1


def test_settings_refuse_a_short_perturbation_window() -> None:
    with pytest.raises(InputError, match="window_periods"):
        LiveSettings(window_periods=2.0)
    with pytest.raises(InputError, match="buffer_s"):
        LiveSettings(buffer_s=1.0)


def test_layout_round_trip_in_the_vendors_metadata() -> None:
    pylsl = pylsl_module()
    info = marker_stream_info(
        pylsl,
        "layout-test",
        ["LHEE", "RHEE", "SACR"],
        150.0,
        clock=StreamClock(math.nan, 0.5, 4.0),
        subject={"height_m": 1.28, "mass_kg": 26.0},
    )
    layout = parse_layout(info)
    assert layout.labels == ("LHEE", "RHEE", "SACR")
    assert layout.scale_to_m == pytest.approx(1e-3)
    assert layout.rate_hz == 150.0
    assert layout.subject == {"height_m": 1.28, "mass_kg": 26.0}
    clock = layout.clock.anchored(100.0)
    assert clock.to_stream([100.0, 100.25]) == pytest.approx([0.5, 1.5])
    frames = layout.frames_m([[1000.0, 0, 0, 0, 0, 0, 1.0, 2.0, 3.0]])
    assert frames.shape == (1, 3, 3)
    assert frames[0, 0].tolist() == [1.0, 0.0, 0.0]
    assert np.isnan(frames[0, 1]).all()  # (0, 0, 0): occluded, as Vicon sends it


def test_layout_from_channel_labels_only_and_its_errors() -> None:
    pylsl = pylsl_module()
    info = pylsl.StreamInfo("labels-only", "MoCap", 6, 100.0, pylsl.cf_float32, "x1")
    channels = info.desc().append_child("channels")
    for label in ("Subj:LTOE_X", "Subj:LTOE_Y", "Subj:LTOE_Z", "RTOE.x", "RTOE.y", "RTOE.z"):
        ch = channels.append_child("channel")
        ch.append_child_value("label", label)
        ch.append_child_value("unit", "m")
    layout = parse_layout(info)
    assert layout.labels == ("LTOE", "RTOE") and layout.scale_to_m == 1.0
    bare = pylsl.StreamInfo("bare", "MoCap", 6, 100.0, pylsl.cf_float32, "x2")
    with pytest.raises(InputError, match="no marker labels"):
        parse_layout(bare)
    odd = pylsl.StreamInfo("odd", "MoCap", 4, 100.0, pylsl.cf_float32, "x3")
    with pytest.raises(InputError, match="3 per marker"):
        parse_layout(odd)
    irregular = pylsl.StreamInfo("irr", "MoCap", 3, 0.0, pylsl.cf_float32, "x4")
    with pytest.raises(InputError, match="nominal rate"):
        parse_layout(irregular)


def _push_all(trial: Trial, proc: LiveProcessor) -> list[dict[str, object]]:
    labels = list(trial.markers)
    data = np.stack([trial.markers[n] for n in labels], axis=1)
    rows = []
    for k in range(trial.n_frames):
        rows += [o.row for o in proc.push(trial.time_s[k : k + 1], data[k : k + 1], 0.0)]
    return rows


@pytest.mark.slow
def test_synthetic_perturbed_trial_frame_by_frame(tmp_path: Path) -> None:
    """Thesis plates on a 1 Hz, 1 cm vertical platform: the perturbation is found over
    the last 3 periods, and the toe-off states match the offline step states."""
    trial, _truth = synthesize(
        SyntheticSpec(duration_s=14.0, perturbation=low_perturbation(True), seed=3)
    )
    spec = FSRSpec.parse("thesis")
    limits_of, _ = limits_resolver(spec, trial, PlatformRecord(PerturbationCondition()), "")
    assert trial.subject.height_m is not None and trial.subject.mass_kg is not None
    proc = LiveProcessor(
        list(trial.markers),
        trial.rate_hz,
        trial.subject.height_m,
        trial.subject.mass_kg,
        limits_of,
        leg_length_m=trial.subject.leg_length_m,
    )
    rows = _push_all(trial, proc)
    offline = step_states(trial, method="kinematic")
    assert len(rows) >= 0.95 * len(offline.steps) - 1  # the first step can open the stream
    late = [r for r in rows if float(str(r["toe_off_time_s"])) > 4.0]  # 3 periods seen
    assert late
    for r in late:
        assert r["perturbation_kind"] == "vertical"
        assert float(str(r["perturbation_frequency_hz"])) == pytest.approx(1.0, rel=0.05)
        assert float(str(r["perturbation_amplitude_m"])) == pytest.approx(0.01, rel=0.1)
    by_time = {
        round(e.time_s, 3): s for e, s in zip(steps_toe_offs(offline), offline.steps, strict=True)
    }
    matched = 0
    for r in rows:
        t = float(str(r["toe_off_time_s"]))
        near = [s for k, s in by_time.items() if abs(k - t) < 0.02]
        if near and r["valid"]:
            matched += 1
            x0, v0 = near[0].toe_off_state
            assert float(str(r["toe_off_x_nd"])) == pytest.approx(x0, abs=0.02)
            assert float(str(r["toe_off_v_nd"])) == pytest.approx(v0, abs=0.02)
    assert matched >= 0.9 * len(rows)
