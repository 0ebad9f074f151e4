"""Aggregation of a sweep's stored runs into one row per grid point.

Aggregation is over seeds at each grid point: mean and the half-width of the 95% confidence
interval of the mean, ``ci95 = t_{0.975, n-1} * s / sqrt(n)`` (Student t, sample standard
deviation ``s``; 0 when n = 1). Only runs with status ``done`` enter; ``n`` says how many.
Each sweep is reported from the variant (``quick`` or ``full``) planned most recently.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd
from scipy import stats

from bench.experiments.store import Store
from bench.experiments.sweeps import SWEEPS, Sweep, for_variant

# Point columns averaged away (the gap sweep's exact and heuristic stages share a row).
_COLLAPSE = {"stage"}


def ci95(values: np.ndarray) -> float:
    """Half-width of the 95% CI of the mean (0 for fewer than 2 values)."""
    v = values[~np.isnan(values)]
    if len(v) < 2:
        return 0.0
    return float(stats.t.ppf(0.975, len(v) - 1)) * float(np.std(v, ddof=1)) / math.sqrt(len(v))


@dataclass
class SweepData:
    sweep: Sweep
    runs: pd.DataFrame  # one row per (point, seed): point columns, seed, status, metrics
    table: pd.DataFrame  # one row per point: <m>_mean, <m>_ci95, <m>_n
    keys: list[str]  # the point columns of ``table``
    planned: int


def load_runs(store: Store, name: str, variant: str) -> pd.DataFrame:
    rows = []
    for point, run in store.sweep_rows(name, variant):
        metrics = {k: _num(v) for k, v in run.metrics.items() if k not in point}
        rows.append(
            {
                **metrics,
                **point,
                "seed": run.seed,
                "status": run.status,
                "duration_s": run.duration_s,
                "version": run.version,
                "error": (run.error or "").split("\n")[0],
            }
        )
    return pd.DataFrame(rows)


def _num(v: Any) -> Any:
    if v is None:
        return np.nan
    if isinstance(v, bool):
        return float(v)
    return v


def aggregate(runs: pd.DataFrame, keys: list[str], metrics: list[str]) -> pd.DataFrame:
    """Mean, 95% CI half-width and count of each metric at each point (done runs only)."""
    done = runs[runs["status"] == "done"] if len(runs) else runs
    out = []
    for point, grp in done.groupby(keys, sort=False, dropna=False) if keys else [((), done)]:
        point = point if isinstance(point, tuple) else (point,)
        row: dict[str, Any] = dict(zip(keys, point, strict=True))
        for m in metrics:
            vals = (
                pd.to_numeric(grp[m], errors="coerce").to_numpy(float) if m in grp else np.array([])
            )
            vals = vals[~np.isnan(vals)]
            row[f"{m}_mean"] = float(vals.mean()) if len(vals) else np.nan
            row[f"{m}_ci95"] = ci95(vals)
            row[f"{m}_n"] = len(vals)
        out.append(row)
    table = pd.DataFrame(out)
    return _sorted(table, keys) if len(table) else table


def _sorted(df: pd.DataFrame, keys: list[str]) -> pd.DataFrame:
    def order(col: pd.Series) -> pd.Series:
        num = pd.to_numeric(col, errors="coerce")
        if (num.notna() | col.isna()).all():  # numeric, with missing values sorted last
            return num.fillna(np.inf)
        return col.astype(str)

    return df.sort_values(keys, key=order, kind="stable").reset_index(drop=True) if keys else df


def sweep_data(store: Store, name: str) -> SweepData | None:
    variant = store.latest_variant(name)
    if variant is None:
        return None
    sweep = for_variant(name, variant) if name in SWEEPS else None
    if sweep is None:
        return None
    runs = load_runs(store, name, variant)
    keys = [k for k in _point_keys(sweep) if k in runs.columns]
    metrics = list(sweep.metrics)
    table = aggregate(runs, keys, metrics) if len(runs) else pd.DataFrame()
    return SweepData(sweep, runs, table, keys, store.planned(name, variant))


def _point_keys(sweep: Sweep) -> list[str]:
    keys: list[str] = []
    for b in sweep.blocks:
        for k in [*b.point, *(a.name for a in b.axes)]:
            if k not in keys and k not in _COLLAPSE:
                keys.append(k)
    return keys


def select(t: pd.DataFrame, **where: Any) -> pd.DataFrame:
    """Rows of ``t`` whose columns equal ``where`` (compared as text; empty if a column is
    missing)."""
    for k, v in where.items():
        if k not in t:
            return t.iloc[0:0]
        t = t[t[k].astype(str) == str(v)]
    return t


def values(t: pd.DataFrame, col: str) -> list[Any]:
    """Distinct values of ``col`` in order, numerically sorted when they are numbers."""
    vals = list(dict.fromkeys(t[col].tolist())) if col in t else []
    try:
        return sorted(vals, key=float)
    except (TypeError, ValueError):
        return vals


def mean_at(t: pd.DataFrame, metric: str = "makespan", **where: Any) -> float | None:
    """The ``metric`` mean at the one point ``where`` selects (None if absent or NaN)."""
    sel = select(t, **where)
    if not len(sel) or f"{metric}_mean" not in sel:
        return None
    v = float(sel[f"{metric}_mean"].iloc[0])
    return None if math.isnan(v) else v
