"""Schemes side by side outside the named sweeps: ``agvbench table schemes`` (mean makespan
per K and scheme variant) and ``agvbench table sim-gap`` (small-preset optimum against the
simulated makespans), from the runs of :func:`bench.experiments.table_sweeps.schemes_sweep`
and :func:`~bench.experiments.table_sweeps.sim_gap_sweep` read back from the store."""

from __future__ import annotations

import statistics
from collections.abc import Sequence

from bench.report.stored import StoredRun, by_case
from bench.report.tables import md_table

SCHEMES = ("uncontrolled", "local", "comm")  # bench.experiments.table_sweeps.SCHEMES


def compare(runs: Sequence[StoredRun], variants: Sequence[str]) -> list[dict[str, object]]:
    """One row per (K, seed, variant, in ``variants`` order): the episode's metrics."""
    order = {v: i for i, v in enumerate(variants)}
    rows = []
    for mine in by_case(runs).values():
        for r in sorted(mine, key=lambda r: (r.seed, order[r.point["variant"]])):
            m = {k: v for k, v in r.metrics.items() if k not in ("n_agents", "versions")}
            labels = {"agents": r.point["K"], "seed": r.seed, "variant": r.point["variant"]}
            rows.append({**labels, **m})
    return rows


def gap_rows(runs: Sequence[StoredRun]) -> list[dict[str, object]]:
    """Per seed (K=2): CP-SAT optimum, greedy estimate, and simulated makespans (online
    greedy MRTA, and the optimal plan replayed) under each scheme."""
    rows: list[dict[str, object]] = []
    for mine in by_case(runs).values():
        opt = next(r.metrics for r in mine if r.point["run"] == "replay")
        greedy = next(r.metrics for r in mine if r.point["run"] == "greedy")
        online = {r.point["scheme"]: r.metrics for r in mine if r.point["run"] == "online"}
        row: dict[str, object] = {
            "seed": mine[0].seed,
            "status": opt["status"],
            "optimum": opt["makespan"],
            "greedy_est": greedy["makespan"],
        }
        for scheme in SCHEMES:
            row[f"{scheme}_online"] = online[scheme]["makespan"]
            row[f"{scheme}_replay"] = opt[f"{scheme}_makespan"]
        rows.append(row)
    return rows


def schemes_markdown(rows: list[dict[str, object]], agents: list[int], names: list[str]) -> str:
    """Mean makespan per K (rows) and variant (columns), with failures counted."""
    body = []
    for k in agents:
        cells: list[object] = [k]
        for name in names:
            mine = [r for r in rows if r["agents"] == k and r["variant"] == name]
            ms = [float(r["makespan"]) for r in mine]  # type: ignore[arg-type]
            fails = sum(1 for r in mine if r["failed"])
            cells.append(f"{statistics.mean(ms):.1f}" + (f" ({fails} failed)" if fails else ""))
        body.append(cells)
    return md_table(["K", *names], body)


def rows_markdown(rows: list[dict[str, object]]) -> str:
    """Rows of equal keys as one table."""
    keys = list(rows[0])
    return md_table(keys, [[r[k] for k in keys] for r in rows])
