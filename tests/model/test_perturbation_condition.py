"""A condition named by (kind, f, A) and the BOS motion it stands for."""

from __future__ import annotations

import math

import pytest

import gaitfsr.model.perturbation_condition as module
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
    assert calls == [(PerturbationKind.VERTICAL, 1.0, 0.01, 0.0)]
