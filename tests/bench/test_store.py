"""The results store: keys, one row per run, and resume after kill -9."""

from __future__ import annotations

import json
import os
import signal
import sqlite3
import subprocess
import sys
import textwrap
import time
from pathlib import Path

from bench.experiments.keys import run_key
from bench.experiments.records import Outcome
from bench.experiments.store import Store


def _outcome(key: str, status: str = "done", value: int = 1) -> Outcome:
    return Outcome(
        key,
        status,
        {"makespan": value} if status == "done" else {},
        None if status == "done" else "boom",
        "host:1",
        10.0,
        12.5,
    )


def test_key_is_a_hash_of_kind_config_and_seed() -> None:
    a = run_key("greedy", {"instance": {"preset": "paper", "agents": 10}}, 0)
    assert a == run_key("greedy", {"instance": {"agents": 10, "preset": "paper"}}, 0)
    assert len(a) == 64
    assert a != run_key("greedy", {"instance": {"preset": "paper", "agents": 11}}, 0)
    assert a != run_key("greedy", {"instance": {"preset": "paper", "agents": 10}}, 1)
    assert a != run_key("episode", {"instance": {"preset": "paper", "agents": 10}}, 0)


def test_one_row_per_key_and_retry_replaces_failure(tmp_path: Path) -> None:
    cfg = {"x": 1}
    key = run_key("greedy", cfg, 3)
    with Store(tmp_path / "r.sqlite") as st:
        st.record("greedy", cfg, 3, _outcome(key, "failed"), "v1")
        assert st.failed_keys() == {key} and st.done_keys() == set()
        st.record("greedy", cfg, 3, _outcome(key, "done", 42), "v2")
        st.record("greedy", cfg, 3, _outcome(key, "done", 42), "v2")
        assert st.count() == 1
        (row,) = st.rows()
        assert (row.status, row.metrics, row.version, row.seed) == (
            "done",
            {"makespan": 42},
            "v2",
            3,
        )
        assert row.duration_s == 2.5 and row.config == cfg
    # durable: a fresh connection sees it, and the file is in WAL mode
    conn = sqlite3.connect(tmp_path / "r.sqlite")
    assert conn.execute("PRAGMA journal_mode").fetchone()[0] == "wal"
    assert conn.execute("SELECT COUNT(*) FROM runs WHERE status='done'").fetchone()[0] == 1


def test_members_carry_points(tmp_path: Path) -> None:
    with Store(tmp_path / "r.sqlite") as st:
        k1, k2 = run_key("greedy", {"a": 1}, 0), run_key("greedy", {"a": 2}, 0)
        st.register("s", "quick", [(k1, {"K": 1}), (k2, {"K": 2})])
        st.record("greedy", {"a": 1}, 0, _outcome(k1, value=5), "v")
        rows = st.sweep_rows("s", "quick")
        assert [(p, r.metrics["makespan"]) for p, r in rows] == [({"K": 1}, 5)]
        assert st.planned("s", "quick") == 2 and st.latest_variant("s") == "quick"
        st.register("s", "quick", [(k1, {"K": 1})])  # re-planning replaces the membership
        assert st.planned("s", "quick") == 1


SCRIPT = textwrap.dedent("""
    import json
    import sys
    from bench.experiments.runner import run_sweep
    from bench.experiments.store import Store
    from bench.experiments.plan import Axis, Block, Sweep

    SWEEP = Sweep(name="crash", title="crash test", figure="table", metrics=("makespan",),
                  blocks=(Block("greedy", {"instance": {"preset": "paper"}},
                                (Axis("K", tuple(range(10, 101, 10)), paths=("instance.agents",)),),
                                seeds=(0, 1, 2, 3)),))

    if __name__ == "__main__":
        with Store(sys.argv[1]) as st:
            # a 2 s lease: the resumed sweep takes the killed one's claims over 2 s after the
            # kill (the default 30 s would be the test's whole run time)
            summary = run_sweep(SWEEP, st, workers=int(sys.argv[2]), progress=False, lease_s=2.0)
            print(json.dumps(summary.to_json()))
""")


def _done(db: Path) -> int:
    if not db.exists():
        return 0
    try:
        conn = sqlite3.connect(db, timeout=1)
        return int(conn.execute("SELECT COUNT(*) FROM runs WHERE status='done'").fetchone()[0])
    except sqlite3.OperationalError:
        return 0


def test_kill_minus_9_then_resume_gives_exactly_one_row_per_run(tmp_path: Path) -> None:
    script, db = tmp_path / "crash.py", tmp_path / "crash.sqlite"
    script.write_text(SCRIPT)
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[2])}
    proc = subprocess.Popen(
        [sys.executable, str(script), str(db), "1"],
        env=env,
        start_new_session=True,
        stdout=subprocess.PIPE,
    )
    # no deadline of ours decides the outcome: the wait ends on the runs done (or the script
    # ending); the 900 s cap only keeps a broken script from hanging the suite
    cap = time.monotonic() + 900
    while _done(db) < 3 and proc.poll() is None and time.monotonic() < cap:
        time.sleep(0.005)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    at_kill = _done(db)
    assert 3 <= at_kill < 40, f"kill did not land mid-sweep ({at_kill} runs done)"
    out = subprocess.run(
        [sys.executable, str(script), str(db), "2"],
        env=env,
        check=True,
        capture_output=True,
        text=True,
        timeout=900,  # a hang cap, not a time budget
    ).stdout
    summary = json.loads(out.strip().splitlines()[-1])
    assert summary == {"planned": 40, "done": 40, "new": 40 - at_kill, "failed": 0}
    conn = sqlite3.connect(db)
    rows = conn.execute("SELECT key, status FROM runs").fetchall()
    assert len(rows) == 40 and len({k for k, _ in rows}) == 40
    assert {s for _, s in rows} == {"done"}


def test_a_file_that_is_not_sqlite_is_an_input_error(tmp_path: Path) -> None:
    import pytest

    from instances.errors import InputError

    bad = tmp_path / "notes.sqlite"
    bad.write_text("not a database, just text\n" * 10)
    with pytest.raises(InputError, match="not an agvbench results file"):
        Store(bad)


def test_claims_are_exclusive_until_the_lease_expires(tmp_path: Path) -> None:
    with Store(tmp_path / "c.sqlite") as a, Store(tmp_path / "c.sqlite") as b:
        first = a.claim(["k1", "k2"], "A", lease_s=60, since=0.0)
        assert (first.mine, first.held, first.settled) == (["k1", "k2"], [], [])
        second = b.claim(["k1", "k3"], "B", lease_s=60, since=0.0)
        assert (second.mine, second.held) == (["k3"], ["k1"])
        a.record("greedy", {}, 0, _outcome("k1"), "v")  # done: its claim goes
        assert b.claim(["k1"], "B", 60, 0.0).settled == ["k1"]
        b.conn.execute("UPDATE claims SET expires=0 WHERE owner='A'")  # A died: lease ran out
        b.conn.commit()
        assert b.claim(["k2"], "B", 60, 0.0).mine == ["k2"]
        assert a.claim(["k2"], "A", 60, 0.0).held == ["k2"]


def test_a_failure_is_not_retried_by_a_concurrent_sweep(tmp_path: Path) -> None:
    with Store(tmp_path / "f.sqlite") as st:
        st.record("greedy", {}, 0, _outcome("k", "failed"), "v")  # finished at t = 12.5
        assert st.claim(["k"], "B", 60, since=12.0).settled == ["k"]  # failed during B's run
        assert st.claim(["k"], "B", 60, since=13.0).mine == ["k"]  # an older failure: retried


def _expiry(st: Store, key: str) -> float:
    return float(st.conn.execute("SELECT expires FROM claims WHERE key=?", (key,)).fetchone()[0])


def test_lease_renews_and_releases(tmp_path: Path) -> None:
    from bench.experiments.lease import Lease

    # Off the clock: the test waits for two renewals to be seen (the claim's expiry moved
    # twice), however long the machine takes, and checks at once after the second; with a 5 s
    # lease a check right after a renewal finds the claim live even on a loaded machine.
    with Store(tmp_path / "l.sqlite") as st, Lease(st.path, lease_s=5.0) as lease:
        st.claim(["k"], lease.owner, lease.lease_s, 0.0)
        seen = [_expiry(st, "k")]
        cap = time.monotonic() + 900  # a hang cap only
        while len(seen) < 3 and time.monotonic() < cap:
            time.sleep(0.05)
            if (e := _expiry(st, "k")) != seen[-1]:
                seen.append(e)
        assert len(seen) == 3 and seen == sorted(seen)  # renewed twice, each time later
        assert st.claim(["k"], "other", 60, 0.0).held == ["k"]
    with Store(tmp_path / "l.sqlite") as st:
        assert st.claim(["k"], "other", 60, 0.0).mine == ["k"]  # released on exit


def test_readonly_store_never_writes_and_refuses_foreign_files(tmp_path: Path) -> None:
    import pytest

    from instances.errors import InputError

    foreign = tmp_path / "foreign.sqlite"
    conn = sqlite3.connect(foreign)
    conn.execute("CREATE TABLE t (x)")
    conn.commit()
    conn.close()
    empty = tmp_path / "empty.sqlite"
    empty.write_bytes(b"")
    text = tmp_path / "notes.sqlite"
    text.write_text("not a database\n")
    for path in (foreign, empty, text, tmp_path):
        before = path.read_bytes() if path.is_file() else None
        with pytest.raises(InputError, match="not an agvbench results file"):
            Store(path, readonly=True)
        assert (path.read_bytes() if path.is_file() else None) == before
    with pytest.raises(InputError, match="no runs, members, sweeps table"):
        Store(foreign)  # a sweep does not take over a foreign database either
    with Store(tmp_path / "ours.sqlite") as st:
        st.record("greedy", {}, 0, _outcome("k"), "v")
    with Store(tmp_path / "ours.sqlite", readonly=True) as ro:
        assert ro.count() == 1
        with pytest.raises(sqlite3.OperationalError, match="readonly"):
            ro.record("greedy", {}, 0, _outcome("k2"), "v")
