"""Console (rich) tables of the quick ``gap`` and ``fig5`` sweeps, printed by ``agvbench demo``."""

from __future__ import annotations

import math

import pandas as pd
from rich.table import Table

from bench.report.tables import fmt


def _cell(row: pd.Series, metric: str, pct: bool = False) -> str:
    mean = row.get(f"{metric}_mean", math.nan)
    if mean is None or (isinstance(mean, float) and math.isnan(mean)):
        return "-"
    if pct:
        return f"{100 * mean:.1f}%"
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
    from bench.experiments.paper_sweeps import SCHEMES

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
