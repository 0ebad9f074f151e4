"""The results store: one SQLite file, one row per run, keyed by a hash of the run.

A run is identified by ``run_key(kind, config, seed)`` (:mod:`bench.experiments.keys`), so
the same run planned by two sweeps (or twice by one) is one row. Rows are written only by the
sweep's parent process (its workers send results back), each committed as its run finishes;
the file is in WAL mode so a reader (``agvbench report``) never blocks a sweep. A ``kill -9``
loses at most the runs in flight: finished rows are already durable, and the primary key
makes a rerun replace, never duplicate.

Several sweeps may share one file (N processes, or a local pool beside a Dask cluster): a run is
*claimed* before it starts, in one ``BEGIN IMMEDIATE`` transaction that checks it is neither
done nor claimed by a live owner. A claim is a lease: its owner renews it while the run is in
flight, and a claim whose owner died (``kill -9``, lost node) expires and is taken over
(:mod:`bench.experiments.lease`).

Tables:

- ``runs(key PK, kind, config, seed, status, metrics, error, version, host, started,
  finished, duration_s)``: ``status`` is ``done`` or ``failed``; ``metrics`` a flat JSON dict.
- ``claims(key PK, owner, expires)``: runs in flight, each held until ``expires`` (Unix time).
- ``members(sweep, variant, key, point)``: which runs belong to which sweep variant
  (``quick`` or ``full``), with the grid point (JSON labels) each stands for;
  ``sweeps(sweep, variant, planned_at, n_runs)``: when it was last planned;
  ``definitions(sweep, variant, definition)``: the sweep as planned (JSON,
  :func:`bench.experiments.plan.sweep_to_json`), so that the report of an experiment file
  reads the store alone (files of older versions lack the table: only named sweeps there).
"""

from __future__ import annotations

import json
import sqlite3
import time
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import Any

from bench.experiments.keys import (
    SEMANTICS_VERSION,
    canonical,
    code_version,
    jsonable,
    run_key,
)
from bench.experiments.lease import Lease, dead_owner
from bench.experiments.records import Claims, Outcome, RunRow, run_row
from instances.errors import InputError

__all__ = [  # the store's own names, and those of its parts that importers use from here
    "DEFAULT_DB",
    "DEFAULT_LEASE_S",
    "SEMANTICS_VERSION",
    "Claims",
    "Lease",
    "Outcome",
    "RunRow",
    "Store",
    "canonical",
    "code_version",
    "jsonable",
    "run_key",
]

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
CREATE TABLE IF NOT EXISTS definitions (
    sweep TEXT NOT NULL,
    variant TEXT NOT NULL,
    definition TEXT NOT NULL,
    PRIMARY KEY (sweep, variant)
);
"""


_OUR_TABLES = ("runs", "members", "sweeps")


def _corrupted(path: Path, why: str) -> InputError:
    """The one line for a store whose pages or texts do not read back."""
    why = why.split(" with text ")[0][:120]  # not the undecodable bytes themselves
    return InputError(
        f"{path}: corrupted results file ({why}); left as it is: restore it from a copy or "
        "give another --db",
        field="--db",
    )


def _not_ours(path: Path, why: str) -> Exception:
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
            # Without a -wal file every commit is in the main file: ``immutable`` reads it
            # with no lock and no -wal/-shm side files, so a report leaves the directory as
            # it was and works where it cannot write. With one (a sweep running, or killed
            # before its checkpoint) the WAL holds commits: read through it, read-only.
            wal = Path(f"{self.path}-wal")
            opts = "mode=ro" if wal.exists() else "mode=ro&immutable=1"
            return sqlite3.connect(f"{self.path.resolve().as_uri()}?{opts}", uri=True, timeout=30.0)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        return sqlite3.connect(self.path, timeout=30.0)

    def _check_or_create(self) -> None:
        try:
            tables = {r[0] for r in self.conn.execute("SELECT name FROM sqlite_master")}
            missing = [t for t in _OUR_TABLES if t not in tables]
            if missing and (self.readonly or tables):  # a foreign database: leave it alone
                raise _not_ours(self.path, f"no {', '.join(missing)} table")
            if not missing:
                self._verify(tables)  # before anything is written: a corrupted file stays as it is
            if not self.readonly:
                self.conn.execute("PRAGMA journal_mode=WAL")
                self.conn.execute("PRAGMA synchronous=NORMAL")  # durable across kills in WAL
                self.conn.executescript(_SCHEMA)
                self.conn.commit()
        except UnicodeDecodeError as exc:  # a flipped byte in the schema's own text
            raise _corrupted(self.path, str(exc)) from None
        except sqlite3.DatabaseError as exc:
            raise _not_ours(self.path, str(exc)) from None

    def _verify(self, tables: set[str]) -> None:
        """Refuse a corrupted store: SQLite's own check of pages and indexes, then every stored
        text read once (a flipped byte inside a row passes the page check but fails to decode
        later). ``integrity_check``, not ``quick_check``: a flipped byte in an index's key
        passes the quick one, and the report's look-ups then fail or miss rows."""
        try:
            problems = [r[0] for r in self.conn.execute("PRAGMA integrity_check")]
            if problems != ["ok"]:
                raise sqlite3.DatabaseError(problems[0])
            for table in sorted(tables & {*_OUR_TABLES, "claims", "definitions"}):
                for _ in self.conn.execute(f"SELECT * FROM {table}"):
                    pass
        except (sqlite3.DatabaseError, UnicodeDecodeError) as exc:
            raise _corrupted(self.path, str(exc)) from None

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
            self._expire_dead_owners(owner)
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

    def _expire_dead_owners(self, me: str) -> None:
        """Claims of a sweep of this host whose process is gone expire now, not a lease
        later (``--lease 100000`` would hold a killed sweep's runs for 28 hours)."""
        owners = [r[0] for r in self.conn.execute("SELECT DISTINCT owner FROM claims")]
        for o in owners:
            if o != me and dead_owner(o):
                self.conn.execute("UPDATE claims SET expires=0 WHERE owner=?", (o,))

    def holders(self, keys: Iterable[str]) -> dict[str, tuple[int, float]]:
        """Owner -> (claims among ``keys``, latest expiry) of the live claims on ``keys``."""
        wanted, now = set(keys), time.time()
        out: dict[str, tuple[int, float]] = {}
        for key, owner, expires in self.conn.execute("SELECT key, owner, expires FROM claims"):
            if key in wanted and expires >= now:
                n, last = out.get(owner, (0, 0.0))
                out[owner] = (n + 1, max(last, expires))
        return out

    # ------------------------------------------------------------------ planning
    def register(
        self,
        sweep: str,
        variant: str,
        members: Iterable[tuple[str, dict[str, Any]]],
        definition: dict[str, Any] | None = None,
    ) -> int:
        """Record the ``(key, point)`` pairs of ``sweep``/``variant`` (replacing an older plan)
        and its ``definition`` if given. Returns how many finished runs of the older plan the
        new one no longer contains (made by an earlier definition of the sweep or an earlier
        SEMANTICS_VERSION)."""
        rows = [(sweep, variant, k, canonical(p)) for k, p in members]
        stale = self.done_keys(self._members(sweep, variant)) - {r[2] for r in rows}
        with self.conn:
            self.conn.execute("DELETE FROM members WHERE sweep=? AND variant=?", (sweep, variant))
            self.conn.executemany("INSERT OR IGNORE INTO members VALUES (?, ?, ?, ?)", rows)
            self.conn.execute(
                "INSERT OR REPLACE INTO sweeps VALUES (?, ?, ?, ?)",
                (sweep, variant, time.time(), len({r[2] for r in rows})),
            )
            if definition is not None:
                self.conn.execute(
                    "INSERT OR REPLACE INTO definitions VALUES (?, ?, ?)",
                    (sweep, variant, canonical(definition)),
                )
        return len(stale)

    def definition(self, sweep: str, variant: str) -> dict[str, Any] | None:
        """The stored definition of a sweep variant (None: none stored, or an older file)."""
        try:
            row = self.conn.execute(
                "SELECT definition FROM definitions WHERE sweep=? AND variant=?", (sweep, variant)
            ).fetchone()
        except sqlite3.OperationalError:  # a file written before the table existed
            return None
        return None if row is None else dict(json.loads(row[0]))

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

    def first_error(self, keys: Iterable[str]) -> str:
        """The first line of the error of one failed run among ``keys`` ('' if none)."""
        wanted = set(keys)
        for key, error in self.conn.execute("SELECT key, error FROM runs WHERE status='failed'"):
            if key in wanted:
                lines = str(error or "").strip().splitlines()
                return lines[0][:300] if lines else ""
        return ""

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
        return [run_row(r) for r in self.conn.execute("SELECT * FROM runs ORDER BY key")]

    def sweep_rows(self, sweep: str, variant: str) -> list[tuple[dict[str, Any], RunRow]]:
        """``(point, run)`` for every stored run of a sweep variant (unfinished ones absent)."""
        cur = self.conn.execute(
            "SELECT m.point, r.* FROM members m JOIN runs r ON r.key = m.key "
            "WHERE m.sweep=? AND m.variant=? ORDER BY m.point, r.seed",
            (sweep, variant),
        )
        return [(json.loads(r[0]), run_row(r[1:])) for r in cur.fetchall()]

    def sweep_chunks(
        self, sweep: str, variant: str, size: int = 2000
    ) -> Iterator[
        list[tuple[str, int, str, str | None, str | None, str | None, float | None, str]]
    ]:
        """The stored runs of a sweep variant as raw ``(point, seed, status, metrics, error's
        first line, version, duration_s, key)`` tuples, ``size`` at a time: the report reads a
        sweep of any size without holding every row as Python objects (JSON left unparsed). A
        run planned at two points comes once per point."""
        cur = self.conn.execute(
            "SELECT m.point, r.seed, r.status, r.metrics, "
            "CASE WHEN instr(r.error, char(10)) > 0 "
            "THEN substr(r.error, 1, instr(r.error, char(10)) - 1) ELSE r.error END, "
            "r.version, r.duration_s, r.key FROM members m JOIN runs r ON r.key = m.key "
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
