"""A sweep's stored runs as the ``agvbench table`` renderers read them: point labels, seed
and metrics of every finished run, in the table's order (point label ``case``, then seed)."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

from bench.experiments.store import Store


@dataclass(frozen=True)
class StoredRun:
    point: dict[str, Any]
    seed: int
    metrics: dict[str, Any]


def stored_runs(store: Store, sweep: str, variant: str = "full") -> list[StoredRun]:
    """The finished runs of ``sweep``/``variant``, by ``case`` then seed."""
    runs = [
        StoredRun(point, row.seed, row.metrics)
        for point, row in store.sweep_rows(sweep, variant)
        if row.status == "done"
    ]
    return sorted(runs, key=lambda r: (r.point.get("case", 0), r.seed))


def by_case(runs: Iterable[StoredRun]) -> dict[int, list[StoredRun]]:
    """The runs grouped by their ``case`` label, in order."""
    out: dict[int, list[StoredRun]] = {}
    for r in runs:
        out.setdefault(int(r.point.get("case", 0)), []).append(r)
    return dict(sorted(out.items()))


def by_run(runs: Iterable[StoredRun]) -> dict[str, dict[str, Any]]:
    """One metrics dict per ``run`` label (a case with one seed per run)."""
    return {str(r.point["run"]): r.metrics for r in runs}
