"""The results store: one SQLite file, one row per run, keyed by a hash of the run.

A run is identified by ``run_key(kind, config, seed)``: the SHA-256 of the canonical JSON of
its kind, full config and seed, so the same run planned by two sweeps (or twice by one) is one
row. Rows are written only by the sweep's parent process (its workers send results back), each
committed as its run finishes; the file is in WAL mode so a reader (``agvbench report``) never
blocks a sweep. A ``kill -9`` loses at most the runs in flight: finished rows are already
durable, and the primary key makes a rerun replace, never duplicate.

Several sweeps may share one file (N processes, or a local pool beside a Dask cluster): a run is
*claimed* before it starts, in one ``BEGIN IMMEDIATE`` transaction that checks it is neither
done nor claimed by a live owner. A claim is a lease: its owner renews it while the run is in
flight, and a claim whose owner died (``kill -9``, lost node) expires and is taken over.

Tables:

- ``runs(key PK, kind, config, seed, status, metrics, error, version, host, started,
  finished, duration_s)``: ``status`` is ``done`` or ``failed``; ``metrics`` a flat JSON dict.
- ``claims(key PK, owner, expires)``: runs in flight, each held until ``expires`` (Unix time).
- ``members(sweep, variant, key, point)``: which runs belong to which sweep variant
  (``quick`` or ``full``), with the grid point (JSON labels) each stands for;
  ``sweeps(sweep, variant, planned_at, n_runs)``: when it was last planned.
"""

from __future__ import annotations

import hashlib
import json
import os
import socket
import sqlite3
import subprocess
import threading
import time
import uuid
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

DEFAULT_DB = Path("results") / "agvbench.sqlite"
DEFAULT_LEASE_S = 30.0  # a dead sweep's runs are taken over this long after it stopped renewing

_SCHEMA = """
CREATE TABLE IF NOT EXISTS runs (
    key TEXT PRIMARY KEY,
    kind TEXT NOT NULL,
    config TEXT NOT NULL,
    seed INTEGER NOT NULL,
    status TEXT NOT NULL CHECK (status IN ('done', 'failed')),
    metrics TEXT,
    error TEXT,
    version TEXT,
    host TEXT,
    started REAL,
    finished REAL,
    duration_s REAL
);
CREATE TABLE IF NOT EXISTS claims (
    key TEXT PRIMARY KEY,
    owner TEXT NOT NULL,
    expires REAL NOT NULL
);
CREATE TABLE IF NOT EXISTS members (
    sweep TEXT NOT NULL,
    variant TEXT NOT NULL,
    key TEXT NOT NULL,
    point TEXT NOT NULL,
    PRIMARY KEY (sweep, variant, key, point)
);
CREATE TABLE IF NOT EXISTS sweeps (
    sweep TEXT NOT NULL,
    variant TEXT NOT NULL,
    planned_at REAL NOT NULL,
    n_runs INTEGER NOT NULL,
    PRIMARY KEY (sweep, variant)
);
"""


def canonical(obj: Any) -> str:
    """Canonical JSON (sorted keys, no spaces): the same config always hashes the same."""
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), allow_nan=False)


# The code's result semantics, folded into every run key: bump it in any change that alters
# a result for the same config and seed (a seed domain, a channel reading's default, a
# physics rule). A resumed sweep then plans new keys and reruns, and says how many stored
# runs it no longer reuses, instead of mixing rows made by two versions of the code.
# 1: before the key carried it; 2: named seed domains (instances.streams), issue 12;
# 3: issue 12's final trace generation (erasures drawn per collision-free copy again), and
# the other result-changing landings of the same session (SA re-plan at releases, comm).
SEMANTICS_VERSION = 3


def run_key(kind: str, config: dict[str, Any], seed: int) -> str:
    """``sha256(canonical({"kind", "config", "seed", "semantics"}))`` as hex."""
    body = {"kind": kind, "config": config, "seed": int(seed), "semantics": SEMANTICS_VERSION}
    text = canonical(body)
    return hashlib.sha256(text.encode()).hexdigest()


def code_version() -> str:
    """``git describe --always --dirty`` of the source tree, else the package version."""
    here = Path(__file__).resolve().parent
    try:
        out = subprocess.run(
            ["git", "describe", "--always", "--dirty", "--tags"],
            cwd=here,
            capture_output=True,
            text=True,
            timeout=5,
            check=True,
        )
        if out.stdout.strip():
            return out.stdout.strip()
    except (OSError, subprocess.SubprocessError):
        pass
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("agvbench")
    except PackageNotFoundError:  # pragma: no cover
        return "unknown"


@dataclass(frozen=True)
class RunRow:
    """One stored run as read back."""

    key: str
    kind: str
    config: dict[str, Any]
    seed: int
    status: str
    metrics: dict[str, Any]
    error: str | None
    version: str | None
    host: str | None
    started: float | None
    finished: float | None
    duration_s: float | None


@dataclass(frozen=True)
class Claims:
    """What :meth:`Store.claim` did with each key: claimed for us, held by a live claim of
    another owner, or settled (finished: nothing to run)."""

    mine: list[str]
    held: list[str]
    settled: list[str]


@dataclass(frozen=True)
class Outcome:
    """What a worker sends back for one run (the store adds the version)."""

    key: str
    status: str
    metrics: dict[str, Any]
    error: str | None
    host: str
    started: float
    finished: float

    @property
    def duration_s(self) -> float:
        return self.finished - self.started


_OUR_TABLES = ("runs", "members", "sweeps")


def _not_ours(path: Path, why: str) -> Exception:
    from instances.errors import InputError

    return InputError(f"{path}: not an agvbench results file ({why})", field="--db")


class Store:
    """The SQLite results file. A sweep opens it read-write in its parent process (the one
    writer of that process's runs); ``readonly=True`` (the report) never writes to it, not even
    the schema, and refuses a file that lacks the store's tables."""

    def __init__(self, path: str | Path, readonly: bool = False):
        self.path = Path(path)
        self.readonly = readonly
        if self.path.is_dir():
            raise _not_ours(self.path, "it is a directory")
        if readonly and not self.path.is_file():
            raise _not_ours(self.path, "no such file")
        try:
            self.conn = self._connect()
        except sqlite3.Error as exc:
            raise _not_ours(self.path, str(exc)) from None
        try:
            self._check_or_create()
        except BaseException:
            self.conn.close()
            raise

    def _connect(self) -> sqlite3.Connection:
        if self.readonly:
            uri = f"{self.path.resolve().as_uri()}?mode=ro"
            return sqlite3.connect(uri, uri=True, timeout=30.0)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        return sqlite3.connect(self.path, timeout=30.0)

    def _check_or_create(self) -> None:
        try:
            tables = {r[0] for r in self.conn.execute("SELECT name FROM sqlite_master")}
            missing = [t for t in _OUR_TABLES if t not in tables]
            if missing and (self.readonly or tables):  # a foreign database: leave it alone
                raise _not_ours(self.path, f"no {', '.join(missing)} table")
            if not self.readonly:
                self.conn.execute("PRAGMA journal_mode=WAL")
                self.conn.execute("PRAGMA synchronous=NORMAL")  # durable across kills in WAL
                self.conn.executescript(_SCHEMA)
                self.conn.commit()
        except sqlite3.DatabaseError as exc:
            raise _not_ours(self.path, str(exc)) from None

    def close(self) -> None:
        self.conn.close()

    def __enter__(self) -> Store:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # ------------------------------------------------------------------ claims
    def claim(self, keys: Iterable[str], owner: str, lease_s: float, since: float) -> Claims:
        """Claim each of ``keys`` for ``owner`` until ``now + lease_s``, atomically (one
        ``BEGIN IMMEDIATE`` transaction). A key is *settled* (not claimed) when it is done, or
        failed at or after ``since`` (this invocation's start: a failure is retried by the next
        invocation, not by a concurrent one); *held* when a live claim of another owner has it."""
        now = time.time()
        out = Claims([], [], [])
        self.conn.execute("BEGIN IMMEDIATE")
        try:
            for key in keys:
                row = self.conn.execute(
                    "SELECT status, finished FROM runs WHERE key=?", (key,)
                ).fetchone()
                if row is not None and (row[0] == "done" or (row[1] or 0.0) >= since):
                    out.settled.append(key)
                    continue
                cur = self.conn.execute(
                    "INSERT INTO claims VALUES (?, ?, ?) ON CONFLICT(key) DO UPDATE SET "
                    "owner=excluded.owner, expires=excluded.expires "
                    "WHERE claims.expires < ? OR claims.owner = excluded.owner",
                    (key, owner, now + lease_s, now),
                )
                (out.mine if cur.rowcount == 1 else out.held).append(key)
            self.conn.commit()
        except BaseException:
            self.conn.rollback()
            raise
        return out

    # ------------------------------------------------------------------ planning
    def register(
        self, sweep: str, variant: str, members: Iterable[tuple[str, dict[str, Any]]]
    ) -> int:
        """Record the ``(key, point)`` pairs of ``sweep``/``variant`` (replacing an older plan).
        Returns how many finished runs of the older plan the new one no longer contains (made
        by an earlier definition of the sweep or an earlier SEMANTICS_VERSION)."""
        rows = [(sweep, variant, k, canonical(p)) for k, p in members]
        stale = self.done_keys(self._members(sweep, variant)) - {r[2] for r in rows}
        with self.conn:
            self.conn.execute("DELETE FROM members WHERE sweep=? AND variant=?", (sweep, variant))
            self.conn.executemany("INSERT OR IGNORE INTO members VALUES (?, ?, ?, ?)", rows)
            self.conn.execute(
                "INSERT OR REPLACE INTO sweeps VALUES (?, ?, ?, ?)",
                (sweep, variant, time.time(), len({r[2] for r in rows})),
            )
        return len(stale)

    def _members(self, sweep: str, variant: str) -> set[str]:
        cur = self.conn.execute(
            "SELECT DISTINCT key FROM members WHERE sweep=? AND variant=?", (sweep, variant)
        )
        return {r[0] for r in cur}

    def done_keys(self, keys: Iterable[str] | None = None) -> set[str]:
        """Keys with status ``done`` (among ``keys`` if given)."""
        return self._with_status("done", keys)

    def failed_keys(self, keys: Iterable[str] | None = None) -> set[str]:
        """Keys whose latest attempt failed (among ``keys`` if given)."""
        return self._with_status("failed", keys)

    def _with_status(self, status: str, keys: Iterable[str] | None) -> set[str]:
        rows = self.conn.execute("SELECT key FROM runs WHERE status=?", (status,)).fetchall()
        found = {r[0] for r in rows}
        return found if keys is None else found & set(keys)

    # ------------------------------------------------------------------ writing
    def record(
        self, kind: str, config: dict[str, Any], seed: int, outcome: Outcome, version: str
    ) -> None:
        """Write one finished run and drop its claim, committed at once (replaces a previous
        failed attempt)."""
        with self.conn:
            self.conn.execute("DELETE FROM claims WHERE key=?", (outcome.key,))
            self.conn.execute(
                "INSERT OR REPLACE INTO runs VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                (
                    outcome.key,
                    kind,
                    canonical(config),
                    int(seed),
                    outcome.status,
                    json.dumps(outcome.metrics, sort_keys=True, default=jsonable),
                    outcome.error,
                    version,
                    outcome.host,
                    outcome.started,
                    outcome.finished,
                    outcome.duration_s,
                ),
            )

    # ------------------------------------------------------------------ reading
    def sweeps(self) -> list[tuple[str, str, float, int]]:
        """``(sweep, variant, planned_at, n_runs)`` rows, newest plan first."""
        return self.conn.execute(
            "SELECT sweep, variant, planned_at, n_runs FROM sweeps ORDER BY planned_at DESC"
        ).fetchall()

    def latest_variant(self, sweep: str) -> str | None:
        row = self.conn.execute(
            "SELECT variant FROM sweeps WHERE sweep=? ORDER BY planned_at DESC LIMIT 1", (sweep,)
        ).fetchone()
        return None if row is None else str(row[0])

    def rows(self) -> list[RunRow]:
        """All runs, ordered by key."""
        return [_row(r) for r in self.conn.execute("SELECT * FROM runs ORDER BY key")]

    def sweep_rows(self, sweep: str, variant: str) -> list[tuple[dict[str, Any], RunRow]]:
        """``(point, run)`` for every stored run of a sweep variant (unfinished ones absent)."""
        cur = self.conn.execute(
            "SELECT m.point, r.* FROM members m JOIN runs r ON r.key = m.key "
            "WHERE m.sweep=? AND m.variant=? ORDER BY m.point, r.seed",
            (sweep, variant),
        )
        return [(json.loads(r[0]), _row(r[1:])) for r in cur.fetchall()]

    def sweep_chunks(
        self, sweep: str, variant: str, size: int = 2000
    ) -> Iterator[list[tuple[str, int, str, str | None, str | None, str | None, float | None]]]:
        """The stored runs of a sweep variant as raw ``(point, seed, status, metrics, error's
        first line, version, duration_s)`` tuples, ``size`` at a time: the report reads a sweep
        of any size without holding every row as Python objects (JSON left unparsed)."""
        cur = self.conn.execute(
            "SELECT m.point, r.seed, r.status, r.metrics, "
            "CASE WHEN instr(r.error, char(10)) > 0 "
            "THEN substr(r.error, 1, instr(r.error, char(10)) - 1) ELSE r.error END, "
            "r.version, r.duration_s FROM members m JOIN runs r ON r.key = m.key "
            "WHERE m.sweep=? AND m.variant=? ORDER BY m.point, r.seed",
            (sweep, variant),
        )
        while rows := cur.fetchmany(size):
            yield rows

    def planned(self, sweep: str, variant: str) -> int:
        row = self.conn.execute(
            "SELECT COUNT(DISTINCT key) FROM members WHERE sweep=? AND variant=?", (sweep, variant)
        ).fetchone()
        return int(row[0])

    def count(self) -> int:
        return int(self.conn.execute("SELECT COUNT(*) FROM runs").fetchone()[0])


def _row(r: tuple[Any, ...]) -> RunRow:
    return RunRow(
        key=r[0],
        kind=r[1],
        config=json.loads(r[2]),
        seed=int(r[3]),
        status=r[4],
        metrics=json.loads(r[5]) if r[5] else {},
        error=r[6],
        version=r[7],
        host=r[8],
        started=r[9],
        finished=r[10],
        duration_s=r[11],
    )


def jsonable(o: Any) -> Any:
    """``json.dumps(..., default=jsonable)``: numpy scalars and arrays as Python values, sets
    and tuples as lists, anything else as its text (the one numpy-to-JSON helper)."""
    if hasattr(o, "item"):
        return o.item()
    if hasattr(o, "tolist"):
        return o.tolist()
    if isinstance(o, set | frozenset | tuple):
        return list(o)
    return str(o)


class Lease:
    """This process's claim owner: a unique id, and a daemon thread that renews all of its
    claims every ``lease_s / 3`` s through its own connection. A process that dies stops
    renewing, so its claims expire ``lease_s`` s later and other sweeps take its runs over;
    leaving the ``with`` block releases the claims still held (runs not finished)."""

    def __init__(self, path: str | Path, lease_s: float):
        if not lease_s > 0 or lease_s == float("inf"):
            from instances.errors import InputError

            raise InputError(
                f"lease must be a positive number of seconds, got {lease_s}", "--lease"
            )
        self.path = Path(path)
        self.lease_s = float(lease_s)
        self.owner = f"{socket.gethostname()}:{os.getpid()}:{uuid.uuid4().hex[:8]}"
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._renew, name="agvbench-lease", daemon=True)

    def _renew(self) -> None:
        conn = sqlite3.connect(self.path, timeout=30.0)
        try:
            while not self._stop.wait(self.lease_s / 3):
                try:
                    with conn:
                        conn.execute(
                            "UPDATE claims SET expires=? WHERE owner=?",
                            (time.time() + self.lease_s, self.owner),
                        )
                except sqlite3.Error:  # busy or locked for 30 s: the next tick tries again
                    pass
        finally:
            conn.close()

    def __enter__(self) -> Lease:
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join()
        conn = sqlite3.connect(self.path, timeout=30.0)
        try:
            with conn:
                conn.execute("DELETE FROM claims WHERE owner=?", (self.owner,))
        finally:
            conn.close()
