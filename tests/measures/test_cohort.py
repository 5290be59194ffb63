"""Cohort tables and Table 4-style Spearman correlations."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.stats

from gaitfsr.errors import InputError
from gaitfsr.measures.cohort import (
    TABLE4_COLUMNS,
    TABLE4_ROWS,
    Condition,
    Group,
    ParticipantRecord,
    cohort_table,
    group_summaries,
    spearman,
    spearman_table,
)


def _records(n: int = 12, seed: int = 3) -> list[ParticipantRecord]:
    rng = np.random.default_rng(seed)
    out = []
    for i in range(n):
        group = Group.DISABLED if i < 3 else Group.NON_DISABLED
        for cond in Condition:
            b = rng.normal(0.1, 0.02)
            m = {name: float(rng.normal()) for name in (*TABLE4_ROWS, *TABLE4_COLUMNS)}
            m["b_min_avg_m"] = b
            m["M_U_avg"] = 2.0 * b + 0.001 * rng.normal()  # strongly related
            out.append(ParticipantRecord(f"P{i:02d}", group, cond, m))
    return out


def _rank_pearson(x: np.ndarray, y: np.ndarray) -> tuple[float, float]:
    """Spearman from its definition: Pearson of average ranks; p from Student's t."""

    def ranks(v: np.ndarray) -> np.ndarray:
        order = np.argsort(v)
        r = np.empty(v.size)
        r[order] = np.arange(1, v.size + 1)
        for val in np.unique(v):  # average ties
            r[v == val] = r[v == val].mean()
        return r

    rx, ry = ranks(x), ranks(y)
    rho = float(np.corrcoef(rx, ry)[0, 1])
    n = x.size
    t = rho * math.sqrt((n - 2) / (1 - rho * rho))
    return rho, float(2 * scipy.stats.t.sf(abs(t), n - 2))


def test_spearman_matches_its_definition(rng: np.random.Generator) -> None:
    x = rng.normal(size=15)
    y = 0.5 * x + rng.normal(size=15)
    y[3] = y[4]  # a tie
    c = spearman(x, y)
    rho, p = _rank_pearson(x, y)
    assert c.rho == pytest.approx(rho, abs=1e-12)
    assert c.p_value == pytest.approx(p, rel=1e-9)
    assert c.n == 15


def test_spearman_drops_missing_pairs_and_needs_three() -> None:
    x = [1.0, 2.0, np.nan, 4.0, 5.0]
    y = [2.0, 4.0, 6.0, np.nan, 1.0]
    c = spearman(x, y)
    assert c.n == 3
    rho, _ = _rank_pearson(np.array([1.0, 2.0, 5.0]), np.array([2.0, 4.0, 1.0]))
    assert c.rho == pytest.approx(rho)
    few = spearman([1.0, 2.0], [3.0, 4.0])
    assert math.isnan(few.rho) and few.cell() == "n/a (n=2)"
    assert math.isnan(spearman([1.0, 1.0, 1.0], [1.0, 2.0, 3.0]).rho)


def test_table4_layout_and_values() -> None:
    recs = _records()
    table = spearman_table(recs)
    frame = table.to_frame()
    assert list(frame.columns) == list(TABLE4_COLUMNS)
    assert list(frame.index)[:2] == [("M_L_avg", "Lp"), ("M_L_avg", "Hp")]
    assert frame.shape == (10, 5)
    cell = table.cells[("M_U_avg", Condition.HIGH, "b_min_avg_m")]
    assert cell.rho > 0.9 and cell.significant
    assert frame.loc[("M_U_avg", "Hp"), "b_min_avg_m"] == cell.cell()
    hp = [r for r in recs if r.condition is Condition.HIGH]
    x = np.array([r.measures["M_L_avg"] for r in hp])
    y = np.array([r.measures["SPP_MAD_pct"] for r in hp])
    rho, _ = _rank_pearson(x, y)
    assert table.cells[("M_L_avg", Condition.HIGH, "SPP_MAD_pct")].rho == pytest.approx(rho)


def test_group_summaries() -> None:
    recs = _records()
    summary = group_summaries(recs, ["b_min_avg_m"])
    dis_low = [
        r.measures["b_min_avg_m"]
        for r in recs
        if r.group is Group.DISABLED and r.condition is Condition.LOW
    ]
    row = summary.loc[("b_min_avg_m", "disabled", "low")]
    assert row["n"] == 3
    assert row["mean"] == pytest.approx(np.mean(dis_low))
    assert row["sd"] == pytest.approx(np.std(dis_low, ddof=1))


def test_bad_cohorts() -> None:
    rec = ParticipantRecord("P1", Group.parse("disabled"), Condition.parse("Hp"), {"a": 1.0})
    with pytest.raises(InputError, match="duplicated: P1"):
        cohort_table([rec, rec])
    with pytest.raises(InputError, match="no participant"):
        cohort_table([])
    with pytest.raises(InputError, match="absent"):
        spearman_table([rec])
    with pytest.raises(InputError, match="unknown group"):
        Group.parse("athletes")
    assert cohort_table([rec]).loc[0, "condition"] == "high"


def test_correlations_per_condition_label_of_a_studys_own() -> None:
    recs = [
        ParticipantRecord(
            r.participant,
            "stroke" if r.group is Group.DISABLED else "older adults",
            "level" if r.condition is Condition.LOW else "slip 2 cm",
            r.measures,
        )
        for r in _records()
    ]
    table = spearman_table(recs)
    assert table.conditions == ("level", "slip 2 cm")
    frame = table.to_frame()
    assert list(frame.index)[:2] == [("M_L_avg", "level"), ("M_L_avg", "slip 2 cm")]
    thesis = spearman_table(_records())
    for (row, cond, col), cell in thesis.cells.items():
        label = "level" if cond == "low" else "slip 2 cm"
        assert table.cells[(row, label, col)] == cell
    summary = group_summaries(recs, ["b_min_avg_m"])
    assert summary.loc[("b_min_avg_m", "stroke", "level")]["n"] == 3
    with pytest.raises(InputError, match="group label must not be empty"):
        ParticipantRecord("P1", " ", "level")
