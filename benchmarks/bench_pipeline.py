"""File -> per-step states: a 60 s, 100 Hz synthetic perturbed-treadmill trial in <= 1 s.

Timed: ``read_trial`` (C3D via ezc3d in a child process after the header check) plus
``step_states`` with kinematic event detection and per-step platform windows. The
treadmill recording of ``../shared/data`` is timed too (12 s, force plates, auto events).
If the benchmark-only extra ``gaitalytics`` is installed (``pip install -e .[bench]``),
its marker-based pipeline (``load_c3d_trial`` + ``detect_events``, Zeni et al. 2008) on the
same treadmill file is timed in the same run against ours (``read_trial`` +
``detect_events(kinematic)``) and the ratio printed; otherwise that row is skipped.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

from benchmarks.common import Result, best_of
from gaitfsr.mocap.events import EventMethod, detect_events
from gaitfsr.mocap.io.c3d import read_trial
from gaitfsr.mocap.steps import step_states
from gaitfsr.mocap.synthetic import SyntheticSpec, high_perturbation_below_g, synthesize_c3d

SHARED = Path(__file__).resolve().parents[1].parent / "shared" / "data"
TREADMILL = SHARED / "treadmill" / "treadmill_no_events.c3d"


def _file_to_states(path: Path, method: str) -> int:
    states = step_states(read_trial(path), method=method)
    return len(states.steps)


#: gaitalytics' label mapping for the shared treadmill file (its MappedMarkers names).
GAITALYTICS_CONFIG = """
analysis:
  markers: [LHEE, RHEE, LMT2, RMT2, LASIS, RASIS, LPSIS, RPSIS]
  analogs: []
mapping:
  markers:
    l_heel: LHEE
    r_heel: RHEE
    l_toe: LMT2
    r_toe: RMT2
    l_lat_malleoli: LLM
    r_lat_malleoli: RLM
    l_ant_hip: LASIS
    r_ant_hip: RASIS
    l_post_hip: LPSIS
    r_post_hip: RPSIS
"""


def _our_events(path: Path) -> int:
    return len(detect_events(read_trial(path, force_plates=False), EventMethod.KINEMATIC))


def _gaitalytics_seconds(path: Path, tmp: Path) -> float | None:
    """Best-of-3 time of gaitalytics' marker-based event detection; None if absent."""
    try:
        import gaitalytics.api as ga
    except ImportError:
        return None
    config_path = tmp / "gaitalytics.yaml"
    config_path.write_text(GAITALYTICS_CONFIG)
    config = ga.load_config(config_path)

    def once() -> int:
        return len(ga.detect_events(ga.load_c3d_trial(path, config), config))

    return best_of(once, repeats=3)


def run() -> list[Result]:
    results = []
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "synthetic_60s.c3d"
        spec = SyntheticSpec(
            duration_s=60.0, rate_hz=100.0, perturbation=high_perturbation_below_g()
        )
        synthesize_c3d(path, spec, with_events=False)
        n = _file_to_states(path, "kinematic")
        seconds = best_of(lambda: _file_to_states(path, "kinematic"), repeats=3)
        results.append(Result(f"60 s synthetic file -> {n} step states", seconds, "s", 1.0, False))
    if TREADMILL.is_file():
        ours = best_of(lambda: _file_to_states(TREADMILL, "auto"), repeats=3)
        results.append(Result("treadmill file (12 s) -> step states", ours, "s", 1.0, False))
        with tempfile.TemporaryDirectory() as tmp:
            reference = _gaitalytics_seconds(TREADMILL, Path(tmp))
        if reference is not None:
            events_s = best_of(lambda: _our_events(TREADMILL), repeats=3)
            results.append(
                Result(
                    "treadmill file -> events (kinematic)",
                    events_s,
                    "s",
                    reference,
                    False,
                    reference=reference,
                    reference_name="gaitalytics 0.2.2",
                )
            )
    return results


if __name__ == "__main__":
    from benchmarks.common import print_results

    print_results(run())
