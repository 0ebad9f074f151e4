"""Execute planned runs on a local process pool or a Dask cluster, recording each in the store.

The parent process is the only writer: workers compute and send back an
:class:`Outcome`; the parent commits it at once. Runs already ``done`` in the
store are skipped, so a sweep interrupted at any point (even ``kill -9``) resumes where it
stopped; a failed run is retried on the next invocation. A run that raises is caught in the
worker and recorded ``failed`` with its traceback; the sweep goes on.

Each run is claimed in the store (a lease, see :class:`Lease`) just before it is
submitted, and only a bounded window of runs is in flight, so several sweeps on one store (or
a local pool beside a Dask cluster) share the work, each key runs once, and memory does not
grow with the number of runs.

Backends give identical results because every run is a pure function of (kind, config, seed):

- ``workers=1`` runs in this process (no pool);
- ``workers>1`` uses a ``concurrent.futures.ProcessPoolExecutor`` (``forkserver`` start, so
  no thread of the parent is forked);
- ``scheduler="tcp://HOST:PORT"`` submits to a Dask ``distributed`` scheduler (the workers
  need this package installed: ``pip install -e '.[distributed]'``).
"""

from __future__ import annotations

import multiprocessing
import os
import socket
import sys
import time
import traceback
from collections import deque
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any, Protocol

from rich.console import Console
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    ProgressColumn,
    Task,
    TextColumn,
    TimeElapsedColumn,
    TimeRemainingColumn,
)
from rich.text import Text

from bench.experiments.store import DEFAULT_LEASE_S, Lease, Outcome, Store, code_version
from bench.experiments.sweeps import RunSpec, Sweep, expand

Job = tuple[str, str, dict[str, Any], int]  # key, kind, config, seed
_POLL_S = 0.5  # how often a sweep waiting on another's claims looks again


def execute_one(key: str, kind: str, config: dict[str, Any], seed: int) -> Outcome:
    """Run one job in a worker; never raises (a failure becomes a ``failed`` outcome)."""
    from bench.experiments.runs import run

    started = time.time()
    host = f"{socket.gethostname()}:{os.getpid()}"
    try:
        metrics = run(kind, config, seed)
        return Outcome(key, "done", metrics, None, host, started, time.time())
    except Exception as exc:  # recorded, not raised: the sweep goes on
        tb = traceback.format_exc(limit=8)
        error = f"{type(exc).__name__}: {exc}\n{tb}"
        return Outcome(key, "failed", {}, error, host, started, time.time())


@dataclass(frozen=True)
class Summary:
    """``planned`` distinct runs; ``done`` of them finished in the store; ``new`` finished in
    this invocation; ``failed`` of them whose latest attempt failed."""

    planned: int
    done: int
    new: int
    failed: int
    elapsed_s: float

    def to_json(self) -> dict[str, int]:
        return {"planned": self.planned, "done": self.done, "new": self.new, "failed": self.failed}


class RateColumn(ProgressColumn):
    """Runs per second since the start."""

    def render(self, task: Task) -> Text:
        elapsed = task.elapsed or 0.0
        fresh = task.completed - task.fields.get("skipped", 0)  # runs done in this call
        rate = fresh / elapsed if elapsed > 0 else 0.0
        return Text(
            f"{rate:.2f} runs/s" if rate >= 0.1 else f"{60 * rate:.1f} runs/min",
            style="progress.data.speed",
        )


def make_progress(enabled: bool) -> Progress:
    return Progress(
        TextColumn("[bold]{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        RateColumn(),
        TextColumn("elapsed"),
        TimeElapsedColumn(),
        TextColumn("ETA"),
        TimeRemainingColumn(),
        TextColumn("{task.fields[failed]} failed"),
        console=Console(stderr=True),
        disable=not enabled,
        transient=False,
    )


def unique(specs: Iterable[RunSpec]) -> list[RunSpec]:
    """Drop repeated keys (first kept), preserving order."""
    seen: set[str] = set()
    out = []
    for s in specs:
        if s.key not in seen:
            seen.add(s.key)
            out.append(s)
    return out


def run_sweep(
    sweep: Sweep,
    store: Store,
    workers: int | None = None,
    scheduler: str | None = None,
    progress: bool = True,
    lease_s: float = DEFAULT_LEASE_S,
) -> Summary:
    """Plan ``sweep``, register it in the store, run what is not done yet."""
    planned = expand(sweep)
    stale = store.register(sweep.name, sweep.variant, [(s.key, s.point) for s in planned])
    if stale:
        from bench.experiments.store import SEMANTICS_VERSION

        print(
            f"note: {sweep.name}/{sweep.variant}: {stale} stored runs were made by an earlier "
            f"definition of the sweep or an earlier code semantics (now version "
            f"{SEMANTICS_VERSION}); they stay in the store but are not reused: rerunning",
            file=sys.stderr,
        )
    return run_specs(planned, store, workers, scheduler, progress, sweep.name, lease_s)


def run_specs(
    specs: list[RunSpec],
    store: Store,
    workers: int | None = None,
    scheduler: str | None = None,
    progress: bool = True,
    label: str = "runs",
    lease_s: float = DEFAULT_LEASE_S,
) -> Summary:
    """Run the specs not yet done, claiming each in the store just before it is submitted, so
    concurrent sweeps on one store share the work and run each key once."""
    t0 = time.time()
    specs = unique(specs)
    keys = [s.key for s in specs]
    done_before = store.done_keys(keys)
    todo = deque(s for s in specs if s.key not in done_before)
    version = code_version()
    counts = {"new": 0, "failed": 0}
    with (
        make_progress(progress) as bar,
        Lease(store.path, lease_s) as lease,
        _open_backend(workers, scheduler, len(todo)) as backend,
    ):
        task = bar.add_task(
            label, total=len(specs), completed=len(done_before), failed=0, skipped=len(done_before)
        )
        in_flight: dict[str, RunSpec] = {}
        held: list[RunSpec] = []  # claimed by another live sweep: looked at again later
        while todo or held or in_flight:
            if not todo and held and len(in_flight) < backend.slots:
                todo.extend(held)
                held.clear()
            settled = _submit_claimed(todo, held, in_flight, store, lease, backend, t0)
            if settled:
                bar.update(task, advance=settled, skipped=settled)
            if not in_flight:
                if held:
                    time.sleep(_POLL_S)
                continue
            for out in backend.completed(timeout=_POLL_S if held else None):
                spec = in_flight.pop(out.key)
                store.record(spec.kind, spec.config, spec.seed, out, version)
                counts["new" if out.status == "done" else "failed"] += 1
                bar.update(task, advance=1, failed=counts["failed"])
    done = len(store.done_keys(keys))
    failed = len(store.failed_keys(keys))
    return Summary(len(specs), done, counts["new"], failed, time.time() - t0)


def _submit_claimed(
    todo: deque[RunSpec],
    held: list[RunSpec],
    in_flight: dict[str, RunSpec],
    store: Store,
    lease: Lease,
    backend: Backend,
    since: float,
) -> int:
    """Claim and submit specs from ``todo`` until the backend's slots are full; specs another
    sweep holds go to ``held``. Returns how many were settled (finished elsewhere)."""
    settled = 0
    while todo and len(in_flight) < backend.slots:
        batch = [todo.popleft() for _ in range(min(backend.slots - len(in_flight), len(todo)))]
        claims = store.claim([s.key for s in batch], lease.owner, lease.lease_s, since)
        mine, others = set(claims.mine), set(claims.held)
        for s in batch:
            if s.key in mine:
                in_flight[s.key] = s
                backend.submit((s.key, s.kind, s.config, s.seed))
            elif s.key in others:
                held.append(s)
        settled += len(claims.settled)
    return settled


class Backend(Protocol):
    """Where runs execute: ``slots`` runs may be submitted at once (the ones running plus a
    short queue, so workers never idle); ``completed`` waits for at least one (up to
    ``timeout`` s) and returns the finished ones."""

    slots: int

    def submit(self, job: Job) -> None: ...

    def completed(self, timeout: float | None) -> list[Outcome]: ...


@contextmanager
def _open_backend(workers: int | None, scheduler: str | None, n_jobs: int) -> Iterator[Backend]:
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


def _init_worker(started: Any) -> None:
    global _STARTED
    _STARTED = started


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
        self.ctx.set_forkserver_preload(["bench.experiments.runs", "bench.experiments.runner"])
        self.futures: dict[Future[Outcome], Job] = {}
        self._start()

    def _start(self) -> None:
        self.started = self.ctx.SimpleQueue()
        self.began: set[str] = set()
        self.pool = ProcessPoolExecutor(
            max_workers=self.n,
            mp_context=self.ctx,
            initializer=_init_worker,
            initargs=(self.started,),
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
        from instances.errors import InputError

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
