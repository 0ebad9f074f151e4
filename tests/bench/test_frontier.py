"""The exact frontier table (benchmarks.frontier): cells from entries and from a store."""

from __future__ import annotations

from pathlib import Path

from bench.experiments.store import Outcome, Store
from bench.references import KIND
from benchmarks.frontier import run_entries, table


def _entry(best: int, lb: int, runtime: float) -> dict[str, object]:
    status = "optimal" if best <= lb else "bounded"
    return {"best_makespan": best, "lower_bound": lb, "status": status, "runtime_s": runtime}


def test_cells_are_proof_times_or_gaps() -> None:
    entries = {
        "medium-s0-k2-m16": _entry(59, 59, 2.91),
        "medium-s1-k2-m16": _entry(50, 46, 60.0),
        "medium-s0-k3-m24": _entry(70, 70, 1.2),
    }
    rows = table("medium", entries=entries).splitlines()
    assert rows[0] == "| tasks | K = 2 | K = 3 |"
    assert rows[2] == "| 16 | 2.9 s, gap 8.0% | - |"
    assert rows[3] == "| 24 | - | 1.2 s |"


def test_run_entries_take_the_latest_run(tmp_path: Path) -> None:
    db = tmp_path / "ref.sqlite"
    with Store(db) as store:
        for key, finished, bound in (("a", 2.0, 46), ("b", 1.0, 43)):  # b is older
            metrics = {"instance": "medium-s1-k2-m16", "status": "feasible", "makespan": 50}
            metrics.update(bound=bound, runtime_s=60.0)
            out = Outcome(key, "done", metrics, None, "h", 0.0, finished)
            store.record(KIND, {"k": key}, 0, out, "v")
    got = run_entries(db)
    assert got == {"medium-s1-k2-m16": _entry(50, 46, 60.0)}
