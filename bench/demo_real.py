"""The main job on a small default: the quick ``gap`` table and a quick Fig. 5, in minutes.

``run_demo()`` runs both quick sweeps into ``results/demo.sqlite`` (finished runs are kept, so a
second call only reports), writes the report into ``results/demo/`` and prints the two tables
and the paths of the PNGs.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any

import pandas as pd
from rich.console import Console
from rich.table import Table

DEMO_DB = Path("results") / "demo.sqlite"
DEMO_OUT = Path("results") / "demo"


def _cell(row: pd.Series, metric: str, pct: bool = False) -> str:
    mean = row.get(f"{metric}_mean", math.nan)
    if mean is None or (isinstance(mean, float) and math.isnan(mean)):
        return "-"
    if pct:
        return f"{100 * mean:.1f}%"
    from bench.report import fmt

    return fmt(float(mean), float(row.get(f"{metric}_ci95", 0.0)), int(row.get(f"{metric}_n", 0)))


def _table(title: str, table: pd.DataFrame, cols: list[tuple[str, str, bool]]) -> Table:
    t = Table(title=title)
    t.add_column("instance")
    for head, _, _ in cols:
        t.add_column(head, justify="right")
    for _, row in table.iterrows():
        name = str(row["instance"]).removeprefix("small-")
        t.add_row(name, *(_cell(row, m, pct) for _, m, pct in cols))
    return t


def gap_tables(table: pd.DataFrame) -> list[Table]:
    """Per instance: the optimum and solve times; then heuristic gaps and simulated makespans."""
    exact = [
        ("tasks", "n_tasks", False),
        ("W* CP-SAT", "cpsat_makespan", False),
        ("CP-SAT s", "cpsat_time_s", False),
        ("W* MILP", "milp_makespan", False),
        ("MILP s", "milp_time_s", False),
    ]
    heur = [
        ("greedy", "greedy_gap", True),
        ("SA/LNS", "sa_gap", True),
        ("uncontrolled", "sim_uncontrolled_makespan", False),
        ("local", "sim_local_makespan", False),
        ("comm", "sim_comm_makespan", False),
        ("comm, exact plan", "sim_comm_exact_makespan", False),
    ]
    return [
        _table("Gap (quick), exact models: optimum W* (slots) and solve time", table, exact),
        _table("Gap (quick): estimated gap to W*, then simulated makespans (SA + A*)", table, heur),
    ]


def fig5_table(table: pd.DataFrame) -> Table:
    """Makespan (mean ± 95% CI) by K (rows) and scheme (columns)."""
    from bench.sweeps import SCHEMES

    present = set(table["scheme"])
    schemes = [s for s in SCHEMES if s in present] + sorted(present - set(SCHEMES))
    t = Table(title="Fig. 5 (quick): simulated makespan vs K")
    t.add_column("K", justify="right")
    for s in schemes:
        t.add_column(str(s), justify="right")
    for k in sorted(set(table["K"]), key=float):
        cells = []
        for s in schemes:
            sel = table[(table["K"] == k) & (table["scheme"] == s)]
            cells.append(_cell(sel.iloc[0], "makespan") if len(sel) else "-")
        t.add_row(f"{float(k):g}", *cells)
    return t


def run_demo(db: Path = DEMO_DB, out: Path = DEMO_OUT, workers: int | None = None) -> None:
    """Run the quick ``gap`` and ``fig5`` sweeps, print their tables and the PNG paths."""
    from bench.report import sweep_data, write_report
    from bench.runner import run_sweep
    from bench.store import Store
    from bench.sweeps import get_sweep

    console = Console()
    n = workers or os.cpu_count() or 1
    with Store(db) as store:
        summaries: dict[str, Any] = {}
        for name in ("gap", "fig5"):
            console.print(f"[bold]{name}[/] (quick) on {n} worker(s) ...")
            summaries[name] = run_sweep(get_sweep(name, quick=True), store, workers=n)
        files = write_report(store, out, sweeps=["gap", "fig5"])
        for name, make in (("gap", gap_tables), ("fig5", lambda t: [fig5_table(t)])):
            data = sweep_data(store, name)
            if data is not None and len(data.table):
                for table in make(data.table):
                    console.print(table)
            s = summaries[name]
            console.print(
                f"{name}: {s.done}/{s.planned} runs done ({s.new} new, {s.failed} "
                f"failed) in {s.elapsed_s:.1f} s"
            )
    for p in files.png:
        console.print(f"figure: {p}")
    console.print(f"tables: {', '.join(str(p) for p in files.markdown)}; results store: {db}")
