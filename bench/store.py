"""The results store: one SQLite file, one row per run, keyed by a hash of the run.

A run is identified by ``run_key(kind, config, seed)``: the SHA-256 of the canonical JSON of
its kind, full config and seed, so the same run planned by two sweeps (or twice by one) is one
row. Rows are written only by the parent process (one writer), each committed as its run
finishes; the file is in WAL mode so a reader (``agvbench report``) never blocks the sweep.
A ``kill -9`` loses at most the runs in flight: finished rows are already durable, and the
primary key makes a rerun replace, never duplicate.

Tables:

- ``runs(key PK, kind, config, seed, status, metrics, error, version, host, started,
  finished, duration_s)``: ``status`` is ``done`` or ``failed``; ``metrics`` a flat JSON dict.
- ``members(sweep, variant, key, point)``: which runs belong to which sweep variant
  (``quick`` or ``full``), with the grid point (JSON labels) each stands for;
  ``sweeps(sweep, variant, planned_at, n_runs)``: when it was last planned.
"""

from __future__ import annotations

import hashlib
import json
import sqlite3
import subprocess
import time
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

DEFAULT_DB = Path("results") / "agvbench.sqlite"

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


def run_key(kind: str, config: dict[str, Any], seed: int) -> str:
    """``sha256(canonical({"kind", "config", "seed"}))`` as hex."""
    text = canonical({"kind": kind, "config": config, "seed": int(seed)})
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


class Store:
    """The SQLite results file. Open it in the parent process only (the single writer)."""

    def __init__(self, path: str | Path):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.conn = sqlite3.connect(self.path, timeout=30.0)
        try:
            self.conn.execute("PRAGMA journal_mode=WAL")
            self.conn.execute("PRAGMA synchronous=NORMAL")  # durable across kills in WAL mode
            self.conn.executescript(_SCHEMA)
            self.conn.commit()
        except sqlite3.DatabaseError as exc:
            self.conn.close()
            from instances.errors import InputError

            raise InputError(
                f"{self.path}: not an agvbench results file ({exc})", field="--db"
            ) from None

    def close(self) -> None:
        self.conn.close()

    def __enter__(self) -> Store:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # ------------------------------------------------------------------ planning
    def register(
        self, sweep: str, variant: str, members: Iterable[tuple[str, dict[str, Any]]]
    ) -> None:
        """Record the ``(key, point)`` pairs of ``sweep``/``variant`` (replacing an older plan)."""
        rows = [(sweep, variant, k, canonical(p)) for k, p in members]
        with self.conn:
            self.conn.execute("DELETE FROM members WHERE sweep=? AND variant=?", (sweep, variant))
            self.conn.executemany("INSERT OR IGNORE INTO members VALUES (?, ?, ?, ?)", rows)
            self.conn.execute(
                "INSERT OR REPLACE INTO sweeps VALUES (?, ?, ?, ?)",
                (sweep, variant, time.time(), len({r[2] for r in rows})),
            )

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
        """Write one finished run and commit at once (replaces a previous failed attempt)."""
        with self.conn:
            self.conn.execute(
                "INSERT OR REPLACE INTO runs VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                (
                    outcome.key,
                    kind,
                    canonical(config),
                    int(seed),
                    outcome.status,
                    json.dumps(outcome.metrics, sort_keys=True, default=_jsonable),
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


def _jsonable(o: Any) -> Any:
    if hasattr(o, "item"):
        return o.item()
    if hasattr(o, "tolist"):
        return o.tolist()
    return str(o)
