"""Markdown tables of the report: the per-sweep table and the figure-shaped pivots (the gap
tables are in :mod:`bench.report.gaps`). Cells are ``mean ± 95% CI`` (see
:mod:`bench.report.aggregate`); every table goes through :func:`md_table`."""

from __future__ import annotations

import pandas as pd

from bench.experiments.paper_sweeps import EXTRA, SCHEMES
from bench.report.aggregate import SweepData, select, values
from bench.report.gaps import gap_markdown
from bench.report.markdown import cell, fmt, md_table


def markdown(data: SweepData) -> str:
    """The sweep's table: one row per point, ``mean ± ci95`` per metric, and n."""
    t, keys = data.table, data.keys
    metrics = [m for m in data.sweep.metrics if f"{m}_n" in t and t[f"{m}_n"].sum() > 0]
    head = [*keys, *metrics, "n"]
    rows = []
    for _, r in t.iterrows():
        n = max(int(r[f"{m}_n"]) for m in metrics) if metrics else 0
        cells = [cell(r[k]) for k in keys] + [
            fmt(r[f"{m}_mean"], r[f"{m}_ci95"], int(r[f"{m}_n"])) for m in metrics
        ]
        rows.append([*cells, str(n)])
    lines = [
        f"### {data.sweep.title} ({data.sweep.variant})",
        "",
        f"{status_line(data)}. Cells: mean ± 95% CI half-width over seeds.",
        "",
        md_table(head, rows),
    ]
    pivot = pivot_markdown(data) or gap_markdown(data)
    return "\n".join(lines) + "\n" + (f"\n{pivot}" if pivot else "")


def status_line(data: SweepData) -> str:
    """How many runs are done/failed/planned, their run time and code versions; a run planned
    at two points (Fig. 7's S = 1, K = 60 and Fig. 8's C = 60, K = 60 in one sweep) counts
    once, by its key."""
    r = data.runs.drop_duplicates("key") if "key" in data.runs else data.runs
    done = int((r["status"] == "done").sum()) if len(r) else 0
    failed = int((r["status"] == "failed").sum()) if len(r) else 0
    total = float(r["duration_s"].sum()) if len(r) else 0.0
    versions = sorted(set(r["version"].dropna())) if "version" in r else []
    corrupted = f"; {data.skipped} corrupted stored rows skipped" if data.skipped else ""
    return (
        f"{done} runs done, {failed} failed, of {data.planned} planned; "
        f"{total:.0f} s of run time in all; code version {', '.join(versions) or '?'}{corrupted}"
    )


_PIVOTS: dict[str, tuple[str, str]] = {  # figure -> (row column, column column) of makespan
    "fig5": ("K", "scheme"),
    "fig6": ("D", "scheme"),
    "fig7": ("S", "K"),
    "fig8": ("C", "K"),
}


def pivot_markdown(data: SweepData, metric: str = "makespan") -> str:
    """Mean ``metric`` (± 95% CI) laid out like the figure: rows x columns; '' if n/a. Rows of
    a variant beside the grid (point key ``extra``) follow as their own tables."""
    if data.sweep.figure not in _PIVOTS or not len(data.table):
        return ""
    rcol, ccol = _PIVOTS[data.sweep.figure]
    t = data.table
    if rcol not in t or ccol not in t or f"{metric}_mean" not in t:
        return ""
    main = main_rows(t)
    lines = [_pivot(main[main[rcol].notna()], rcol, ccol, metric, data.sweep.figure)]
    if data.sweep.figure == "fig6":  # the D-independent references
        for ref in ("local", "comm ideal", "comm silent"):
            sel = select(main, scheme=ref)
            if len(sel):
                v = _fmt_first(sel, metric)
                lines.append(f"\nReference without a channel: {ref} = {v}.")
    for label in values(t[t[EXTRA].notna()], EXTRA) if EXTRA in t else []:
        sub = select(t, **{EXTRA: label})
        lines += [f"\nVariant {label}:", _pivot(sub, rcol, ccol, metric, data.sweep.figure)]
    return "\n".join(lines) + "\n"


def main_rows(t: pd.DataFrame) -> pd.DataFrame:
    """The rows of the figure's own grid (not a variant beside it)."""
    return t[t[EXTRA].isna()] if EXTRA in t else t


def _pivot(t: pd.DataFrame, rcol: str, ccol: str, metric: str, figure: str) -> str:
    rows, cols = values(t, rcol), values(t, ccol)
    if figure == "fig5":
        cols = [c for c in SCHEMES if c in cols] + [c for c in cols if c not in SCHEMES]
    body = []
    for r in rows:
        cells = []
        for c in cols:
            sel = select(t, **{rcol: r, ccol: c})
            cells.append(_fmt_first(sel, metric) if len(sel) else "-")
        body.append([cell(r), *cells])
    return "\n".join(
        [
            f"{metric} (mean ± 95% CI over seeds), {rcol} down, {ccol} across:",
            "",
            md_table([f"{rcol} \\ {ccol}", *map(cell, cols)], body),
        ]
    )


def _fmt_first(sel: pd.DataFrame, metric: str) -> str:
    """``fmt`` of the first selected row's ``metric``."""
    r = sel.iloc[0]
    return fmt(r[f"{metric}_mean"], r[f"{metric}_ci95"], int(r[f"{metric}_n"]))
