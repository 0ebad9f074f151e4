"""Execute planned runs on a local process pool or a Dask cluster, recording each in the store.

The parent process is the only writer: workers compute and send back an
:class:`~bench.experiments.records.Outcome`; the parent commits it at once. Runs already
``done`` in the store are skipped, so a sweep interrupted at any point (even ``kill -9``)
resumes where it stopped; a failed run is retried on the next invocation. A run that raises
is caught in the worker and recorded ``failed`` with its traceback; the sweep goes on.

Each run is claimed in the store (a lease, see :mod:`bench.experiments.lease`) just before it is
submitted, and only a bounded window of runs is in flight, so several sweeps on one store (or
a local pool beside a Dask cluster) share the work, each key runs once, and memory does not
grow with the number of runs.

Backends (:mod:`bench.experiments.backends`) give identical results because every run is a
pure function of (kind, config, seed):

- ``workers=1`` runs in this process (no pool);
- ``workers>1`` uses a ``concurrent.futures.ProcessPoolExecutor`` (``forkserver`` start, so
  no thread of the parent is forked);
- ``scheduler="tcp://HOST:PORT"`` submits to a Dask ``distributed`` scheduler (the workers
  need this package installed: ``pip install -e '.[distributed]'``).
"""

from __future__ import annotations

import sys
import time
from collections import deque
from collections.abc import Iterable
from dataclasses import dataclass, replace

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

from bench.experiments.backends import Backend, execute_one, open_backend
from bench.experiments.keys import SEMANTICS_VERSION, code_version
from bench.experiments.lease import Lease
from bench.experiments.plan import RunSpec, Sweep, expand, sweep_to_json
from bench.experiments.progress import LineProgress, every_s, is_terminal
from bench.experiments.store import DEFAULT_LEASE_S, Store
from bench.versions import versions

__all__ = ["Summary", "execute_one", "run_specs", "run_sweep", "unique"]

_POLL_S = 0.5  # how often a sweep waiting on another's claims looks again


@dataclass(frozen=True)
class Summary:
    """``planned`` distinct runs; ``done`` of them finished in the store; ``new`` finished in
    this invocation; ``failed`` of them whose latest attempt failed."""

    planned: int
    done: int
    new: int
    failed: int
    elapsed_s: float
    first_error: str = ""  # the first line of one failed run's error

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


def make_progress(enabled: bool) -> Progress | LineProgress:
    """rich's bar on a terminal; a line every few seconds on a log file or pipe."""
    if enabled and not is_terminal(sys.stderr):
        return LineProgress(every_s(), unit="runs")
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
    members = [(s.key, s.point) for s in planned]
    stale = store.register(sweep.name, sweep.variant, members, sweep_to_json(sweep))
    if stale:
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
    stamp = {"versions": versions()}  # recorded with every run's metrics
    counts = {"new": 0, "failed": 0}
    with (
        make_progress(progress) as bar,
        Lease(store.path, lease_s) as lease,
        open_backend(workers, scheduler, len(todo)) as backend,
    ):
        task = bar.add_task(
            label, total=len(specs), completed=len(done_before), failed=0, skipped=len(done_before)
        )
        in_flight: dict[str, RunSpec] = {}
        waited = 0.0  # when the last "waiting for" line was printed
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
                    waited = _say_waiting(store, held, waited)
                    time.sleep(_POLL_S)
                continue
            for out in backend.completed(timeout=_POLL_S if held else None):
                spec = in_flight.pop(out.key)
                if out.status == "done" and isinstance(out.metrics, dict):
                    out = replace(out, metrics={**out.metrics, **stamp})
                store.record(spec.kind, spec.config, spec.seed, out, version)
                counts["new" if out.status == "done" else "failed"] += 1
                bar.update(task, advance=1, failed=counts["failed"])
    done = len(store.done_keys(keys))
    failed_keys = store.failed_keys(keys)
    first = store.first_error(failed_keys) if failed_keys else ""
    return Summary(len(specs), done, counts["new"], len(failed_keys), time.time() - t0, first)


WAIT_NOTE_S = 10.0  # seconds between the lines of a sweep waiting on other sweeps' claims


def _say_waiting(store: Store, held: list[RunSpec], last: float) -> float:
    """Every ``WAIT_NOTE_S`` s of waiting: one stderr line naming the runs waited for, who
    holds them and until when (a sweep never waits silently); returns when it printed."""
    now = time.time()
    if now - last < WAIT_NOTE_S:
        return last
    owners = store.holders(s.key for s in held)
    who = "; ".join(
        f"{n} by {o} until {time.strftime('%H:%M:%S', time.localtime(exp))}"
        for o, (n, exp) in sorted(owners.items())
    )
    print(
        f"waiting for {len(held)} runs claimed by other sweeps ({who or 'claims being released'})"
        "; a claim of a dead process of this host is taken over at once",
        file=sys.stderr,
        flush=True,
    )
    return now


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
