"""The exact frontier table: tasks x K -> time to a proven optimum, or the final gap.

Read from a set's reference file (``agvbench references SET`` wrote it: SA/LNS start, then
CP-SAT, one call per instance within its time limit). A cell lists each seed as the wall time
of the proof (``0.8 s``) or the gap ``(best - bound) / best`` left at the limit (``gap 12.3%``).
The reference file keeps the best of every run, so a cell may come from an older run; with
``--db STORE`` the cells are the latest runs of ``agvbench references SET --db STORE`` instead
(what the code of that run reached on its own).

    python -m benchmarks.frontier --set medium [--db results/ref-medium.sqlite]
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

from bench.references import load_references
from instances.build_sets import SETS_DIR

NAME = re.compile(r"-s(?P<seed>\d+)-k(?P<k>\d+)(-m(?P<m>\d+))?$")


def cell(entry: dict[str, object]) -> str:
    best, lb = entry["best_makespan"], entry["lower_bound"]
    if entry["status"] == "optimal":
        return f"{entry['runtime_s']:.1f} s"
    assert isinstance(best, int) and isinstance(lb, int)
    return f"gap {100 * (best - lb) / best:.1f}%"


def run_entries(db: Path) -> dict[str, dict[str, object]]:
    """The latest finished reference run of every instance in the store ``db``, as entries."""
    from bench.experiments.store import Store
    from bench.references import KIND

    rows = [r for r in Store(db, readonly=True).rows() if r.kind == KIND and r.status == "done"]
    out: dict[str, dict[str, object]] = {}
    for r in sorted(rows, key=lambda r: r.finished or 0.0):
        m = r.metrics
        out[m["instance"]] = {
            "best_makespan": m["makespan"],
            "lower_bound": m["bound"],
            "status": "optimal" if m["status"] == "optimal" else "bounded",
            "runtime_s": m["runtime_s"],
        }
    return out


def table(
    set_name: str,
    tasks_of: dict[str, int] | None = None,
    entries: dict[str, dict[str, object]] | None = None,
) -> str:
    refs = load_references(SETS_DIR / set_name) if entries is None else entries
    grid: dict[tuple[int, int], list[tuple[int, str]]] = {}
    for name, e in refs.items():
        m = NAME.search(name)
        if m is None:
            continue
        tasks = int(m["m"]) if m["m"] else (tasks_of or {}).get(name, 240)
        grid.setdefault((tasks, int(m["k"])), []).append((int(m["seed"]), cell(e)))
    ks = sorted({k for _, k in grid})
    lines = ["| tasks | " + " | ".join(f"K = {k}" for k in ks) + " |", "|---" * (len(ks) + 1) + "|"]
    for tasks in sorted({t for t, _ in grid}):
        cells = [", ".join(c for _, c in sorted(grid.get((tasks, k), []))) or "-" for k in ks]
        lines.append(f"| {tasks} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.frontier", description=__doc__)
    ap.add_argument("--set", default="medium")
    ap.add_argument("--db", type=Path, default=None, help="cells from this store's runs")
    args = ap.parse_args(argv)
    print(table(args.set, entries=None if args.db is None else run_entries(args.db)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
