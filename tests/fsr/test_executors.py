"""Executors and the resume loop, with a cheap deterministic stand-in task."""

from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from gaitfsr.errors import InputError
from gaitfsr.fsr.points.status import PointStatus
from gaitfsr.fsr.sweep.cache import MemoryPointCache, PointCache, Task
from gaitfsr.fsr.sweep.executors import (
    DaskTaskExecutor,
    ProcessPoolTaskExecutor,
    SerialExecutor,
    make_executor,
    probe_chain_task,
    probe_task,
    run_tasks,
)


def _tasks(n: int, **extra: object) -> list[Task]:
    return [Task({"x": -2.0 + 0.1 * i, **extra}) for i in range(n)]


def _values(summary_records: dict) -> dict[str, float]:  # type: ignore[type-arg]
    return {k: r.result.get("value") for k, r in summary_records.items()}


def test_serial_run_then_resume_runs_nothing(tmp_path: Path) -> None:
    cache = PointCache(tmp_path)
    tasks = _tasks(6)
    first = run_tasks(tasks, probe_task, cache, SerialExecutor(), progress=False)
    assert first.computed == 6 and first.reused == 0
    for task in tasks:
        x = float(task.spec["x"])
        assert first.records[task.key].result["value"] == pytest.approx(math.sin(x) + x * x / 7)
    again = run_tasks(tasks, probe_task, cache, SerialExecutor(), progress=False)
    assert again.computed == 0 and again.reused == 6
    assert _values(dict(again.records)) == _values(dict(first.records))


def test_failures_are_recorded_and_retried_only_when_asked(tmp_path: Path) -> None:
    cache = PointCache(tmp_path)
    bad = Task({"x": 0.5, "fail": True})
    infeasible = Task({"x": 0.7, "infeasible": True})
    good = Task({"x": 0.9})
    summary = run_tasks(
        [bad, infeasible, good], probe_task, cache, SerialExecutor(), progress=False
    )
    record = summary.records[bad.key]
    assert record.status is PointStatus.FAILED
    assert "RuntimeError" in record.message and "x=0.5" in record.message
    assert summary.records[infeasible.key].status is PointStatus.INFEASIBLE
    assert summary.failed == 1
    plain = run_tasks([bad, infeasible, good], probe_task, cache, SerialExecutor(), progress=False)
    assert plain.computed == 0
    retried = run_tasks(
        [bad, infeasible, good],
        probe_task,
        cache,
        SerialExecutor(),
        retry_failed=True,
        progress=False,
    )
    assert retried.computed_keys == (bad.key,)
    assert retried.records[bad.key].attempts == 2


def test_process_pool_matches_serial(tmp_path: Path) -> None:
    tasks = _tasks(8)
    serial = run_tasks(
        tasks, probe_task, PointCache(tmp_path / "a"), SerialExecutor(), progress=False
    )
    with ProcessPoolTaskExecutor(workers=2) as pool:
        pooled = run_tasks(tasks, probe_task, PointCache(tmp_path / "b"), pool, progress=False)
    assert pooled.computed == 8
    assert _values(dict(pooled.records)) == _values(dict(serial.records))


@pytest.mark.slow
def test_dask_local_cluster_matches_local_path(tmp_path: Path) -> None:
    tasks = [*_tasks(8), Task({"x": 3.0, "fail": True})]
    local = run_tasks(
        tasks, probe_task, PointCache(tmp_path / "a"), SerialExecutor(), progress=False
    )
    with DaskTaskExecutor(local_workers=2) as dask:
        assert "LocalCluster" in dask.describe()
        remote = run_tasks(tasks, probe_task, PointCache(tmp_path / "b"), dask, progress=False)
    assert remote.computed == len(tasks)
    assert _values(dict(remote.records)) == _values(dict(local.records))
    assert {k: r.status for k, r in remote.records.items()} == {
        k: r.status for k, r in local.records.items()
    }
    # the records are on disk, identical in content to the local path's
    again = run_tasks(
        tasks, probe_task, PointCache(tmp_path / "b"), SerialExecutor(), progress=False
    )
    assert again.computed == 0


_SWEEP_SCRIPT = textwrap.dedent(
    """
    import sys
    from gaitfsr.fsr.sweep.cache import PointCache, Task
    from gaitfsr.fsr.sweep.executors import ProcessPoolTaskExecutor, probe_task, run_tasks
    if __name__ == "__main__":
        root, n = sys.argv[1], int(sys.argv[2])
        tasks = [Task({"x": -2.0 + 0.1 * i, "sleep_s": 0.05}) for i in range(n)]
        with ProcessPoolTaskExecutor(workers=2) as pool:
            run_tasks(tasks, probe_task, PointCache(root), pool, progress=False)
    """
)


def test_killed_sweep_resumes_without_recomputing_or_missing(tmp_path: Path) -> None:
    n = 40
    root = tmp_path / "cache"
    script = tmp_path / "sweep.py"
    script.write_text(_SWEEP_SCRIPT, encoding="utf-8")
    proc = subprocess.Popen(
        [sys.executable, str(script), str(root), str(n)], start_new_session=True
    )
    cache = PointCache(root)
    deadline = time.monotonic() + 60
    while len(list(cache.keys())) < 8 and time.monotonic() < deadline:
        time.sleep(0.02)
    os.killpg(proc.pid, signal.SIGKILL)  # the whole process group we started: main + workers
    proc.wait()
    time.sleep(0.2)
    done_before = set(cache.keys())
    assert 0 < len(done_before) < n, "the kill should land midway through the sweep"

    tasks = [Task({"x": -2.0 + 0.1 * i, "sleep_s": 0.05}) for i in range(n)]
    resumed = run_tasks(tasks, probe_task, cache, SerialExecutor(), progress=False)
    assert set(resumed.computed_keys).isdisjoint(done_before)  # nothing done twice
    assert set(resumed.computed_keys) | done_before == {t.key for t in tasks}  # nothing missed
    assert len(resumed.computed_keys) == len(set(resumed.computed_keys))
    assert all(r.status is PointStatus.SOLVED for r in resumed.records.values())
    assert len(resumed.records) == n


def test_make_executor_choices() -> None:
    assert isinstance(make_executor(workers=1), SerialExecutor)
    pool = make_executor(workers=2)
    assert isinstance(pool, ProcessPoolTaskExecutor) and pool.workers == 2
    assert make_executor().describe().startswith("local process pool")
    with pytest.raises(InputError, match="at most one"):
        make_executor(scheduler="tcp://127.0.0.1:1", dask_local=2)
    with pytest.raises(InputError, match="--workers"):
        make_executor(workers=0)
    with pytest.raises(InputError, match="tcp://"):
        DaskTaskExecutor(scheduler="localhost:8786")


@pytest.mark.slow
def test_dask_sweep_gives_the_local_sweeps_tables(tmp_path: Path) -> None:
    import cloudpickle
    import test_sweep

    from gaitfsr.fsr.sweep.conditions import thesis_conditions
    from gaitfsr.fsr.sweep.engine import SweepSettings, run_sweep, table1_records

    cloudpickle.register_pickle_by_value(test_sweep)  # Dask workers cannot import tests
    try:
        conditions = [
            c for c in thesis_conditions() if "1Hz" in c.name or c.name.startswith("none")
        ]
        settings = SweepSettings(positions_nd=(-2.0, -1.0, 0.0))
        local = run_sweep(
            conditions, settings, PointCache(tmp_path / "a"), SerialExecutor(),
            progress=False, point_function=test_sweep.fake_point,
        )  # fmt: skip
        with DaskTaskExecutor(local_workers=2) as dask:
            remote = run_sweep(
                conditions, settings, PointCache(tmp_path / "b"), dask,
                progress=False, point_function=test_sweep.fake_point,
            )  # fmt: skip
    finally:
        cloudpickle.unregister_pickle_by_value(test_sweep)
    assert remote.summary.computed == local.summary.computed == len(conditions) * 2 * 3
    assert table1_records(list(remote.fits)) == table1_records(list(local.fits))


def test_progress_bar_reports_done_and_failed(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    tasks = [*_tasks(3), Task({"x": 9.0, "fail": True})]
    run_tasks(tasks, probe_task, PointCache(tmp_path), SerialExecutor(), progress=True)
    err = capsys.readouterr().err
    assert "4/4" in err and "1 failed" in err


# -- warm-start chains ------------------------------------------------------------------


def _chain(n: int, sleep_s: float = 0.0) -> list[Task]:
    """Two chains of n tasks each, every task warm-starting from the previous one."""
    tasks: list[Task] = []
    for branch in (0, 1):
        prev: str | None = None
        for i in range(n):
            spec: dict[str, object] = {"x": branch + 0.1 * i, "sleep_s": sleep_s}
            if prev is not None:
                spec["warm_start_from"] = prev
            task = Task(spec)
            tasks.append(task)
            prev = task.key
    return tasks


def _expected_chain(n: int) -> list[float]:
    """probe_chain_task's values, worked out by hand: v_i = f(x_i) + v_{i-1} / 2."""
    out = []
    for branch in (0, 1):
        prev = None
        for i in range(n):
            x = branch + 0.1 * i
            v = math.sin(x) + x * x / 7.0 + (0.5 * prev if prev is not None else 0.0)
            out.append(v)
            prev = v
    return out


def test_chains_run_in_order_and_pass_their_warm_starts(tmp_path: Path) -> None:
    tasks = list(reversed(_chain(5)))  # the given order must not matter
    summary = run_tasks(
        tasks, probe_chain_task, PointCache(tmp_path), SerialExecutor(), progress=False
    )
    values = [summary.records[t.key].result["value"] for t in reversed(tasks)]
    assert values == pytest.approx(_expected_chain(5), rel=1e-12)
    assert PointCache(tmp_path).get_warm(tasks[0].key) is not None


def test_chain_gives_the_same_answers_on_a_process_pool(tmp_path: Path) -> None:
    tasks = _chain(4)
    with ProcessPoolTaskExecutor(workers=2) as pool:
        pooled = run_tasks(
            tasks, probe_chain_task, PointCache(tmp_path / "a"), pool, progress=False
        )
    got = [pooled.records[t.key].result["value"] for t in tasks]
    assert got == pytest.approx(_expected_chain(4), rel=1e-12)


def test_a_chain_in_memory_gives_the_same_answers_serially_and_on_a_pool() -> None:
    """A region's records stay in memory (MemoryPointCache): the pool's workers send
    their records and warm starts back instead of storing them in a directory."""
    tasks = _chain(4)
    memory = MemoryPointCache()
    seen: list[str] = []
    with ProcessPoolTaskExecutor(workers=2) as pool:
        pooled = run_tasks(
            tasks,
            probe_chain_task,
            memory,
            pool,
            progress=False,
            on_record=lambda r: seen.append(r.key),
        )
    got = [pooled.records[t.key].result["value"] for t in tasks]
    assert got == pytest.approx(_expected_chain(4), rel=1e-12)
    assert sorted(seen) == sorted(t.key for t in tasks)  # each record reported once
    assert all(memory.get_warm(t.key) is not None for t in tasks)
    serial = run_tasks(
        tasks, probe_chain_task, MemoryPointCache(), SerialExecutor(), progress=False
    )
    assert [serial.records[t.key].result["value"] for t in tasks] == got
    again = run_tasks(tasks, probe_chain_task, memory, SerialExecutor(), progress=False)
    assert again.computed == 0 and again.reused == len(tasks)


@pytest.mark.slow
def test_chain_on_dask_matches_the_expected_values(tmp_path: Path) -> None:
    tasks = _chain(4)
    with DaskTaskExecutor(local_workers=2) as dask:
        remote = run_tasks(tasks, probe_chain_task, PointCache(tmp_path), dask, progress=False)
    got = [remote.records[t.key].result["value"] for t in tasks]
    assert got == pytest.approx(_expected_chain(4), rel=1e-12)


def test_a_failed_link_hands_on_the_warm_start_before_it(tmp_path: Path) -> None:
    first = Task({"x": 0.1})
    broken = Task({"x": 0.2, "fail": True, "warm_start_from": first.key})
    last = Task({"x": 0.3, "warm_start_from": broken.key})
    summary = run_tasks(
        [first, broken, last],
        probe_chain_task,
        PointCache(tmp_path),
        SerialExecutor(),
        progress=False,
    )
    assert summary.records[broken.key].status is PointStatus.FAILED
    v1 = summary.records[first.key].result["value"]
    f3 = math.sin(0.3) + 0.09 / 7.0
    assert summary.records[last.key].result["value"] == pytest.approx(f3 + 0.5 * v1)


_CHAIN_SCRIPT = textwrap.dedent(
    """
    import sys
    from gaitfsr.fsr.sweep.cache import PointCache
    from gaitfsr.fsr.sweep.executors import ProcessPoolTaskExecutor, probe_chain_task, run_tasks
    sys.path.insert(0, sys.argv[3])
    from test_executors import _chain
    if __name__ == "__main__":
        root, n = sys.argv[1], int(sys.argv[2])
        with ProcessPoolTaskExecutor(workers=2) as pool:
            run_tasks(_chain(n, 0.05), probe_chain_task, PointCache(root), pool, progress=False)
    """
)


def test_killed_chain_resumes_with_the_same_answers(tmp_path: Path) -> None:
    n = 20
    root = tmp_path / "cache"
    script = tmp_path / "chain.py"
    script.write_text(_CHAIN_SCRIPT, encoding="utf-8")
    here = str(Path(__file__).parent)
    proc = subprocess.Popen(
        [sys.executable, str(script), str(root), str(n), here], start_new_session=True
    )
    cache = PointCache(root)
    deadline = time.monotonic() + 60
    while len(list(cache.keys())) < 6 and time.monotonic() < deadline:
        time.sleep(0.02)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    time.sleep(0.2)
    done_before = set(cache.keys())
    assert 0 < len(done_before) < 2 * n, "the kill should land midway through the chains"

    tasks = _chain(n, 0.05)
    resumed = run_tasks(tasks, probe_chain_task, cache, SerialExecutor(), progress=False)
    assert set(resumed.computed_keys).isdisjoint(done_before)
    assert set(resumed.computed_keys) | done_before == {t.key for t in tasks}
    got = [resumed.records[t.key].result["value"] for t in tasks]
    assert got == pytest.approx(_expected_chain(n), rel=1e-12)  # as if never interrupted


def _square_or_die(x: int) -> int:
    """A worker's call: x squared, but x = 3 kills its worker process as a native crash
    would (no exception, no cleanup)."""
    if x == 3:
        os._exit(7)
    time.sleep(0.05)
    return x * x


@pytest.mark.parametrize("separate", [False, True])
def test_a_dead_worker_costs_only_the_call_that_killed_it(separate: bool) -> None:
    from gaitfsr.fsr.sweep.executors import WorkerPool

    crashed: list[int] = []

    def on_crash(call: tuple[object, ...], exc: BaseException) -> str:
        crashed.append(int(call[1]))  # type: ignore[call-overload]
        return f"died: {type(exc).__name__}"

    with WorkerPool(2, separate=separate) as pool:
        got = {call[1]: value for call, value in pool.run(
            [(_square_or_die, x) for x in range(6)], on_crash)}  # fmt: skip
        again = dict(pool.run([(_square_or_die, 4)], on_crash))  # the pool still works
    assert crashed == [3]
    assert got == {0: 0, 1: 1, 2: 4, 3: "died: BrokenProcessPool", 4: 16, 5: 25}
    assert list(again.values()) == [16]
