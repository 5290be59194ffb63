"""Measures figures: their content, not their pixels."""

from __future__ import annotations

import io
import math

import numpy as np
import pytest
from matplotlib.collections import PathCollection
from measures_builders import walking_trial

from gaitfsr.errors import InputError
from gaitfsr.fsr.published.tables import fsr_limits
from gaitfsr.measures.cohort import Condition, Group, ParticipantRecord
from gaitfsr.measures.exfsr import extended_fsr, step_margin
from gaitfsr.report.measures_figures import (
    FIG12_MEASURES,
    cohort_figure,
    exfsr_step_figure,
    toe_off_states_figure,
)

LIMITS = fsr_limits("vertical", 1.0, amplitude_m=0.01)


def _png(fig) -> bytes:  # type: ignore[no-untyped-def]
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    return buf.getvalue()


def test_toe_off_figure_shows_limits_and_shares() -> None:
    x0 = np.array([-0.5, -0.5, -0.8, -1.2])
    lo, up = LIMITS.lower.value(x0), LIMITS.upper.value(x0)
    v0 = np.array([lo[0] + 0.01, up[1] + 0.05, 0.5 * (lo[2] + up[2]), lo[3] - 0.1])
    sets = {"non-disabled": (x0, v0), "amputee": (x0[:2], v0[:2])}
    inside = {label: LIMITS.contains(x, v) for label, (x, v) in sets.items()}
    fig = toe_off_states_figure(LIMITS, sets, inside=inside)
    ax = fig.axes[0]
    lower_line, upper_line = ax.get_lines()[:2]
    np.testing.assert_allclose(lower_line.get_ydata(), LIMITS.lower.value(lower_line.get_xdata()))
    np.testing.assert_allclose(upper_line.get_ydata(), LIMITS.upper.value(upper_line.get_xdata()))
    scatters = [c for c in ax.collections if isinstance(c, PathCollection)]
    assert [len(c.get_offsets()) for c in scatters] == [4, 2]
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "non-disabled: 4 toe-offs, 50.0% inside" in legend
    assert "amputee: 2 toe-offs, 50.0% inside" in legend
    assert _png(fig).startswith(b"\x89PNG")
    with pytest.raises(InputError):
        toe_off_states_figure(LIMITS, {}, inside={})


def test_exfsr_step_figure_marks_the_margins() -> None:
    step = walking_trial(1).steps[0]
    ex = extended_fsr(LIMITS, step.gap_nd)
    m = step_margin(ex, step.time_s, step.x_nd, step.v_nd)
    fig = exfsr_step_figure(ex, step, m)
    ax = fig.axes[0]
    labels = [line.get_label() for line in ax.get_lines()]
    assert f"M_L(n) = {m.m_lower:+.3f} at t = {m.t_lower_s:.2f} s" in labels
    assert f"M_U(n) = {m.m_upper:+.3f} at t = {m.t_upper_s:.2f} s" in labels
    # the dotted connectors are as long as |M_L| and |M_U|: the drawn geometry is exact
    dotted = [line for line in ax.get_lines() if line.get_linestyle() == ":"]
    lengths = sorted(
        math.hypot(*(np.diff(line.get_xdata())[0], np.diff(line.get_ydata())[0])) for line in dotted
    )
    assert lengths == pytest.approx(sorted([abs(m.m_lower), abs(m.m_upper)]), abs=1e-9)
    u_line = next(
        line for line in ax.get_lines() if line.get_label() == "ExFSR upper limit U_ex(x)"
    )
    xs = u_line.get_xdata()
    np.testing.assert_allclose(u_line.get_ydata(), LIMITS.upper.value(xs - (step.gap_nd + 1)))
    assert _png(fig).startswith(b"\x89PNG")


def test_cohort_figure_panels_and_points() -> None:
    rng = np.random.default_rng(2)
    recs = [
        ParticipantRecord(
            f"P{i}",
            Group.DISABLED if i < 3 else Group.NON_DISABLED,
            cond,
            {name: float(rng.normal()) for name, _ in FIG12_MEASURES},
        )
        for i in range(8)
        for cond in Condition
    ]
    recs[0] = ParticipantRecord("P0", Group.DISABLED, Condition.LOW, {"M_L_avg": float("nan")})
    fig = cohort_figure(recs)
    assert len(fig.axes) == len(FIG12_MEASURES)
    assert [ax.get_title() for ax in fig.axes][:2] == ["M_L,avg (nd)", "M_U,avg (nd)"]
    counts = [sum(len(c.get_offsets()) for c in ax.collections) for ax in fig.axes]
    assert counts[0] == 15  # 16 trials, one without M_L_avg
    assert counts[1:] == [15] * (len(FIG12_MEASURES) - 1)  # P0/Lp has only M_L_avg (NaN)
    assert _png(fig).startswith(b"\x89PNG")


def test_cohort_figure_draws_a_studys_own_labels() -> None:
    rng = np.random.default_rng(4)
    groups = ["children", "children", "older adults", "Non-Disabled"]
    recs = [
        ParticipantRecord(
            f"P{i}", group, cond, {name: float(rng.normal()) for name, _ in FIG12_MEASURES}
        )
        for i, group in enumerate(groups)
        for cond in ("level", "slip", "lateral 2 cm")
    ]
    fig = cohort_figure(recs)
    ax = fig.axes[0]
    assert [t.get_text() for t in ax.get_xticklabels()] == ["level", "slip", "lateral 2 cm"]
    series = {c.get_label(): len(c.get_offsets()) for c in ax.collections}
    # the thesis's group first (its marker), then the study's in order of appearance
    assert list(series)[:3] == ["non-disabled, level", "children, level", "older adults, level"]
    assert series["children, slip"] == 2 and len(series) == 9
    legend = [t.get_text() for t in fig.legends[0].get_texts()]
    assert len(legend) == 9 and "older adults, lateral 2 cm" in legend
    assert _png(fig).startswith(b"\x89PNG")
