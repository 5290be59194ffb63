"""The NLP's functions compiled once and cached on disk (``fsr/codegen.py``).

Against the interpreted solver of the same NLP (an independent evaluation of the same
expressions): the same optimum; a second solver of the same problem loads the cached
library without compiling; without a compiler the interpreted solver is returned with a
warning; a compiler that fails leaves no library behind.
"""

from __future__ import annotations

from pathlib import Path

import casadi as ca
import numpy as np
import pytest
from test_collocation import extreme_velocity_problem, flat_guess

from gaitfsr.fsr.ocp import codegen
from gaitfsr.fsr.ocp.collocation import SolverOptions

needs_cc = pytest.mark.skipif(codegen.compiler() is None, reason="no C compiler")

OPTS = {"print_time": False, "ipopt": {"print_level": 0, "sb": "yes"}}


def _rosenbrock() -> dict[str, ca.SX]:
    x, p = ca.SX.sym("x", 2), ca.SX.sym("p")
    return {"x": x, "p": p, "f": (1 - x[0]) ** 2 + p * (x[1] - x[0] ** 2) ** 2, "g": x[0] + x[1]}


@pytest.fixture()
def cache(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    monkeypatch.setenv("GAITFSR_CACHE_DIR", str(tmp_path))
    return tmp_path / "nlp"


@needs_cc
def test_a_compiled_solver_finds_the_interpreted_optimum_and_is_cached(
    cache: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    args = {"x0": [-1.0, 1.0], "p": 100.0, "lbg": -np.inf, "ubg": 1.5}
    plain = ca.nlpsol("plain", "ipopt", _rosenbrock(), OPTS)(**args)
    compiled = codegen.compiled_nlpsol("c", "ipopt", _rosenbrock(), OPTS)(**args)
    assert np.asarray(compiled["x"]).ravel() == pytest.approx(np.asarray(plain["x"]).ravel())
    assert len(list(cache.glob("*.so"))) == 1
    # a second solver of the same problem: no compile (a compiler call would fail)
    monkeypatch.setattr(codegen, "_compile", lambda *a: pytest.fail("compiled again"))
    warm_opts = OPTS | {"ipopt": {"print_level": 0, "sb": "yes", "mu_init": 1e-3}}
    again = codegen.compiled_nlpsol("c2", "ipopt", _rosenbrock(), warm_opts)(**args)
    assert np.asarray(again["x"]).ravel() == pytest.approx(np.asarray(plain["x"]).ravel())


def test_without_a_compiler_the_interpreted_solver_is_used_and_said(
    cache: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(codegen, "compiler", lambda: None)
    codegen._warned.clear()
    with pytest.warns(RuntimeWarning, match="no C compiler"):
        solver = codegen.compiled_nlpsol("n", "ipopt", _rosenbrock(), OPTS)
    args = {"x0": [-1.0, 1.0], "p": 100.0, "lbg": -np.inf, "ubg": 1.5}
    plain = ca.nlpsol("plain", "ipopt", _rosenbrock(), OPTS)(**args)
    out = solver(**args)
    assert solver.stats()["success"]
    assert np.asarray(out["x"]).ravel() == pytest.approx(np.asarray(plain["x"]).ravel())
    assert not cache.exists() or not list(cache.glob("*.so"))


def test_a_failing_compiler_leaves_no_library(cache: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(codegen, "compiler", lambda: "/bin/false")
    codegen._warned.clear()
    with pytest.warns(RuntimeWarning, match="compiling the NLP failed"):
        solver = codegen.compiled_nlpsol("f", "ipopt", _rosenbrock(), OPTS)
    solver(x0=[-1.0, 1.0], p=100.0, lbg=-np.inf, ubg=1.5)
    assert solver.stats()["success"]
    assert not list(cache.glob("*.so")) and not list(cache.glob("*/"))


@needs_cc
@pytest.mark.parametrize("nlp_solver", ["ipopt", "fatrop"])
def test_jit_gives_the_interpreted_answer_of_a_collocation_problem(
    cache: Path, nlp_solver: str
) -> None:
    from gaitfsr.fsr.ocp.stagewise import build_nlp

    ocp = extreme_velocity_problem("pendulum")
    guess = flat_guess(-0.5, 1.0, 0.5)
    plain = build_nlp(ocp, 10, SolverOptions(nlp_solver=nlp_solver)).solve([-0.5], guess)
    jit = build_nlp(ocp, 10, SolverOptions(nlp_solver=nlp_solver, jit=True))
    compiled = jit.solve([-0.5], guess)
    assert plain.success and compiled.success
    assert compiled.x[0, 1] == pytest.approx(plain.x[0, 1], abs=1e-7)
    assert list(cache.glob("*.so"))
