"""Side-by-side solve times of the exact models on an instance set (markdown table).

    agvbench table exact                       # the shipped small set, both models
    agvbench table exact --threads 2 -o table.md
    agvbench table exact --lines 8,10 --agents 2,3 --seeds 0,1   # generated, harder

Each instance is solved once per model with the given limits (the runs of
:func:`bench.experiments.table_sweeps.exact_sweep`, read back from the store); the table gives
status, makespan, bound and wall time, the greedy makespan and whether the proven optima agree.
"""

from __future__ import annotations

import platform
from collections.abc import Sequence
from typing import Any

from bench.report.stored import StoredRun, by_case, by_run
from bench.report.tables import md_table


def _cells(r: dict[str, Any]) -> list[str]:
    bound = "-" if r["bound"] is None else f"{r['bound']:g}"
    return [r["status"], str(r["makespan"]), bound, f"{r['time_s']:.2f}"]


def exact_rows(runs: Sequence[StoredRun]) -> list[list[object]]:
    """One row per instance: name, K, tasks, greedy, each model's cells, agreement."""
    rows: list[list[object]] = []
    for mine in by_case(runs).values():
        point, m = mine[0].point, by_run(mine)
        g, a, b = m["greedy"], m["cpsat"], m["milp"]
        name = point["instance"]
        if point.get("generated"):
            name = f"{name}-m{a['n_tasks']} (generated)"
        same = a["status"] == b["status"] == "optimal" and a["makespan"] == b["makespan"]
        cells = [*_cells(a), *_cells(b), "yes" if same else "NO"]
        rows.append([name, a["n_agents"], a["n_tasks"], g["makespan"], *cells])
    return rows


def exact_table(runs: Sequence[StoredRun], threads: int = 1) -> str:
    """The markdown table (one row per instance) and the slowest solve times."""
    worst = {"cpsat": 0.0, "milp": 0.0}
    for r in runs:
        if r.point["run"] in worst:
            worst[r.point["run"]] = max(worst[r.point["run"]], float(r.metrics["time_s"]))
    head = ["instance", "K", "tasks", "greedy"]
    for model in ("CP-SAT", "MILP"):
        head += [f"{model} status", f"{model} makespan", f"{model} bound", f"{model} s"]
    return (
        md_table([*head, "agree"], exact_rows(runs))
        + f"\n\nSlowest: CP-SAT {worst['cpsat']:.2f} s, MILP {worst['milp']:.2f} s "
        f"(threads={threads}, {platform.python_implementation()} "
        f"{platform.python_version()})."
    )
