"""Where a sweep's independent tasks run: in-process, a local process pool, or Dask.

* :class:`SerialExecutor` runs tasks one after another in this process (``--workers 1``).
* :class:`ProcessPoolTaskExecutor` uses every local core by default (``--workers N``).
* :class:`DaskTaskExecutor` sends the same tasks to an existing Dask distributed cluster
  (``--scheduler tcp://HOST:PORT``) or to a ``LocalCluster`` it starts (``--dask-local N``).

:func:`run_tasks` is the one loop over them: it asks the cache (``fsr/sweep/cache.py``) which
tasks are still to do, submits those, stores every finished record as it arrives (workers
that share the cache's file system store it themselves the moment they finish, so a sweep
killed at any instant loses at most the points being computed), and shows a rich progress
bar with points done, failed and the time left.

A task function takes a task's JSON-able spec and returns an :class:`Outcome`; it must be
importable by name (a module-level function) so that worker processes can unpickle it.
An exception raised by the task function is recorded as a ``failed`` point with the
exception's type and message as the reason; it never stops the sweep. Ctrl-C does (a
``KeyboardInterrupt``, :mod:`gaitfsr.interrupts`): nothing is recorded for the points in
progress, local workers are terminated, Dask futures cancelled, and the interrupt goes on
to the caller.
"""

from __future__ import annotations

import concurrent.futures as cf
import importlib
import math
import multiprocessing
import os
import sys
import time
import traceback
from collections import defaultdict, deque
from collections.abc import Callable, Generator, Iterable, Mapping, Sequence
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from types import TracebackType
from typing import Any, Protocol, Self

import numpy as np

from gaitfsr.errors import InputError
from gaitfsr.fsr.points.status import PointStatus
from gaitfsr.fsr.sweep.cache import PointCache, PointRecord, Task, _utc_now
from gaitfsr.interrupts import ignore_sigint, sigint_ignored, terminate_workers


@dataclass(frozen=True, slots=True)
class Outcome:
    """A task function's answer: a status, JSON-able numbers, and the solver's message."""

    status: PointStatus
    result: Mapping[str, Any]
    message: str = ""
    #: Arrays a successor task may warm-start from (stored beside the record), or None.
    warm: Mapping[str, Any] | None = None


#: ``fn(spec)``, or ``fn(spec, warm)`` for a task that starts from its predecessor's
#: warm-start arrays (:attr:`Outcome.warm`); ``warm`` is only passed when there is one.
TaskFunction = Callable[..., Outcome]
#: What a worker sends back: the record, whether the worker stored it, and the warm-start
#: arrays when the worker could not store them itself (no shared file system).
TaskValue = tuple[PointRecord, bool, Mapping[str, Any] | None]
#: ``(fn, spec, key, attempts, cache_root, warm)``: the arguments of :func:`execute_task`.
Call = tuple[Any, ...]
#: Called with a finished call and its value; returns the calls that may start now.
FollowUp = Callable[[Call, TaskValue], Sequence[Call]]


def execute_task(
    fn: TaskFunction,
    spec: Mapping[str, Any],
    key: str,
    attempts: int,
    cache_root: str | None,
    warm: Mapping[str, Any] | None = None,
) -> TaskValue:
    """Run one task (in whichever process the executor chose) and build its record.

    Exceptions become ``failed`` records naming the exception; Ctrl-C (a
    ``KeyboardInterrupt``, not an ``Exception``) passes, and nothing is stored. When
    ``cache_root`` is given (the worker shares the cache's file system) the warm-start
    arrays and then the record are stored here and then, and the second element of the
    return value is True.
    """
    start = time.perf_counter()
    warm_out: Mapping[str, Any] | None = None
    try:
        outcome = fn(spec) if warm is None else fn(spec, warm)
        if not isinstance(outcome, Outcome):
            raise TypeError(f"task function returned {type(outcome).__name__}, not Outcome")
        status, result, message = outcome.status, dict(outcome.result), outcome.message
        warm_out = outcome.warm
    except Exception as exc:  # recorded with its reason, never fatal to the sweep
        status, result = PointStatus.FAILED, {}
        last = traceback.extract_tb(exc.__traceback__)[-1:] if exc.__traceback__ else []
        where = f" (at {last[0].filename}:{last[0].lineno})" if last else ""
        message = f"{type(exc).__name__}: {exc}{where}"
    record = PointRecord(
        key=key,
        spec=spec,
        status=status,
        result=result,
        message=message,
        elapsed_s=time.perf_counter() - start,
        attempts=attempts,
        finished_utc=_utc_now(),
    )
    if cache_root is not None:
        cache = PointCache(cache_root)
        if warm_out is not None:
            cache.put_warm(key, warm_out)
        cache.put(record)
        return record, True, None
    return record, False, warm_out


class TaskExecutor(Protocol):
    """Runs :func:`execute_task` calls and yields their results as they complete."""

    #: Whether workers see the cache directory (then they store records themselves).
    shares_filesystem: bool

    def run_unordered(
        self, calls: Sequence[Call], follow_up: FollowUp | None = None
    ) -> Generator[tuple[Call, TaskValue], None, None]:
        """Yield ``(call, execute_task(*call))`` in completion order.

        After each yield, ``follow_up(call, value)`` names calls that may start now (tasks
        that warm-start from the one just finished); they are run too.
        """
        ...

    def describe(self) -> str: ...

    def close(self) -> None: ...


class _ContextMixin:
    def close(self) -> None:  # pragma: no cover - overridden
        pass

    def __enter__(self) -> Self:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()


class SerialExecutor(_ContextMixin):
    """Every task in this process, in order (``--workers 1``; also handy in a debugger)."""

    shares_filesystem = True

    def run_unordered(
        self, calls: Sequence[Call], follow_up: FollowUp | None = None
    ) -> Generator[tuple[Call, TaskValue], None, None]:
        queue = deque(calls)
        while queue:
            call = queue.popleft()
            value = execute_task(*call)
            yield call, value
            if follow_up is not None:
                queue.extendleft(reversed(follow_up(call, value)))

    def describe(self) -> str:
        return "serial (this process)"


def default_workers() -> int:
    """All local cores (``os.process_cpu_count`` when known, else ``os.cpu_count``)."""
    counter = getattr(os, "process_cpu_count", None) or os.cpu_count
    return max(1, int(counter() or 1))


def process_context() -> Any:
    """How worker processes start: ``forkserver`` where available (a fork of a process
    that has loaded CasADi and started threads is not safe), else the platform's default."""
    method = "forkserver" if "forkserver" in multiprocessing.get_all_start_methods() else None
    return multiprocessing.get_context(method)


class ProcessPoolTaskExecutor(_ContextMixin):
    """A local pool of worker processes (``forkserver`` start: safe with CasADi and threads).

    If a worker dies (a crash inside a native solver), the pool is rebuilt and the tasks
    that had not finished are submitted again, at most ``max_pool_restarts`` times; after
    that the remaining tasks are recorded as failed with that reason. The workers ignore
    Ctrl-C; on an interrupt in this process they are terminated (:mod:`gaitfsr.interrupts`).
    """

    shares_filesystem = True

    def __init__(self, workers: int | None = None, max_pool_restarts: int = 2) -> None:
        n = default_workers() if workers is None else int(workers)
        if n < 1:
            raise InputError(f"--workers must be >= 1, got {workers!r}")
        self.workers = n
        self.max_pool_restarts = max_pool_restarts
        self._context = process_context()
        self._pool: cf.ProcessPoolExecutor | None = None

    def _new_pool(self) -> cf.ProcessPoolExecutor:
        return cf.ProcessPoolExecutor(
            max_workers=self.workers, mp_context=self._context, initializer=ignore_sigint
        )

    def run_unordered(
        self, calls: Sequence[Call], follow_up: FollowUp | None = None
    ) -> Generator[tuple[Call, TaskValue], None, None]:
        queue: deque[Call] = deque(calls)
        running: dict[cf.Future[TaskValue], Call] = {}
        restarts = 0
        while queue or running:
            try:
                if self._pool is None:
                    self._pool = self._new_pool()
                # one call per worker in flight, follow-ups first (depth-first): the
                # worker that finished a point is the free one, so it usually gets the
                # next point of the same chain, whose built problem it has cached
                while queue and len(running) < self.workers:
                    # a call leaves the queue only once it is submitted
                    running[self._pool.submit(execute_task, *queue[0])] = queue[0]
                    queue.popleft()
                done, _ = cf.wait(running, return_when=cf.FIRST_COMPLETED)
                for future in done:
                    value = future.result()
                    call = running.pop(future)
                    yield call, value
                    if follow_up is not None:
                        queue.extendleft(reversed(follow_up(call, value)))
            except BrokenProcessPool:
                # every unfinished call goes back to the queue, for a fresh pool
                queue.extendleft(reversed(list(running.values())))
                running.clear()
                if self._pool is not None:
                    self._pool.shutdown(wait=False, cancel_futures=True)
                self._pool = None
                restarts += 1
                if restarts > self.max_pool_restarts:
                    while queue:
                        call = queue.popleft()
                        died = _died_record(call)
                        yield call, died
                        if follow_up is not None:
                            queue.extend(follow_up(call, died))
                    return
            except KeyboardInterrupt:
                # Ctrl-C, here or thrown in by run_tasks: stop the workers mid-point (they
                # store nothing unfinished), rather than wait for points nobody collects
                if self._pool is not None:
                    terminate_workers(self._pool)
                self._pool = None
                raise
            except BaseException:
                if self._pool is not None:
                    self._pool.shutdown(wait=False, cancel_futures=True)
                self._pool = None
                raise

    def describe(self) -> str:
        return f"local process pool, {self.workers} worker(s)"

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None


def _died_record(call: Call) -> TaskValue:
    _fn, spec, key, attempts = call[:4]
    record = PointRecord(
        key=key,
        spec=spec,
        status=PointStatus.FAILED,
        result={},
        message="worker process died while solving (native crash or out of memory)",
        elapsed_s=0.0,
        attempts=attempts,
        finished_utc=_utc_now(),
    )
    return record, False, None


class DaskTaskExecutor(_ContextMixin):
    """Tasks on a Dask distributed cluster: an existing one, or a ``LocalCluster`` started here.

    Give exactly one of ``scheduler`` (``tcp://HOST:PORT``) and ``local_workers``. Workers of
    a remote cluster are not assumed to see the cache directory, so their records travel
    back and are stored here; a ``LocalCluster``'s workers store their own records.
    """

    def __init__(self, scheduler: str | None = None, local_workers: int | None = None) -> None:
        if (scheduler is None) == (local_workers is None):
            raise InputError("give exactly one of --scheduler ADDR and --dask-local N")
        try:
            dist: Any = importlib.import_module("distributed")
        except ImportError as exc:  # pragma: no cover - installed with the 'cluster' extra
            raise InputError(
                "Dask execution needs the 'cluster' extra: pip install 'gaitfsr[cluster]'"
            ) from exc
        self._cluster: Any = None
        if scheduler is not None:
            if not scheduler.startswith(("tcp://", "tls://", "inproc://", "ws://", "wss://")):
                raise InputError(
                    f"--scheduler {scheduler!r} must be an address like tcp://HOST:PORT"
                )
            try:
                self._client: Any = dist.Client(scheduler, timeout="20s")
            except OSError as exc:
                raise InputError(
                    f"cannot reach the Dask scheduler at {scheduler}: {exc}; "
                    "check the address and that the scheduler is running"
                ) from exc
            self.shares_filesystem = False
            self._label = f"Dask cluster at {scheduler}"
        else:
            n = int(local_workers or 0)
            if n < 1:
                raise InputError(f"--dask-local must be >= 1, got {local_workers!r}")
            with sigint_ignored():  # its workers inherit it: Ctrl-C is this process's
                self._cluster = dist.LocalCluster(
                    n_workers=n,
                    threads_per_worker=1,
                    processes=True,
                    dashboard_address=None,
                    silence_logs=40,
                )
            self._client = dist.Client(self._cluster)
            self.shares_filesystem = True
            self._label = f"Dask LocalCluster, {n} worker(s)"

    def run_unordered(
        self, calls: Sequence[Call], follow_up: FollowUp | None = None
    ) -> Generator[tuple[Call, TaskValue], None, None]:
        as_completed: Any = importlib.import_module("distributed").as_completed
        call_of: dict[str, Call] = {}
        live: dict[str, Any] = {}

        def submit(call: Call) -> Any:
            future = self._client.submit(
                execute_task, *call, pure=False, key=f"gaitfsr-{call[2]}-{call[3]}"
            )
            call_of[future.key] = call
            live[future.key] = future
            return future

        futures = as_completed([submit(call) for call in calls])
        try:
            for future in futures:
                call = call_of.pop(future.key)
                live.pop(future.key, None)
                value = future.result()
                yield call, value
                if follow_up is not None:
                    for nxt in follow_up(call, value):
                        futures.add(submit(nxt))
        except BaseException:
            self._client.cancel(list(live.values()))
            raise

    def describe(self) -> str:
        return self._label

    def close(self) -> None:
        self._client.close()
        if self._cluster is not None:
            self._cluster.close()


def make_executor(
    workers: int | None = None, scheduler: str | None = None, dask_local: int | None = None
) -> SerialExecutor | ProcessPoolTaskExecutor | DaskTaskExecutor:
    """The executor the CLI flags ask for (process pool on all cores when none is given)."""
    if scheduler is not None and dask_local is not None:
        raise InputError("give at most one of --scheduler and --dask-local")
    if scheduler is not None or dask_local is not None:
        if workers is not None:
            raise InputError("--workers applies to the local process pool; with Dask omit it")
        return DaskTaskExecutor(scheduler=scheduler, local_workers=dask_local)
    if workers == 1:
        return SerialExecutor()
    return ProcessPoolTaskExecutor(workers)


@dataclass(frozen=True, slots=True)
class RunSummary:
    """What :func:`run_tasks` did: every task's record, and how many were reused or run."""

    records: Mapping[str, PointRecord]
    reused: int
    computed: int
    failed: int
    wall_time_s: float
    executor: str
    computed_keys: tuple[str, ...] = field(default=())


def run_tasks(
    tasks: Iterable[Task],
    fn: TaskFunction,
    cache: PointCache,
    executor: TaskExecutor,
    retry_failed: bool = False,
    progress: bool = True,
    description: str = "FSR points",
) -> RunSummary:
    """Run every task not yet in ``cache`` (and failed ones if ``retry_failed``) on ``executor``.

    Returns the records of all tasks, cached or new. Finished records are stored the moment
    they arrive, so interrupting this call (Ctrl-C, a kill, a lost node) loses nothing that
    had finished; calling it again with the same tasks runs only what is missing.
    """
    start = time.perf_counter()
    unique: dict[str, Task] = {}
    for task in tasks:
        unique.setdefault(task.key, task)
    todo = cache.pending(unique.values(), retry_failed=retry_failed)
    todo_keys = {t.key for t in todo}
    records: dict[str, PointRecord] = {}
    for key in unique:
        if key not in todo_keys:
            cached = cache.get(key)
            if cached is not None:
                records[key] = cached
    root = str(cache.root.resolve()) if executor.shares_filesystem else None
    after_of = {key: task.after for key, task in unique.items()}

    def warm_for(key: str | None) -> Mapping[str, Any] | None:
        # the predecessor's solution; where it has none, the one it started from, and so on
        seen: set[str] = set()
        while key is not None and key not in seen:
            seen.add(key)
            record = records.get(key) or cache.get(key)
            if record is not None and record.status is PointStatus.SOLVED:
                arrays = cache.get_warm(key)
                if arrays is not None:
                    return arrays
            key = after_of.get(key)
        return None

    def call_for(task: Task) -> Call:
        attempts = cache.attempts_of(task.key) + 1
        return (fn, dict(task.spec), task.key, attempts, root, warm_for(task.after))

    # a task whose predecessor is still to run waits for it; the others start now
    waiting: dict[str, list[Task]] = defaultdict(list)
    ready: list[Task] = []
    for task in todo:
        if task.after is not None and task.after in todo_keys:
            waiting[task.after].append(task)
        else:
            ready.append(task)

    def follow_up(call: Call, _value: TaskValue) -> list[Call]:
        return [call_for(task) for task in waiting.pop(str(call[2]), [])]

    computed: list[str] = []
    with _progress_bar(progress, description, len(unique), len(records)) as bar:
        stream = executor.run_unordered([call_for(t) for t in ready], follow_up)
        try:
            for _call, (record, stored, warm) in stream:
                if not stored:
                    if warm is not None:
                        cache.put_warm(record.key, warm)
                    cache.put(record)
                records[record.key] = record
                computed.append(record.key)
                bar.advance(record.status is PointStatus.FAILED)
        except KeyboardInterrupt as exc:
            # Ctrl-C here, between two yields of the stream: hand it to the executor, so
            # that it stops its workers as when Ctrl-C comes while it waits (a finished
            # stream just raises it again)
            stream.throw(exc)
            raise
    return RunSummary(
        records=records,
        reused=len(unique) - len(todo),
        computed=len(computed),
        failed=sum(1 for r in records.values() if r.status is PointStatus.FAILED),
        wall_time_s=time.perf_counter() - start,
        executor=executor.describe(),
        computed_keys=tuple(computed),
    )


class _Bar:
    """A rich progress bar with done / failed counts and the time left (or nothing)."""

    def __init__(self, enabled: bool, description: str, total: int, done: int) -> None:
        self._progress: Any = None
        self._task: Any = None
        self._failed = 0
        if not enabled or total == 0:
            return
        from rich.console import Console
        from rich.progress import (
            BarColumn,
            MofNCompleteColumn,
            Progress,
            TextColumn,
            TimeElapsedColumn,
            TimeRemainingColumn,
        )

        self._progress = Progress(
            TextColumn("[bold]{task.description}"),
            BarColumn(),
            MofNCompleteColumn(),
            TextColumn("done, [red]{task.fields[failed]} failed"),
            TimeElapsedColumn(),
            TextColumn("left"),
            TimeRemainingColumn(),
            console=Console(file=sys.stderr),
            transient=False,
        )
        self._task = self._progress.add_task(description, total=total, completed=done, failed=0)

    def advance(self, failed: bool) -> None:
        if self._progress is None:
            return
        self._failed += int(failed)
        self._progress.update(self._task, advance=1, failed=self._failed)

    def __enter__(self) -> _Bar:
        if self._progress is not None:
            self._progress.start()
        return self

    def __exit__(self, *exc: object) -> None:
        if self._progress is not None:
            self._progress.stop()


def _progress_bar(enabled: bool, description: str, total: int, done: int) -> _Bar:
    return _Bar(enabled, description, total, done)


def probe_task(spec: Mapping[str, Any]) -> Outcome:
    """A cheap, deterministic stand-in task for exercising the machinery (tests, benchmarks).

    ``spec``: ``x`` (float, required), optional ``sleep_s`` (float), ``fail`` (bool: raise),
    ``infeasible`` (bool). Result: ``value = sin(x) + x**2 / 7``.
    """
    x = float(spec["x"])
    sleep_s = float(spec.get("sleep_s", 0.0))
    if sleep_s > 0:
        time.sleep(sleep_s)
    if spec.get("fail"):
        raise RuntimeError(f"probe task asked to fail at x={x}")
    if spec.get("infeasible"):
        return Outcome(PointStatus.INFEASIBLE, {}, "probe: infeasible on request")
    return Outcome(PointStatus.SOLVED, {"value": math.sin(x) + x * x / 7.0}, "probe: ok")


def probe_chain_task(spec: Mapping[str, Any], warm: Mapping[str, Any] | None = None) -> Outcome:
    """:func:`probe_task` that also adds half of its predecessor's value (tests of chains).

    Its answer depends on the warm start it was given, as a real warm-started solve's may.
    """
    base = probe_task(spec)
    if base.status is not PointStatus.SOLVED:
        return base
    value = float(base.result["value"])
    if warm is not None:
        value += 0.5 * float(np.asarray(warm["value"]).ravel()[0])
    return Outcome(PointStatus.SOLVED, {"value": value}, "probe: ok", {"value": np.array([value])})
