"""Leases and pools (issue 28): a claim whose owner is a dead process of this host is taken
over at once (not a lease later), a waiting sweep says what it waits for, and pool workers
end with their sweep."""

from __future__ import annotations

import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from bench.experiments import runner
from bench.experiments.store import Store
from bench.experiments.sweeps import get_sweep


def _dead_pid() -> int:
    p = subprocess.Popen([sys.executable, "-c", "pass"])
    p.wait()
    return p.pid


@pytest.fixture
def sleeper() -> subprocess.Popen[bytes]:
    p = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(120)"])
    yield p
    p.kill()
    p.wait()


def _claim(db: Path, key: str, owner: str, expires: float) -> None:
    with Store(db) as st, st.conn:
        st.conn.execute("INSERT INTO claims VALUES (?, ?, ?)", (key, owner, expires))


def test_a_dead_owners_claim_is_taken_over_at_once(
    tmp_path: Path, sleeper: subprocess.Popen[bytes]
) -> None:
    from bench.experiments.lease import dead_owner, pid_alive  # here: the module runs on afbf0a9

    host = socket.gethostname()
    dead, live = f"{host}:{_dead_pid()}:aaaa", f"{host}:{sleeper.pid}:bbbb"
    assert dead_owner(dead) and not dead_owner(live) and not pid_alive(int(dead.split(":")[1]))
    assert not dead_owner(f"another-host:{_dead_pid()}:cccc")  # can't tell: the lease decides
    db = tmp_path / "s.sqlite"
    far = time.time() + 100_000  # --lease 100000: 28 hours
    _claim(db, "k-dead", dead, far)
    _claim(db, "k-live", live, far)
    with Store(db) as st:
        got = st.claim(["k-dead", "k-live"], "me:1:x", 30.0, time.time())
    assert got.mine == ["k-dead"] and got.held == ["k-live"]


def test_a_waiting_sweep_says_what_it_waits_for(
    tmp_path: Path,
    sleeper: subprocess.Popen[bytes],
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    monkeypatch.setattr(runner, "WAIT_NOTE_S", 0.0)
    spec = get_sweep("smoke", quick=True)
    db = tmp_path / "s.sqlite"
    owner = f"{socket.gethostname()}:{sleeper.pid}:live"
    with Store(db) as st:
        summary = runner.run_sweep(spec, st, workers=1, progress=False)  # plans, runs 6
        first = next(iter(st.done_keys()))
        st.conn.execute("DELETE FROM runs WHERE key=?", (first,))
        st.conn.commit()
    _claim(db, first, owner, time.time() + 1.5)
    with Store(db) as st:
        again = runner.run_sweep(spec, st, workers=1, progress=False)
    err = capsys.readouterr().err
    assert summary.new == 6 and again.new == 1
    assert f"waiting for 1 runs claimed by other sweeps (1 by {owner} until" in err


WATCHED = """
import sys, time
from bench.experiments.backends import _init_worker
_init_worker(None, int(sys.argv[1]))
print("ready", flush=True)
time.sleep(3600)
sys.exit(0)
"""


def test_a_pool_worker_ends_when_its_sweep_is_gone(sleeper: subprocess.Popen[bytes]) -> None:
    worker = subprocess.Popen(
        [sys.executable, "-c", WATCHED, str(sleeper.pid)], stdout=subprocess.PIPE, text=True
    )
    assert worker.stdout is not None
    assert worker.stdout.readline().strip() == "ready"  # set up, its sweep alive: it runs on
    assert worker.poll() is None
    sleeper.kill()
    sleeper.wait()
    # the watchdog ended it (exit 1; the hour's sleep would end 0); 900 s: a hang cap only
    assert worker.wait(timeout=900) == 1
