"""Schemes side by side outside the sweep machinery: ``agvbench table schemes`` (mean
makespan per K and scheme variant) and ``agvbench table sim-gap`` (small-preset optimum
against the simulated makespans)."""

from __future__ import annotations

import statistics

from bench.compose import simulate
from bench.report.tables import md_table
from instances.evaluate import evaluate
from instances.generate import config_for, generate
from instances.greedy import greedy_plan
from models.cpsat import solve_cpsat
from models.params import budgeted
from sim.config import SimConfig

SCHEME_VARIANTS: dict[str, dict[str, object]] = {
    "uncontrolled": {"scheme": "uncontrolled"},
    "local": {"scheme": "local"},
    "comm": {"scheme": "comm"},
    "comm-s0.1": {"scheme": "comm", "sigma": 0.1},
    "comm-s0.3": {"scheme": "comm", "sigma": 0.3},
}


def compare(
    agents: list[int],
    seeds: list[int],
    variants: list[str],
    mrta: str = "greedy",
    preset: str = "paper",
) -> list[dict[str, object]]:
    """One row per (K, seed, variant): the paper preset instance of that seed, simulated."""
    rows: list[dict[str, object]] = []
    for k in agents:
        for seed in seeds:
            inst = generate(config_for(preset, agents=k, seed=seed))  # type: ignore[arg-type]
            for name in variants:
                cfg = SimConfig(mrta=mrta, **SCHEME_VARIANTS[name])
                m = simulate(inst, cfg, seed).metrics
                rows.append({"agents": k, "seed": seed, "variant": name, **m})
    return rows


def gap_rows(seeds: list[int], time_limit: float = 10.0) -> list[dict[str, object]]:
    """Small preset (K=2): CP-SAT optimum, greedy estimate, and simulated makespans (online
    greedy MRTA, and the optimal plan replayed) under each scheme."""
    rows: list[dict[str, object]] = []
    for seed in seeds:
        inst = generate(config_for("small", seed=seed))
        opt = solve_cpsat(inst, budgeted(time_limit))
        row: dict[str, object] = {
            "seed": seed,
            "status": opt.status,
            "optimum": opt.makespan,
            "greedy_est": evaluate(inst, greedy_plan(inst)).makespan,
        }
        for scheme in ("uncontrolled", "local", "comm"):
            cfg = SimConfig(scheme=scheme, mrta="greedy")
            row[f"{scheme}_online"] = simulate(inst, cfg, seed).metrics["makespan"]
            row[f"{scheme}_replay"] = simulate(inst, cfg, seed, plan=opt.plan).metrics["makespan"]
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
