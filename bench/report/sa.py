"""SA/LNS quality and speed: gap to the CP-SAT optimum on small instances, and the paper preset.

    agvbench table sa                          # small set K in {2,3}, 12 tasks, + paper K=60
    agvbench table sa --extra-seeds 2:7 --sa-seeds 5 -o table.md

Small part: every 12-task instance with K in {2, 3} of the shipped small set (``--set-dir``),
plus instances generated with ``config_for("small", agents=K, lines=6, seed=s)`` for the
``--extra-seeds``. CP-SAT proves the optimum; SA runs once per seed (``--sa-seeds``) with:
``default`` (``SAParams()``, what ``agvbench solve --method sa`` does: on these 12-task
instances the exact models' plan space, explicit station orders and resupply visits, with
2 moves per temperature and 2 cooling schedules), ``fcfs`` (the same effort in the heuristic space:
first-come-first-served stations, resupply only when needed, what the simulator executes
online) and ``paper x1`` (exact space, the paper's single schedule of 919 moves).
Gap = (median SA - optimum) / optimum.
Paper part: one full cooling schedule on the paper preset (240 tasks) per seed against greedy.

The runs are :func:`bench.experiments.table_sweeps.sa_sweep`'s, read back from the store.
"""

from __future__ import annotations

import platform
import statistics
from collections.abc import Sequence
from typing import Any

from bench.report.stored import StoredRun, by_case
from bench.report.tables import md_table

SPACES = ("default", "fcfs", "paper x1")  # bench.experiments.table_sweeps.SA_SPACES


def _gap(value: float, opt: float) -> float:
    return 100.0 * (value - opt) / opt


def _cost(m: dict[str, Any]) -> float:
    return float("inf") if m["makespan"] is None else float(m["makespan"])


def small_table(cases: list[list[StoredRun]]) -> list[str]:
    head = ["instance", "K", "optimum (CP-SAT)", "greedy"]
    for name in SPACES:
        head += [f"SA {name} (median)", f"gap {name}", f"max s {name}"]
    rows: list[list[object]] = []
    gaps: dict[str, list[float]] = {n: [] for n in SPACES}
    times: dict[str, list[float]] = {n: [] for n in SPACES}
    for mine in cases:
        runs: dict[str, list[dict[str, Any]]] = {}
        for r in mine:
            runs.setdefault(r.point["run"], []).append(r.metrics)
        opt, point = runs["optimum"][0], mine[0].point
        proven = opt["status"] == "optimal" and opt["makespan"] is not None
        label = f"{opt['makespan']}" if proven else f"{opt['makespan']} ({opt['status']})"
        row: list[object] = [point["instance"], point["K"], label, runs["greedy"][0]["makespan"]]
        for name in SPACES:
            med = statistics.median(_cost(m) for m in runs[name])
            slowest = max(float(m["time_s"]) for m in runs[name])
            times[name].append(slowest)
            if proven and opt["makespan"]:
                gap = _gap(med, opt["makespan"])
                gaps[name].append(gap)
                row += [f"{med:g}", f"{gap:.1f}%", f"{slowest:.2f}"]
            else:
                row += [f"{med:g}", "-", f"{slowest:.2f}"]
        rows.append(row)
    lines = [md_table(head, rows), ""]
    for name in SPACES:
        g = gaps[name]
        if g:
            lines.append(
                f"- **{name}**: median gap {statistics.median(g):.1f}%, largest "
                f"{max(g):.1f}% over {len(g)} proven instances; slowest run "
                f"{max(times[name]):.2f} s."
            )
    return lines


def paper_table(cases: list[list[StoredRun]]) -> list[str]:
    rows = []
    for mine in cases:
        m = {r.point["run"]: r.metrics for r in mine}
        greedy, res = m["greedy"]["makespan"], m["sa"]
        gain = f"{100 * (greedy - res['makespan']) / greedy:.1f}%"
        its, secs = res["stat_iterations"], f"{res['time_s']:.2f}"
        rows.append([mine[0].point["instance"], greedy, res["makespan"], gain, its, secs])
    head = ["instance", "greedy", "SA (fcfs)", "improvement", "iterations", "s"]
    return [md_table(head, rows)]


def sa_tables(runs: Sequence[StoredRun]) -> str:
    """The small-instance table (gaps to the CP-SAT optimum) and, if the sweep had paper
    seeds, the paper-preset table, as markdown."""
    lines = [f"Machine: {platform.machine()}, Python {platform.python_version()}.", ""]
    cases = list(by_case(runs).values())
    lines += small_table([c for c in cases if c[0].point["part"] == "small"])
    paper = [c for c in cases if c[0].point["part"] == "paper"]
    if paper:
        lines += ["", *paper_table(paper)]
    return "\n".join(lines) + "\n"
