"""What the store holds and exchanges: a stored run, a worker's outcome, a claim's result."""

from __future__ import annotations

import json
from dataclasses import dataclass
from typing import Any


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


def run_row(r: tuple[Any, ...]) -> RunRow:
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
