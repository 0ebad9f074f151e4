"""Execute planned runs on a local process pool or a Dask cluster, recording each in the store.

The parent process is the only writer: workers compute and send back an
:class:`~bench.store.Outcome`; the parent commits it at once. Runs already ``done`` in the
store are skipped, so a sweep interrupted at any point (even ``kill -9``) resumes where it
stopped; a failed run is retried on the next invocation. A run that raises is caught in the
worker and recorded ``failed`` with its traceback; the sweep goes on.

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
import time
import traceback
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from typing import Any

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

from bench.store import Outcome, Store, code_version
from bench.sweeps import RunSpec, Sweep, expand

Job = tuple[str, str, dict[str, Any], int]  # key, kind, config, seed


def execute_one(key: str, kind: str, config: dict[str, Any], seed: int) -> Outcome:
    """Run one job in a worker; never raises (a failure becomes a ``failed`` outcome)."""
    from bench.runs import run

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
) -> Summary:
    """Plan ``sweep``, register it in the store, run what is not done yet."""
    planned = expand(sweep)
    store.register(sweep.name, sweep.variant, [(s.key, s.point) for s in planned])
    return run_specs(planned, store, workers, scheduler, progress, label=sweep.name)


def run_specs(
    specs: list[RunSpec],
    store: Store,
    workers: int | None = None,
    scheduler: str | None = None,
    progress: bool = True,
    label: str = "runs",
) -> Summary:
    t0 = time.time()
    specs = unique(specs)
    keys = [s.key for s in specs]
    done_before = store.done_keys(keys)
    todo = [s for s in specs if s.key not in done_before]
    by_key = {s.key: s for s in todo}
    version = code_version()
    new = 0
    with make_progress(progress) as bar:
        task = bar.add_task(
            label, total=len(specs), completed=len(done_before), failed=0, skipped=len(done_before)
        )
        failed_now = 0
        jobs = [(s.key, s.kind, s.config, s.seed) for s in todo]
        for out in _backend(jobs, workers, scheduler):
            spec = by_key[out.key]
            store.record(spec.kind, spec.config, spec.seed, out, version)
            new += out.status == "done"
            failed_now += out.status == "failed"
            bar.update(task, advance=1, failed=failed_now)
    done = len(store.done_keys(keys))
    failed = len(store.failed_keys(keys))
    return Summary(len(specs), done, new, failed, time.time() - t0)


def _backend(jobs: list[Job], workers: int | None, scheduler: str | None) -> Iterator[Outcome]:
    if not jobs:
        return iter(())
    if scheduler:
        return _dask(jobs, scheduler)
    n = workers or os.cpu_count() or 1
    if n <= 1 or len(jobs) == 1:
        return (execute_one(*j) for j in jobs)
    return _pool(jobs, min(n, len(jobs)))


_STARTED: Any = None  # in a pool worker: the queue that announces each run as it starts


def _init_worker(started: Any) -> None:
    global _STARTED
    _STARTED = started


def _pool_job(key: str, kind: str, config: dict[str, Any], seed: int) -> Outcome:
    if _STARTED is not None:
        _STARTED.put(key)  # before running: a run that kills its worker is known to have started
    return execute_one(key, kind, config, seed)


def _pool(jobs: list[Job], n: int) -> Iterator[Outcome]:
    """Run ``jobs`` on ``n`` processes. When a worker dies (segfault, OOM kill, ``os._exit``)
    the pool breaks: the runs that had started are re-run one by one, each in its own
    one-process pool, so only the run that kills its worker is recorded failed; the runs that
    had not started go to a fresh pool."""
    ctx = multiprocessing.get_context("forkserver")
    ctx.set_forkserver_preload(["bench.runs", "bench.runner"])
    queue = list(jobs)
    while queue:
        started = ctx.SimpleQueue()
        pool = ProcessPoolExecutor(
            max_workers=min(n, len(queue)),
            mp_context=ctx,
            initializer=_init_worker,
            initargs=(started,),
        )
        futures = {pool.submit(_pool_job, *j): j for j in queue}
        began: set[str] = set()
        broken: list[Job] = []
        try:
            for fut in as_completed(futures):
                _drain(started, began)  # keep the pipe empty: a full one would block workers
                try:
                    yield fut.result()
                except BrokenProcessPool:
                    broken.append(futures[fut])
                except Exception as exc:  # e.g. an unpicklable result
                    yield _lost(futures[fut], exc)
        finally:
            pool.shutdown(wait=True, cancel_futures=True)
        _drain(started, began)
        for job in (j for j in broken if j[0] in began):
            yield _isolated(job, ctx)
        queue = [j for j in broken if j[0] not in began]


def _drain(started: Any, began: set[str]) -> None:
    while not started.empty():
        began.add(started.get())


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


def _dask(jobs: list[Job], scheduler: str) -> Iterator[Outcome]:
    try:
        from distributed import Client
        from distributed import as_completed as dask_completed
    except ImportError:  # pragma: no cover
        from instances.errors import InputError

        raise InputError(
            "--scheduler needs dask: pip install -e '.[distributed]'", field="--scheduler"
        ) from None
    try:
        client = Client(scheduler, timeout=20)
    except (OSError, TimeoutError, ValueError) as exc:
        from instances.errors import InputError

        raise InputError(
            f"cannot reach the Dask scheduler {scheduler}: {exc}", field="--scheduler"
        ) from None
    with client:
        futures = {
            client.submit(execute_one, *j, pure=False, key=f"agvbench-run-{j[0]}"): j for j in jobs
        }
        try:
            for fut in dask_completed(list(futures)):
                yield _result(fut.result, futures[fut])
        finally:
            client.cancel(list(futures))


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
