from __future__ import annotations

import math
import warnings
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from gaitfsr.errors import InputError
from gaitfsr.model.perturbation import (
    Axis,
    PerturbationKind,
    PerturbationWarning,
    Sinusoid,
    read_track_csv,
    recorded,
    rotation,
    sum_of_sinusoids,
    vertical,
)
from gaitfsr.units import G


@given(st.floats(0.001, 0.2), st.floats(0.1, 5.0), st.floats(-math.pi, math.pi))
def test_sinusoid_derivatives_match_finite_differences(a: float, f: float, ph: float) -> None:
    p = vertical(a, f, ph)
    t = np.linspace(0.0, 1.0, 2001)
    m = p.sample(t)
    dt = t[1] - t[0]
    fd_vel = np.gradient(m.vertical_m, dt)
    fd_acc = np.gradient(m.vertical_velocity_m_s, dt)
    scale_v = a * 2 * math.pi * f
    assert np.max(np.abs(fd_vel[2:-2] - m.vertical_velocity_m_s[2:-2])) < 1e-3 * scale_v + 1e-12
    assert (
        np.max(np.abs(fd_acc[2:-2] - m.vertical_acceleration_m_s2[2:-2]))
        < 1e-3 * scale_v * (2 * math.pi * f) + 1e-12
    )


def test_kinds() -> None:
    assert vertical(0.05, 1.0).kind is PerturbationKind.VERTICAL
    assert rotation(math.radians(5), 1.0).kind is PerturbationKind.ROTATION
    both = sum_of_sinusoids([Sinusoid(Axis.VERTICAL, 0.05, 1.0), Sinusoid(Axis.PITCH, 0.02, 3.0)])
    assert both.kind is PerturbationKind.COMBINED
    assert vertical(0.0, 1.0).kind is PerturbationKind.NONE


def test_thesis_3hz_conditions_exceed_gravity() -> None:
    # 3 Hz +-10 cm reaches (2 pi 3)^2 0.1 = 3.55 g (brief; thesis Table 1 conditions).
    strong = vertical(0.10, 3.0)
    assert strong.peak_downward_acceleration() / G == pytest.approx(3.62, abs=0.01)
    with pytest.warns(PerturbationWarning, match="faster than gravity"):
        assert strong.warn_if_exceeds_gravity()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert not vertical(0.05, 1.0).warn_if_exceeds_gravity()


def test_negative_frequency_rejected() -> None:
    with pytest.raises(InputError, match="frequency_hz"):
        vertical(0.05, -1.0)


def test_recorded_track_validation_and_interpolation() -> None:
    t = np.linspace(0.0, 2.0, 201)
    y = 0.03 * np.sin(2 * math.pi * 1.0 * t)
    p = recorded(t, y, np.zeros_like(t))
    m = p.sample(np.array([0.125, 0.5]))
    assert m.vertical_m == pytest.approx(
        0.03 * np.sin(2 * math.pi * np.array([0.125, 0.5])), abs=1e-5
    )
    assert m.vertical_acceleration_m_s2[0] == pytest.approx(
        -0.03 * (2 * math.pi) ** 2 * math.sin(2 * math.pi * 0.125), rel=1e-2
    )
    bad = y.copy()
    bad[10] = np.nan
    with pytest.raises(InputError, match="NaN"):
        recorded(t, bad, np.zeros_like(t))
    with pytest.raises(InputError, match="increasing"):
        recorded(t[::-1], y, np.zeros_like(t))


def test_gravity_violation_reason() -> None:
    # 3 Hz +-5 cm: peak (2 pi 3)^2 0.05 = 1.81 g, reached within a 0.8 s swing
    reason = vertical(0.05, 3.0).gravity_violation(0.8)
    assert reason is not None and "1.81 g" in reason
    assert vertical(0.05, 1.0).gravity_violation(0.8) is None


def test_sinusoids_beyond_the_accepted_ranges_are_input_errors() -> None:
    from gaitfsr.model.perturbation import MAX_AMPLITUDE_M, MAX_AMPLITUDE_RAD, MAX_FREQUENCY_HZ

    Sinusoid(Axis.VERTICAL, MAX_AMPLITUDE_M, MAX_FREQUENCY_HZ)  # the bounds themselves pass
    Sinusoid(Axis.PITCH, MAX_AMPLITUDE_RAD, MAX_FREQUENCY_HZ)
    with pytest.raises(InputError, match=r"amplitude \(m\) must be at most 0\.5 m"):
        Sinusoid(Axis.VERTICAL, 1e9, 1.0)
    with pytest.raises(InputError, match=r"amplitude \(deg\) must be at most 30 deg"):
        Sinusoid(Axis.PITCH, math.radians(1e9), 1.0)
    with pytest.raises(InputError, match=r"frequency_hz must be at most 20 Hz"):
        Sinusoid(Axis.VERTICAL, 0.05, 1e9)


def test_a_condition_named_by_kind_f_and_a_is_the_sinusoids_of_its_axes() -> None:
    from gaitfsr.model.perturbation import NO_PERTURBATION, perturbation_of

    assert perturbation_of(PerturbationKind.VERTICAL, 3.0, 0.05, 0.2) == vertical(0.05, 3.0)
    assert perturbation_of(PerturbationKind.ROTATION, 1.0, 0.05, 0.2, 0.3) == rotation(
        0.2, 1.0, 0.3
    )
    both = perturbation_of(PerturbationKind.COMBINED, 1.0, 0.05, 0.2)
    assert both == sum_of_sinusoids(
        [Sinusoid(Axis.VERTICAL, 0.05, 1.0), Sinusoid(Axis.PITCH, 0.2, 1.0)]
    )
    assert perturbation_of(PerturbationKind.NONE, 1.0, 0.05) == NO_PERTURBATION
    assert both.kind is PerturbationKind.COMBINED


def test_track_csv_line_numbers_count_comments_and_crlf(tmp_path: Path) -> None:
    """A byte-order mark, Windows line ends and a comment line: the bad cell is named on
    the file's own line 4."""
    path = tmp_path / "track.csv"
    path.write_bytes("\ufefftime_s,vertical_m,pitch_rad\r\n# lab\r\n0,0,0\r\n0.1,x,0\r\n".encode())
    with pytest.raises(InputError, match=r"line 4, column vertical_m: 'x' is not a number"):
        read_track_csv(path)


def test_a_sinusoidal_kind_without_its_frequency_or_amplitude_lacks_motion() -> None:
    from gaitfsr.model.perturbation import PerturbationKind as K
    from gaitfsr.model.perturbation import lacks_motion

    assert not lacks_motion(K.VERTICAL, 1.0, 0.05, 0.0)  # the rotation amplitude is not its
    assert not lacks_motion(K.ROTATION, 3.0, 0.0, 0.1)
    assert not lacks_motion(K.COMBINED, 1.0, 0.02, 0.03)
    assert lacks_motion(K.VERTICAL, 0.0, 0.05, 0.0)
    assert lacks_motion(K.ROTATION, 3.0, 0.05, 0.0)
    assert lacks_motion(K.COMBINED, 1.0, 0.02, 0.0)
    assert not lacks_motion(K.NONE, 0.0, 0.0, 0.0)  # unperturbed walking has nothing to lack
    assert not lacks_motion(K.RECORDED, 0.0, 0.0, 0.0)
