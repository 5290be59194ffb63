"""compute_fsr is a one-condition run of the sweep's engine: the same tasks, so the same
keys and answers as ``fsr sweep`` for that condition, a seed task of its own under a
perturbation, and a body given whole where Winter's table does not build it."""

from __future__ import annotations

import math
from dataclasses import replace

import pytest

from gaitfsr.fsr.ocp.collocation import SolverOptions
from gaitfsr.fsr.ocp.problem import FSRFormulation, Limit, ReactionConstraint
from gaitfsr.fsr.points.policy import DEFAULT_N_INTERVALS, DEFAULT_POSITIONS_ND
from gaitfsr.fsr.region import region_run
from gaitfsr.fsr.sweep.conditions import (
    BodySpec,
    Condition,
    GivenBody,
    body_from_spec,
    body_spec_of,
    thesis_conditions,
)
from gaitfsr.fsr.sweep.engine import STARTS, SweepSettings, build_tasks
from gaitfsr.model.anthropometry import BodyParameters, StrengthProfile, winter
from gaitfsr.model.perturbation import NO_PERTURBATION, PerturbationKind, perturbation_of

NAMED = {c.name: c for c in thesis_conditions()}


def _region_keys(perturbation: object, form: FSRFormulation | None = None) -> list[str]:
    condition, settings = region_run(
        winter(),
        perturbation,  # type: ignore[arg-type]
        DEFAULT_POSITIONS_ND,
        (Limit.LOWER, Limit.UPPER),
        form or FSRFormulation(),
        DEFAULT_N_INTERVALS,
        SolverOptions(),
        True,
        perturbation is not NO_PERTURBATION,
    )
    tasks, _ = build_tasks([condition], settings)
    return [t.key for t in tasks]


def test_an_unperturbed_region_has_the_sweeps_tasks_for_that_condition() -> None:
    tasks, _ = build_tasks([NAMED["none-strict"]], SweepSettings())
    assert _region_keys(NO_PERTURBATION) == [t.key for t in tasks]


def test_a_soft_formulation_is_the_soft_contact_condition() -> None:
    soft = FSRFormulation().with_(toe_reaction=ReactionConstraint.SOFT)
    strict_keys = set(_region_keys(NO_PERTURBATION))
    soft_keys = _region_keys(NO_PERTURBATION, soft)
    assert not strict_keys & set(soft_keys)
    cond = NAMED["vertical-3Hz-5cm-soft"]
    shaken = perturbation_of(PerturbationKind.VERTICAL, 3.0, 0.05, 0.0)
    _, refs = build_tasks([NAMED["none-strict"], cond], SweepSettings())
    mine = {r.key for r in refs if r.condition == cond.name}
    assert set(_region_keys(shaken, soft)) == mine | {
        r.key for r in refs if r.condition == "none-strict" and r.x_nd == -1.25
    }


def test_a_perturbed_region_seeds_from_its_own_task_a_sweep_would_share() -> None:
    cond = NAMED["vertical-1Hz-5cm-strict"]
    shaken = perturbation_of(PerturbationKind.VERTICAL, 1.0, 0.05, 0.0)
    keys = _region_keys(shaken)
    _, refs = build_tasks([NAMED["none-strict"], cond], SweepSettings())
    chain = [r.key for r in refs if r.condition == cond.name]
    seeds = [r.key for r in refs if r.condition == "none-strict" and r.x_nd == -1.25]
    assert keys == chain + seeds  # the chain's tasks, then the two seeds (one a limit)
    # a sweep of the perturbed condition alone makes the same seed tasks
    alone, alone_refs = build_tasks([cond], SweepSettings())
    assert [t.key for t in alone] == keys and len(alone) == len(alone_refs) + 2
    anchors = [t for t in alone if t.spec.get(STARTS)]
    assert sorted(t.after for t in anchors) == sorted(seeds)  # type: ignore[type-var]


def test_a_body_winters_table_builds_is_named_as_a_sweep_names_it() -> None:
    body = winter(1.62, 58.5, StrengthProfile.OLDER_FEMALE, 0.9)
    assert body_spec_of(body) == BodySpec(1.62, 58.5, StrengthProfile.OLDER_FEMALE, 0.9)


def test_any_other_body_is_given_whole_and_rebuilt_exactly() -> None:
    base = winter(1.75, 70.0)
    heavy_foot = replace(
        base.segments[0], mass_kg=base.segments[0].mass_kg * 1.5, inertia_kgm2=0.0123456789
    )
    body = replace(base, segments=(heavy_foot, *base.segments[1:]), source="a lab's own table")
    spec = body_spec_of(body)
    assert isinstance(spec, GivenBody)
    again = body_from_spec(spec.to_dict())
    assert again == body and isinstance(again, BodyParameters)
    assert BodyParameters.from_spec(body.to_spec()) == body
    # a given body's tasks differ from the table's: its numbers are in the key
    cond = Condition("given", PerturbationKind.NONE, body=spec)
    plain = Condition("plain", PerturbationKind.NONE, body=body_spec_of(base))
    (a, *_), _ = build_tasks([cond], SweepSettings(positions_nd=(-1.0,)))
    (b, *_), _ = build_tasks([plain], SweepSettings(positions_nd=(-1.0,)))
    assert a.key != b.key
    assert math.isclose(a.spec["body"]["parameters"]["segments"][0]["inertia_kgm2"], 0.0123456789)


def test_a_mangled_body_spec_is_an_input_error() -> None:
    from gaitfsr.errors import InputError

    spec = winter().to_spec()
    del spec["foot"]
    with pytest.raises(InputError, match="body's spec"):
        BodyParameters.from_spec(spec)


def test_a_regions_actuator_source_is_the_body_models() -> None:
    from gaitfsr.fsr.points.body_model import actuator_source, body_model

    body = winter(1.62, 58.5, StrengthProfile.OLDER_FEMALE, 0.9)
    _, actuators = body_model(body, NO_PERTURBATION, FSRFormulation())
    assert actuator_source(body) == actuators.source
