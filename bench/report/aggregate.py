"""Aggregation of a sweep's stored runs into one row per grid point.

Aggregation is over seeds at each grid point: mean and the half-width of the 95% confidence
interval of the mean, ``ci95 = t_{0.975, n-1} * s / sqrt(n)`` (Student t, sample standard
deviation ``s``; 0 when n = 1). Only runs with status ``done`` enter; ``n`` says how many.
Each sweep is reported from the variant (``quick`` or ``full``) planned most recently.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from bench.experiments.plan import Sweep, sweep_from_json
from bench.experiments.store import Store
from bench.experiments.sweeps import SWEEPS, for_variant

# Point columns averaged away (the gap sweep's exact and heuristic stages share a row).
_COLLAPSE = {"stage"}


def ci95(values: np.ndarray) -> float:
    """Half-width of the 95% CI of the mean (0 for fewer than 2 values)."""
    v = values[~np.isnan(values)]
    if len(v) < 2:
        return 0.0
    from scipy import stats  # 0.9 s to import: only when a report aggregates, not per CLI start

    return float(stats.t.ppf(0.975, len(v) - 1)) * float(np.std(v, ddof=1)) / math.sqrt(len(v))


@dataclass
class SweepData:
    sweep: Sweep
    runs: pd.DataFrame  # one row per (point, seed): point columns, seed, status, metrics, key
    table: pd.DataFrame  # one row per point: <m>_mean, <m>_ci95, <m>_n
    keys: list[str]  # the point columns of ``table``
    planned: int
    skipped: int = 0  # stored rows left out: their metrics or point is not a JSON object


def load_runs(
    store: Store, name: str, variant: str, numeric: tuple[str, ...] = ()
) -> tuple[pd.DataFrame, int]:
    """One row per stored run (point columns, seed, status, metrics), read a chunk at a time
    into columnar frames, and the number of corrupted rows skipped: metrics or point that is
    not a JSON object, a finished run without metrics, or one of the sweep's ``numeric``
    that is neither a finite number nor null (NaN, 1e999, "abc")."""
    frames: list[pd.DataFrame] = []
    points: dict[str, dict[str, Any] | None] = {}  # each distinct point parsed once
    skipped = 0
    wanted = numeric
    for chunk in store.sweep_chunks(name, variant):
        records = []
        for point_text, seed, status, metrics_text, error, version, duration, key in chunk:
            if point_text not in points:
                points[point_text] = _json_object(point_text)
            point = points[point_text]
            metrics = _json_object(metrics_text or ("null" if status == "done" else "{}"))
            if point is None or metrics is None or not _numbers(metrics, wanted):
                skipped += 1
                continue
            records.append(
                {
                    **{k: _num(v) for k, v in metrics.items() if k not in point},
                    **point,
                    "seed": seed,
                    "status": status,
                    "duration_s": duration,
                    "version": version,
                    "error": error or "",
                    "key": key,
                }
            )
        if records:
            frames.append(pd.DataFrame.from_records(records))
    runs = pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()
    return runs, skipped


def _json_object(text: str) -> dict[str, Any] | None:
    try:
        value = json.loads(text)
    except (json.JSONDecodeError, TypeError):
        return None
    return value if isinstance(value, dict) else None


def _numbers(metrics: dict[str, Any], wanted: tuple[str, ...]) -> bool:
    """Whether each of ``wanted`` in ``metrics`` is null or a finite number."""
    for m in wanted:
        v = metrics.get(m)
        if v is None or isinstance(v, bool):
            continue
        if not isinstance(v, int | float) or not math.isfinite(v):
            return False
    return True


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
    sweep = for_variant(name, variant) if name in SWEEPS else stored_sweep(store, name, variant)
    if sweep is None:
        return None
    runs, skipped = load_runs(store, name, variant, tuple(sweep.metrics))
    keys = [k for k in _point_keys(sweep) if k in runs.columns]
    metrics = list(sweep.metrics)
    table = aggregate(runs, keys, metrics) if len(runs) else pd.DataFrame()
    return SweepData(sweep, runs, table, keys, store.planned(name, variant), skipped)


def stored_sweep(store: Store, name: str, variant: str) -> Sweep | None:
    """An experiment file's sweep as the store keeps it (None: not stored)."""
    data = store.definition(name, variant)
    return None if data is None else sweep_from_json(data)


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
