"""Console (rich) tables of the quick ``gap`` and ``fig5`` sweeps, printed by ``agvbench demo``."""

from __future__ import annotations

import math
from collections.abc import Sequence

import pandas as pd
from rich.table import Table

from bench.experiments.gap_sweep import GAP_METHODS
from bench.experiments.paper_sweeps import SCHEMES
from bench.report.gaps import EXACT_COLS, heuristic_columns, small_rows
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


def gap_tables(table: pd.DataFrame, methods: Sequence[str] = GAP_METHODS) -> list[Table]:
    """Per small-set instance: the optimum and solve times; then each method's gap (columns
    from the registry, as in the markdown report) and the simulated makespans (SA + A*)."""
    exact = [(head, m, False) for head, m, _ in EXACT_COLS if m != "n_agents"]
    heur = [(head, m, kind == "p") for head, m, kind in heuristic_columns(methods)]
    rows = small_rows(table)
    return [
        _table("Gap (quick), exact models: optimum W* (slots) and solve time", rows, exact),
        _table("Gap (quick): estimated gap to W*, then simulated makespans (SA + A*)", rows, heur),
    ]


def fig5_table(table: pd.DataFrame) -> Table:
    """Makespan (mean ± 95% CI) by K (rows) and scheme (columns)."""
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
