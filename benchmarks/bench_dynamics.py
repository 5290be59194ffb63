"""Batched forward-dynamics throughput against MuJoCo stepping the same body, same run.

What is compared (contact off, so both engines integrate the same equations):

- ours: :class:`gaitfsr.model.simulate.BatchSimulator`, classical RK4, dt = 1 ms,
  ``N_RUNS`` runs advanced by one compiled C call per step (CasADi ``map``, serial: one
  thread), Python loop over steps included;
- MuJoCo: the same body (``tests/model/mujoco_oracle.py``), ``integrator="RK4"``, dt = 1 ms,
  ``mujoco.rollout`` over ``N_MUJOCO_RUNS`` initial states (native loop, one thread).

Figure: model-steps per second per core (one RK4 step of one run = one model-step).
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import numpy as np

from benchmarks.common import Result, best_of
from gaitfsr.model.anthropometry import winter
from gaitfsr.model.dynamics import SwingModel
from gaitfsr.model.perturbation import NO_PERTURBATION
from gaitfsr.model.simulate import BatchSimulator

# the MuJoCo oracle is test code (an independent reference, not shipped in the wheel)
sys.path.insert(0, str(Path(__file__).parents[1] / "tests" / "model"))
from mujoco_oracle import MujocoBody

DT_S = 1e-3
N_RUNS = 1000
N_STEPS = 100
N_MUJOCO_RUNS = 100
N_MUJOCO_STEPS = 1000
TOE_OFF = np.array([0.3, 1.4, 1.7, 1.55, 1.3, 1.0, -0.2])


def _ours() -> float:
    model = SwingModel(winter(1.8, 80.0))
    sim = BatchSimulator(model, N_RUNS, DT_S)
    rng = np.random.default_rng(1)
    x0 = np.tile(np.r_[TOE_OFF, np.zeros(7)], (N_RUNS, 1))
    x0[:, 7:] = rng.uniform(-1, 1, (N_RUNS, 7))
    seconds = best_of(
        lambda: sim.run(x0, N_STEPS * DT_S, perturbation=NO_PERTURBATION, stride=N_STEPS)
    )
    return N_RUNS * N_STEPS / seconds


def _ours_full() -> float:
    """The model the evolutionary solver runs: contact (10 elements per sole) + actuators."""
    from gaitfsr.model.actuators import actuator_parameters
    from gaitfsr.model.contact import contact_parameters
    from gaitfsr.model.simulate import ControlMode

    body = winter(1.8, 80.0)
    model = SwingModel(body, contact=contact_parameters(body), actuators=actuator_parameters(body))
    sim = BatchSimulator(model, N_RUNS, DT_S, mode=ControlMode.EXCITATION)
    x0 = np.tile(np.r_[TOE_OFF, np.zeros(13)], (N_RUNS, 1))
    x0[:, 0] = -0.01  # stance foot flat, heel just above the BOS
    seconds = best_of(
        lambda: sim.run(x0, N_STEPS * DT_S, perturbation=NO_PERTURBATION, stride=N_STEPS)
    )
    return N_RUNS * N_STEPS / seconds


def _mujoco(integrator: str) -> float:
    import mujoco
    from mujoco import rollout

    oracle = MujocoBody.build(winter(1.8, 80.0), timestep_s=DT_S, integrator=integrator)
    oracle.set_state(TOE_OFF, np.zeros(7))
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    state = np.zeros(mujoco.mj_stateSize(oracle.model, spec))
    mujoco.mj_getState(oracle.model, oracle.data, state, spec)
    states = np.tile(state, (N_MUJOCO_RUNS, 1))
    seconds = best_of(
        lambda: rollout.rollout(oracle.model, oracle.data, states, nstep=N_MUJOCO_STEPS)
    )
    return N_MUJOCO_RUNS * N_MUJOCO_STEPS / seconds


def run() -> list[Result]:
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    ours = _ours()
    mujoco_rk4 = _mujoco("RK4")
    mujoco_euler = _mujoco("Euler")
    full = _ours_full()
    return [
        Result(
            name="batched forward dynamics, RK4 dt 1 ms, contact off",
            value=ours,
            unit="steps/s",
            target=mujoco_rk4,
            higher_is_better=True,
            reference=mujoco_rk4,
            reference_name="MuJoCo RK4 rollout, 1 thread",
        ),
        Result(
            name="(same, against MuJoCo's semi-implicit Euler: 1 evaluation per step)",
            value=ours,
            unit="steps/s",
            target=0.0,
            higher_is_better=True,
            reference=mujoco_euler,
            reference_name="MuJoCo Euler rollout, 1 thread",
        ),
        Result(
            name="batched RK4 dt 1 ms, contact 10/sole + actuators (no reference)",
            value=full,
            unit="steps/s",
            target=0.0,
            higher_is_better=True,
        ),
    ]


if __name__ == "__main__":
    from benchmarks.common import print_results

    print_results(run())
