"""Concurrent ``agvbench sweep`` processes on one store: each run is claimed once, and the
runs of a sweep killed with ``kill -9`` are taken over when its lease expires."""

from __future__ import annotations

import json
import os
import signal
import sqlite3
import subprocess
import sys
import time
from collections import Counter
from collections.abc import Callable
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
N_RUNS = 240  # load --quick: 24 groups x 10 seeds, 30 ms each


def _sweep(db: Path, log: Path, workers: int, slow: float = 0.0) -> subprocess.Popen[str]:
    """``slow`` seconds are added to each of its runs (not to their keys)."""
    env = {**os.environ, "PYTHONPATH": str(ROOT), "AGVBENCH_PROBE_LOG": str(log)}
    env["AGVBENCH_PROBE_SLEEP"] = str(slow)
    args = ["sweep", "load", "--quick", "--workers", str(workers), "--db", str(db)]
    return subprocess.Popen(
        [sys.executable, "-m", "bench.cli", *args, "--no-report", "--lease", "2", "--json"],
        env=env,
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,  # its own process group: kill -9 takes its pool workers too
    )


def _finish(proc: subprocess.Popen[str]) -> dict[str, int]:
    try:
        out, err = proc.communicate(timeout=900)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.communicate()
        pytest.fail("a sweep did not finish")
    assert proc.returncode == 0, err
    summary: dict[str, int] = json.loads(out.strip().splitlines()[-1])
    return summary


def _log(log: Path) -> list[tuple[str, int]]:
    rows = [line.split() for line in log.read_text().splitlines()]
    return [(run, int(pid)) for run, pid in rows]


def _store(db: Path) -> tuple[dict[str, int], int]:
    """``offset:seed -> pid that produced the stored result``, and claims left over."""
    conn = sqlite3.connect(db)
    try:
        rows = conn.execute("SELECT config, seed, status, host FROM runs").fetchall()
        claims = conn.execute("SELECT COUNT(*) FROM claims").fetchone()[0]
    finally:
        conn.close()
    assert all(status == "done" for _, _, status, _ in rows)
    return {
        f"{json.loads(c).get('offset', 0)}:{seed}": int(host.rsplit(":", 1)[1])
        for c, seed, _, host in rows
    }, claims


def _claims_of(db: Path, pid: int) -> int:
    conn = sqlite3.connect(db, timeout=30)
    try:
        owners = [r[0] for r in conn.execute("SELECT owner FROM claims")]
    finally:
        conn.close()
    return sum(owner.split(":")[1] == str(pid) for owner in owners)


def _wait_for_runs(log: Path, by: Callable[[int], bool], n: int) -> None:
    """Until ``n`` runs were logged by processes whose pid satisfies ``by``."""
    deadline = time.monotonic() + 900  # a hang cap only: the test asserts no timing
    while time.monotonic() < deadline:
        if log.exists() and sum(by(pid) for _, pid in _log(log)) >= n:
            return
        time.sleep(0.01)
    pytest.fail("a sweep never ran a run")


def test_four_sweeps_one_killed_each_run_once(tmp_path: Path) -> None:
    """Three sweeps in-process and one with a 2-process pool, killed (group, SIGKILL) after its
    first runs. Each run is executed once by the survivors; the only repeats allowed are runs
    the killed sweep finished but had not committed (at most its 4 in-flight slots). The
    survivors share the work: their new results and the victim's committed ones add up to the
    sweep. (This test also holds what a test of two sweeps without a kill checked: each live
    sweep sees every run done, none failed, no run executed by two live sweeps, the new counts
    add up, no claim left; one set of sweep processes checks both.)"""
    db, log = tmp_path / "s.sqlite", tmp_path / "runs.log"
    # the victim starts first and is killed once all four have run something: a pool starts
    # slower than an in-process sweep, and on a cold clone three in-process sweeps could
    # otherwise finish every run before the victim's pool ran one; its runs are slowed
    # (0.25 s more each: 240 runs take it 30 s) so that under load it cannot finish them all
    # before the survivors have started
    victim = _sweep(db, log, workers=2, slow=0.25)
    _wait_for_runs(log, lambda pid: pid != os.getpid(), 1)
    survivors = [_sweep(db, log, workers=1) for _ in range(3)]
    survivor_pids = {p.pid for p in survivors}
    _wait_for_runs(log, lambda pid: pid in survivor_pids, 1)
    os.killpg(victim.pid, signal.SIGKILL)
    victim.wait()
    assert _claims_of(db, victim.pid) > 0  # it died holding runs: they must be taken over
    summaries = [_finish(p) for p in survivors]
    assert all(s["planned"] == s["done"] == N_RUNS and s["failed"] == 0 for s in summaries)
    entries = _log(log)
    by_survivors = Counter(run for run, pid in entries if pid in survivor_pids)
    assert set(by_survivors.values()) == {1}, "two live sweeps ran the same run"
    executions = Counter(run for run, _ in entries)
    assert len(executions) == N_RUNS
    repeats = [run for run, n in executions.items() if n > 1]
    assert len(repeats) <= 4 and all(n == 2 for n in executions.values() if n > 1)
    stored, claims = _store(db)
    assert len(stored) == N_RUNS and claims == 0
    by_victim = sum(pid not in survivor_pids for pid in stored.values())  # its pool's pids
    assert sum(s["new"] for s in summaries) + by_victim == N_RUNS
    ran = set(entries)
    assert all((run, pid) in ran for run, pid in stored.items())  # each stored result ran
