"""Where runs execute: in this process, on a local process pool, or on a Dask cluster.

Every backend takes jobs ``(key, kind, config, seed)`` and gives back an
:class:`~bench.experiments.records.Outcome` per job; a run that raises, or whose worker dies,
becomes a ``failed`` outcome (the sweep goes on). Results are identical across backends
because every run is a pure function of (kind, config, seed).
"""

from __future__ import annotations

import multiprocessing
import os
import socket
import threading
import time
import traceback
from collections.abc import Callable, Iterator
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from contextlib import contextmanager
from typing import Any, Protocol

from bench.experiments.lease import pid_alive
from bench.experiments.records import Outcome
from bench.experiments.runs import run
from instances.errors import InputError

Job = tuple[str, str, dict[str, Any], int]  # key, kind, config, seed


def execute_one(key: str, kind: str, config: dict[str, Any], seed: int) -> Outcome:
    """Run one job in a worker; never raises (a failure becomes a ``failed`` outcome)."""
    started = time.time()
    host = f"{socket.gethostname()}:{os.getpid()}"
    try:
        metrics = run(kind, config, seed)
        return Outcome(key, "done", metrics, None, host, started, time.time())
    except Exception as exc:  # recorded, not raised: the sweep goes on
        tb = traceback.format_exc(limit=8)
        error = f"{type(exc).__name__}: {exc}\n{tb}"
        return Outcome(key, "failed", {}, error, host, started, time.time())


class Backend(Protocol):
    """Where runs execute: ``slots`` runs may be submitted at once (the ones running plus a
    short queue, so workers never idle); ``completed`` waits for at least one (up to
    ``timeout`` s) and returns the finished ones."""

    slots: int

    def submit(self, job: Job) -> None: ...

    def completed(self, timeout: float | None) -> list[Outcome]: ...


@contextmanager
def open_backend(workers: int | None, scheduler: str | None, n_jobs: int) -> Iterator[Backend]:
    if scheduler:
        with _DaskBackend(scheduler) as dask:
            yield dask
        return
    n = min(workers or os.cpu_count() or 1, max(n_jobs, 1))
    if n <= 1:
        yield _InlineBackend()
        return
    pool = _PoolBackend(n)
    try:
        yield pool
    finally:
        pool.close()


class _InlineBackend:
    """``workers=1``: each run executes in this process as it is submitted."""

    slots = 1

    def __init__(self) -> None:
        self._done: list[Outcome] = []

    def submit(self, job: Job) -> None:
        self._done.append(execute_one(*job))

    def completed(self, timeout: float | None) -> list[Outcome]:
        out, self._done = self._done, []
        return out


_STARTED: Any = None  # in a pool worker: the queue that announces each run as it starts


def _init_worker(started: Any, sweep_pid: int | None = None) -> None:
    global _STARTED
    _STARTED = started
    if sweep_pid is not None:  # a worker of a killed sweep must not run on (for minutes)
        threading.Thread(
            target=_exit_with, args=(sweep_pid,), name="agvbench-watchdog", daemon=True
        ).start()


WATCHDOG_S = 1.0  # how often a pool worker checks that its sweep is still alive


def _exit_with(pid: int) -> None:
    """End this worker once process ``pid`` (its sweep: the forkserver, not the sweep, is its
    parent) is gone, whatever it is running."""
    while pid_alive(pid):
        time.sleep(WATCHDOG_S)
    os._exit(1)


def _pool_job(key: str, kind: str, config: dict[str, Any], seed: int) -> Outcome:
    if _STARTED is not None:
        _STARTED.put(key)  # before running: a run that kills its worker is known to have started
    return execute_one(key, kind, config, seed)


class _PoolBackend:
    """``n`` worker processes. When a worker dies (segfault, OOM kill, ``os._exit``) the pool
    breaks: the runs that had started are re-run one by one, each in its own one-process pool,
    so only the run that kills its worker is recorded failed; the runs that had not started go
    to a fresh pool."""

    def __init__(self, n: int):
        self.n = n
        self.slots = 2 * n
        self.ctx = multiprocessing.get_context("forkserver")
        self.ctx.set_forkserver_preload(["bench.experiments.runs", "bench.experiments.backends"])
        self.futures: dict[Future[Outcome], Job] = {}
        self._start()

    def _start(self) -> None:
        self.started = self.ctx.SimpleQueue()
        self.began: set[str] = set()
        self.pool = ProcessPoolExecutor(
            max_workers=self.n,
            mp_context=self.ctx,
            initializer=_init_worker,
            initargs=(self.started, os.getpid()),
        )

    def submit(self, job: Job) -> None:
        self.futures[self.pool.submit(_pool_job, *job)] = job

    def completed(self, timeout: float | None) -> list[Outcome]:
        finished, _ = wait(self.futures, timeout=timeout, return_when=FIRST_COMPLETED)
        self._drain()  # keep the pipe empty: a full one would block workers
        out: list[Outcome] = []
        broken = False
        for fut in finished:
            job = self.futures.pop(fut)
            try:
                out.append(fut.result())
            except BrokenProcessPool:
                broken = True
                self.futures[fut] = job  # handled with the rest of the broken pool below
            except Exception as exc:  # e.g. an unpicklable result
                out.append(_lost(job, exc))
        if broken:
            out.extend(self._recover())
        return out

    def _recover(self) -> list[Outcome]:
        wait(self.futures)  # every future of a broken pool fails at once
        jobs = list(self.futures.values())
        self.futures.clear()
        self.pool.shutdown(wait=True, cancel_futures=True)
        self._drain()
        suspects = [j for j in jobs if j[0] in self.began]
        out = [_isolated(j, self.ctx) for j in suspects]
        self._start()
        for j in jobs:
            if j[0] not in {s[0] for s in suspects}:
                self.submit(j)
        return out

    def _drain(self) -> None:
        while not self.started.empty():
            self.began.add(self.started.get())

    def close(self) -> None:
        self.pool.shutdown(wait=True, cancel_futures=True)


def _isolated(job: Job, ctx: Any) -> Outcome:
    """One run in its own one-process pool (a suspect of a broken pool)."""
    with ProcessPoolExecutor(max_workers=1, mp_context=ctx) as pool:
        try:
            return pool.submit(execute_one, *job).result()
        except BrokenProcessPool as exc:
            return _lost(job, exc, "the worker process died running this run")
        except Exception as exc:
            return _lost(job, exc)


def _lost(job: Job, exc: BaseException, why: str = "worker lost") -> Outcome:
    now = time.time()
    return Outcome(job[0], "failed", {}, f"{why}: {type(exc).__name__}: {exc}", "?", now, now)


class _DaskBackend:
    """A Dask ``distributed`` scheduler; ``slots`` is twice its worker threads (at least 4)."""

    def __init__(self, scheduler: str):
        try:
            from distributed import Client
        except ImportError:  # pragma: no cover
            raise InputError(
                "--scheduler needs dask: pip install -e '.[distributed]'", field="--scheduler"
            ) from None
        try:
            self.client = Client(scheduler, timeout=20)
        except (OSError, TimeoutError, ValueError) as exc:
            raise InputError(
                f"cannot reach the Dask scheduler {scheduler}: {exc}", field="--scheduler"
            ) from None
        threads = sum(self.client.nthreads().values())
        self.slots = max(4, 2 * threads)
        self.futures: dict[Any, Job] = {}

    def __enter__(self) -> _DaskBackend:
        return self

    def __exit__(self, *exc: object) -> None:
        try:
            self.client.cancel(list(self.futures))
        finally:
            self.client.close()

    def submit(self, job: Job) -> None:
        fut = self.client.submit(execute_one, *job, pure=False, key=f"agvbench-run-{job[0]}")
        self.futures[fut] = job

    def completed(self, timeout: float | None) -> list[Outcome]:
        from distributed import wait as dask_wait

        try:
            dask_wait(list(self.futures), timeout=timeout, return_when="FIRST_COMPLETED")
        except TimeoutError:
            return []
        done = [f for f in self.futures if f.done()]
        return [_result(f.result, self.futures.pop(f)) for f in done]


def _result(get: Callable[[], Outcome], job: Job) -> Outcome:
    """The future's outcome, or a ``failed`` one when the worker itself died."""
    started = time.time()
    try:
        return get()
    except (BrokenProcessPool, Exception) as exc:
        return Outcome(
            job[0],
            "failed",
            {},
            f"worker lost: {type(exc).__name__}: {exc}",
            "?",
            started,
            time.time(),
        )
