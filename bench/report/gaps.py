"""The gap sweep's tables: per small-set instance, the optimum and each method's gap to it;
per shipped set, each method's gaps to the set's references (mean per fleet size).

The gaps (docs/benchmarks.md defines each once): ``(W - W*) / W*`` to the optimum W* (the
set's proven reference, or a CP-SAT proof: never an unproven makespan; without one the cell
is the interval between the gaps to best and to bound),
``(W - best_makespan) / best_makespan`` to the best known plan ("vs best") and
``(W - lower_bound) / lower_bound`` to the bound ("vs bound"), all
:func:`bench.experiments.gap_sweep.excess`; the reference's own gap is
``(best_makespan - lower_bound) / best_makespan``, as ``Result.gap``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import pandas as pd

from bench.experiments.gap_sweep import REFERENCE_SETS
from bench.registry import method
from bench.report.aggregate import SweepData
from bench.report.markdown import fmt, md_table
from bench.report.stored import StoredRun, by_case
from instances.errors import InputError

EXACT_COLS = (  # header, metric, kind (n: number, p: percent, w: W* or its interval)
    ("K", "n_agents", "n"),
    ("tasks", "n_tasks", "n"),
    ("W*", "opt_makespan", "w"),
    ("CP-SAT W", "cpsat_makespan", "n"),
    ("CP-SAT s", "cpsat_time_s", "n"),
    ("MILP W", "milp_makespan", "n"),
    ("MILP s", "milp_time_s", "n"),
)
SIM_COLS = (
    ("sim uncontrolled", "sim_uncontrolled_makespan"),
    ("sim local", "sim_local_makespan"),
    ("sim comm", "sim_comm_makespan"),
    ("sim comm, exact plan", "sim_comm_exact_makespan"),
)


def method_title(name: str) -> str:
    """A method's column title from the registry (its name if it cannot be loaded here)."""
    try:
        return method(name, "methods").title
    except InputError:
        return name


def gap_columns(methods: Sequence[str]) -> list[tuple[str, str, str]]:
    """The gap table's columns: the optimum, one gap per compared method, the simulations."""
    return [*EXACT_COLS, *heuristic_columns(methods)]


def heuristic_columns(methods: Sequence[str]) -> list[tuple[str, str, str]]:
    """One gap column per compared method (titled by the registry), then the simulations."""
    gaps = [(f"{method_title(m)} gap", f"{m}_gap", "g") for m in methods]
    return [*gaps, *((h, m, "n") for h, m in SIM_COLS)]


def _num(r: Any, col: str) -> float | None:
    v = r.get(col)
    return None if v is None or (isinstance(v, float) and math.isnan(v)) else float(v)


def _cell(r: Any, m: str, kind: str) -> str:
    """A table cell: W* (or ``[bound, best]`` when unproven), a gap (or the interval
    ``[vs best, vs bound]``), else the mean ± 95% CI."""
    mean, ci, n = r.get(f"{m}_mean"), r.get(f"{m}_ci95", 0.0), int(r.get(f"{m}_n", 0) or 0)
    if kind == "w" and _num(r, f"{m}_mean") is None:
        lo, hi = _num(r, "ref_bound_mean"), _num(r, "ref_best_mean")
        return "-" if lo is None or hi is None else f"[{lo:g}, {hi:g}]"
    if kind == "g" and _num(r, f"{m}_mean") is None:
        base = m.removesuffix("_gap")
        lo, hi = _num(r, f"{base}_gap_best_mean"), _num(r, f"{base}_gap_bound_mean")
        return "-" if lo is None or hi is None else f"[{100 * lo:.1f}%, {100 * hi:.1f}%]"
    if kind == "g" and n:
        return f"{100 * mean:.1f}%" + (f" ± {100 * ci:.1f}" if ci >= 5e-4 else "")
    return fmt(mean, ci, n)


def small_rows(t: pd.DataFrame) -> pd.DataFrame:
    """The rows of the small-set stages (exact, heuristic), not those against a set's
    references (point label ``set``)."""
    return t[t["set"].isna()] if "set" in t else t


def gap_markdown(data: SweepData) -> str:
    """The gap table (optimum and solve times, estimated gaps (W - W*) / W* in %, then the
    simulated makespans; means ± 95% CI over the heuristic seeds) with its summary line, then
    one table per set against its references (:func:`reference_markdown`)."""
    if data.sweep.figure != "gap" or not len(data.table):
        return ""
    t = small_rows(data.table)
    parts = [_optimum_markdown(t, data.sweep.methods)] if len(t) else []
    refs = reference_markdown(data)
    return "\n".join([*parts, *([refs] if refs else [])])


def _optimum_markdown(t: pd.DataFrame, methods: Sequence[str]) -> str:
    cols = gap_columns(methods)
    rows = []
    for _, r in t.iterrows():
        cells = [str(r["instance"]).removeprefix("small-")]
        cells += [_cell(r, m, kind) for _, m, kind in cols]
        rows.append(cells)
    table = md_table(["instance", *(h for h, _, _ in cols)], rows)
    return table + "\n\n" + "; ".join(_summary(t, methods)) + ".\n"


def _summary(t: pd.DataFrame, methods: Sequence[str]) -> list[str]:
    summary = []
    valid = ["cpsat_valid", "milp_valid", *(f"{m}_valid" for m in methods)]
    checked = [(m, t[f"{m}_mean"], t[f"{m}_n"]) for m in valid if f"{m}_mean" in t]
    n_plans = sum(int((mean * n).sum()) for _, mean, n in checked if n.sum() > 0)
    n_all = sum(int(n.sum()) for _, _, n in checked)
    if n_all:
        summary.append(
            f"{n_plans} of {n_all} plans (CP-SAT, MILP, "
            f"{', '.join(map(method_title, methods))}) pass the independent validator"
        )
    for label, m in ((method_title(x), f"{x}_gap") for x in methods):
        if f"{m}_mean" in t and t[f"{m}_n"].sum() > 0:
            v = t[f"{m}_mean"].dropna()
            summary.append(f"{label} gap median {100 * v.median():.1f}%, max {100 * v.max():.1f}%")
    opt = t.get("opt_makespan_mean")
    for label, m in (
        ("uncontrolled", "sim_uncontrolled_makespan"),
        ("local", "sim_local_makespan"),
        ("comm", "sim_comm_makespan"),
        ("comm with the exact plan", "sim_comm_exact_makespan"),
    ):
        if opt is not None and f"{m}_mean" in t and t[f"{m}_n"].sum() > 0:
            ratio = (t[f"{m}_mean"] / opt).dropna()
            summary.append(f"simulated {label} / W* mean {ratio.mean():.2f}")
    return summary


# ---------------------------------------------------------------- against the references
def reference_markdown(data: SweepData) -> str:
    """Per set of the sweep, the by-fleet table of :func:`by_fleet` ('' if none ran)."""
    t = data.table
    if "set" not in t:
        return ""
    parts = []
    means = t.rename(columns=lambda c: c.removesuffix("_mean"))  # one value per instance
    for name in [*REFERENCE_SETS, *sorted(set(t["set"].dropna()) - set(REFERENCE_SETS))]:
        rows = means[means["set"] == name]
        if len(rows):
            table = by_fleet(rows, data.sweep.methods)
            parts.append(f"#### Gaps to the references of the {name} set\n\n{table}\n")
    return "\n".join(parts)


def _pct(x: Any) -> str:
    return "-" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{100 * x:.1f}%"


def by_fleet(frame: pd.DataFrame, methods: Sequence[str]) -> str:
    """One row per (K, tasks): instances, how many references are optimal, the references'
    own gap, then each method's mean gap to best and to bound (columns from the registry).
    ``frame`` has one row per instance: ``n_agents``, ``n_tasks``, ``ref_optimal``,
    ``ref_gap``, ``<method>_gap_best``, ``<method>_gap_bound``."""
    head = ["K", "tasks", "n", "optimal", "(best - bound) / best"]
    for m in methods:
        head += [f"{method_title(m)} vs best", f"{method_title(m)} vs bound"]
    rows = []
    for (k, tasks), g in frame.groupby(["n_agents", "n_tasks"], sort=True):
        cells = [f"{k:g}", f"{tasks:g}", str(len(g)), f"{g['ref_optimal'].sum():g}"]
        cells.append(_pct(g["ref_gap"].mean()))
        for m in methods:
            cells += [_pct(_mean(g, f"{m}_gap_best")), _pct(_mean(g, f"{m}_gap_bound"))]
        rows.append(cells)
    return md_table(head, rows)


def _mean(g: pd.DataFrame, col: str) -> float | None:
    return float(g[col].mean()) if col in g and g[col].notna().any() else None


def reference_gap_tables(runs: Sequence[StoredRun], methods: Sequence[str]) -> str:
    """``agvbench table reference-gaps``: the by-fleet table of each set of the stored runs
    (:func:`bench.experiments.table_sweeps.reference_gap_sweep`: each method once per
    instance with one seed and the full gap sweep's parameters)."""
    parts = []
    for mine in by_case(runs).values():
        frame = pd.DataFrame.from_records([r.metrics for r in mine])
        frame = frame.astype({"ref_optimal": float})
        parts.append(f"### {mine[0].point['set']}\n\n{by_fleet(frame, methods)}\n")
    return "\n".join(parts)
