"""The first guess that starts inside the toe-off box (``fsr/toe_off_guess.py``).

Checked against the problem's own boundary rows (``FSRProblem._toe_off_rows``, the rows
the NLP holds the solution to): the linear guess starts outside the grounded box, the
toe-off guess inside it, from the same postures.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from gaitfsr.fsr.problem import THESIS_LITERAL, FSRFormulation, FSRProblem, Limit
from gaitfsr.fsr.region import body_model
from gaitfsr.fsr.toe_off_guess import segment_rates, toe_off_consistent
from gaitfsr.model.anthropometry import winter
from gaitfsr.model.indices import Segment
from gaitfsr.model.joints import JOINT_MATRIX
from gaitfsr.model.perturbation import NO_PERTURBATION


def _violation(problem: FSRProblem, x0: np.ndarray) -> float:
    sym = ca.SX.sym("x0", 20)
    rows = problem._toe_off_rows(sym)
    f = ca.Function("rows", [sym], [ca.vertcat(*[r[0] for r in rows])])
    values = np.asarray(f(x0), dtype=float).ravel()
    lo, hi = np.array([r[1] for r in rows]), np.array([r[2] for r in rows])
    return float(np.max(np.maximum(lo - values, 0) + np.maximum(values - hi, 0)))


def test_segment_rates_invert_the_joint_map() -> None:
    # Joint order: stance ankle, knee, hip, swing hip, knee, ankle
    phid = np.array([0.3, 1.1, -1.4, 2.5, 5.4, -5.1])
    qd = segment_rates(phid, hat_rate=0.2)
    got = JOINT_MATRIX @ qd
    # every joint but the stance ankle (which follows from the flat stance foot)
    assert got[1:] == pytest.approx(phid[1:])
    assert qd[Segment.RIGHT_FOOT] == 0.0 and qd[Segment.HAT] == pytest.approx(0.2)


@pytest.mark.parametrize("limit", list(Limit))
def test_the_toe_off_guess_starts_inside_the_grounded_box(limit: Limit) -> None:
    form = FSRFormulation()
    dyn, act = body_model(winter(), NO_PERTURBATION, form)
    problem = FSRProblem(winter(), NO_PERTURBATION, limit, dyn, act, form)
    linear = problem.guess(-1.25)
    guess = toe_off_consistent(problem, linear)
    assert _violation(problem, linear.x[0]) > 0.1  # the linear guess's rates and moments
    assert _violation(problem, guess.x[0]) < 1e-6
    # the same postures at both ends, the same duration
    assert guess.x[0, :7] == pytest.approx(linear.x[0, :7])
    assert guess.x[-1, :7] == pytest.approx(linear.x[-1, :7])
    assert guess.duration_s == linear.duration_s
    # the angles' rates are the derivative of the angles (a trajectory, not two pieces)
    qd_num = np.gradient(guess.x[:, :7], guess.time_s, axis=0)
    assert np.max(np.abs(qd_num[1:-1] - guess.x[1:-1, 7:14])) < 0.1 * np.max(
        np.abs(guess.x[:, 7:14])
    )


def test_without_rate_or_moment_boxes_the_guess_is_unchanged() -> None:
    dyn, act = body_model(winter(), NO_PERTURBATION, THESIS_LITERAL)
    problem = FSRProblem(winter(), NO_PERTURBATION, Limit.LOWER, dyn, act, THESIS_LITERAL)
    linear = problem.guess(-1.25)
    assert toe_off_consistent(problem, linear) is linear
