"""A condition named by (kind, f, A) and the BOS motion it stands for."""

from __future__ import annotations

import math

import pytest

import gaitfsr.model.perturbation_condition as module
from gaitfsr.errors import InputError
from gaitfsr.model.perturbation import (
    NO_PERTURBATION,
    Axis,
    PerturbationKind,
    Sinusoid,
    sum_of_sinusoids,
)
from gaitfsr.model.perturbation_condition import PerturbationCondition


@pytest.mark.parametrize(
    ("text", "sinusoids"),
    [
        ("vertical 1Hz 5cm", [Sinusoid(Axis.VERTICAL, 0.05, 1.0)]),
        ("rotation 3 Hz 10 deg", [Sinusoid(Axis.PITCH, math.radians(10.0), 3.0)]),
        (
            "combined 2Hz 20mm 2deg",
            [Sinusoid(Axis.VERTICAL, 0.02, 2.0), Sinusoid(Axis.PITCH, math.radians(2.0), 2.0)],
        ),
    ],
)
def test_a_conditions_perturbation_is_the_zero_phase_sinusoids_of_its_axes(
    text: str, sinusoids: list[Sinusoid]
) -> None:
    got = PerturbationCondition.parse(text).perturbation()
    expected = sum_of_sinusoids(sinusoids)
    assert [s.axis for s in got.sinusoids] == [s.axis for s in expected.sinusoids]
    for a, b in zip(got.sinusoids, expected.sinusoids, strict=True):
        assert a.amplitude == pytest.approx(b.amplitude, rel=1e-12)
        assert a.frequency_hz == b.frequency_hz and a.phase_rad == 0.0
    assert got.pivot_xy_m == (0.0, 0.0)  # the stance toe (Fig. 6b)


def test_no_perturbation_is_the_still_platform() -> None:
    assert PerturbationCondition().perturbation() == NO_PERTURBATION
    assert PerturbationCondition.parse("none").kind is PerturbationKind.NONE


def test_the_perturbation_is_built_by_the_one_kind_f_a_builder(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    calls: list[tuple[object, ...]] = []
    real = module.perturbation_of

    def counting(*args: object) -> object:
        calls.append(args)
        return real(*args)  # type: ignore[arg-type]

    monkeypatch.setattr(module, "perturbation_of", counting)
    PerturbationCondition(PerturbationKind.VERTICAL, 1.0, 0.01).perturbation()
    assert calls == [(PerturbationKind.VERTICAL, 1.0, 0.01, 0.0, 0.0)]  # phase 0 (Table 1)


def test_from_values_checks_each_value_once_and_names_it_as_given() -> None:
    """The one (kind, f, A) builder of the commands' flags (fsr compute, fsr table, live):
    the model's ranges (model/perturbation.py), messages naming what the user typed."""
    flags = {"kind": "--perturbation", "frequency_hz": "--f", "amplitude_deg": "--a"}
    got = PerturbationCondition.from_values("rotation", 3.0, None, 10.0, names=flags)
    assert got == PerturbationCondition(PerturbationKind.ROTATION, 3.0, 0.0, math.radians(10.0))
    with pytest.raises(InputError, match=r"^--a must be at most 30 deg, got 1000000000\.0"):
        PerturbationCondition.from_values("rotation", 1.0, None, 1e9, names=flags)
    with pytest.raises(InputError, match=r"^--f must be at most 20 Hz, got inf"):
        PerturbationCondition.from_values("rotation", math.inf, None, 5.0, names=flags)
    with pytest.raises(InputError, match=r"^--perturbation rotation needs --f and --a$"):
        PerturbationCondition.from_values("rotation", names=flags)
    with pytest.raises(InputError, match=r"^amplitude_m must be >= 0 m"):
        PerturbationCondition.from_values("combined", 1.0, -0.01, 2.0)
    with pytest.raises(InputError, match="unknown perturbation kind 'wobble'"):
        PerturbationCondition.from_values("wobble", 1.0, 0.01)
    with pytest.raises(InputError, match="recorded track has no"):
        PerturbationCondition.from_values("recorded", 1.0, 0.01)
    assert PerturbationCondition.from_values("none", 1.0, 0.01) == PerturbationCondition()


def test_from_values_keeps_radians_as_given() -> None:
    """live gives its angle in radians: no round trip through degrees changes it."""
    rad = 0.1234567890123
    got = PerturbationCondition.from_values("rotation", 1.0, amplitude_rad=rad)
    assert got.amplitude_rad == rad
    with pytest.raises(InputError, match=r"^--amplitude must be at most 30 deg"):
        PerturbationCondition.from_values(
            "rotation", 1.0, amplitude_rad=1.0, names={"amplitude_rad": "--amplitude"}
        )
