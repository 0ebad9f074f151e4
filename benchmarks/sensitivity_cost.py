"""The sensitivity sweep's planned runs and their cost, estimated from a store of full runs
(docs/results/sweeps.md, "The sensitivity sweep: its points and cost").

    .venv/bin/python -m benchmarks.sensitivity_cost STORE

A planned run's cost is the mean ``runtime_s`` of the stored done runs with its labels
(figure, setting, scheme, extra, K, D, S, C); a point not stored under its setting takes the
default-physics point of the figure sweep times the setting's factor (the median, over the
points stored under both, of the setting's mean over the default's). ``runtime_s`` is an
episode's own wall time (a worker's ``duration_s`` adds 2-4%: the instance and the store
write); the docs give how it compares with CPU time. The store is opened read-only.
"""

from __future__ import annotations

import argparse
import json
import sqlite3
import statistics
from collections import defaultdict
from typing import Any

from bench.experiments.plan import expand
from bench.experiments.sweeps import get_sweep

LABELS = ("scheme", "extra", "K", "D", "S", "C")
Point = tuple[str, str, tuple[str, ...]]  # figure, setting, labels


def _labels(p: dict[str, Any]) -> tuple[str, ...]:
    return tuple(str(p.get(k)) for k in LABELS)


def stored_means(db: str) -> dict[Point, float]:
    """Mean runtime_s per stored point (a figure sweep's own runs: setting 'default')."""
    conn = sqlite3.connect(f"file:{db}?mode=ro", uri=True)
    got: dict[Point, list[float]] = defaultdict(list)
    rows = conn.execute(
        "SELECT m.sweep, m.point, r.metrics FROM members m JOIN runs r ON r.key = m.key "
        "WHERE r.status = 'done'"
    )
    for sweep, point, metrics in rows:
        p, m = json.loads(point), json.loads(metrics or "{}")
        if isinstance(m.get("runtime_s"), int | float):
            fig = str(p.get("figure", sweep))
            got[(fig, str(p.get("setting", "default")), _labels(p))].append(m["runtime_s"])
    conn.close()
    return {k: statistics.mean(v) for k, v in got.items()}


def factors(means: dict[Point, float]) -> dict[str, float]:
    """Per setting: the median ratio of its mean to the default's over shared points."""
    ratios: dict[str, list[float]] = defaultdict(list)
    for (fig, setting, labels), v in means.items():
        base = means.get((fig, "default", labels))
        if setting != "default" and base:
            ratios[setting].append(v / base)
    return {s: statistics.median(r) for s, r in ratios.items()}


def estimate(db: str) -> tuple[int, dict[str, float], dict[str, float], int]:
    """(planned runs, seconds per figure group, seconds per setting, runs without data)."""
    means = stored_means(db)
    fac = factors(means)
    specs = {s.key: s for s in expand(get_sweep("sensitivity"))}  # a shared run counts once
    by_group: dict[str, float] = defaultdict(float)
    by_setting: dict[str, float] = defaultdict(float)
    missing = 0
    for s in specs.values():
        p = s.point
        fig, setting, labels = str(p["figure"]), str(p["setting"]), _labels(p)
        own, base = means.get((fig, setting, labels)), means.get((fig, "default", labels))
        if own is None and (base is None or setting not in fac):
            missing += 1
            continue
        cost = own if own is not None else (base or 0.0) * fac[setting]
        by_group[fig + (f" {p['extra']}" if p.get("extra") else "")] += cost
        by_setting[setting] += cost
    return len(specs), dict(by_group), dict(by_setting), missing


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("store", help="a results store with full runs of fig5-fig8")
    args = ap.parse_args()
    planned, by_group, by_setting, missing = estimate(args.store)
    for name, part in (("group", by_group), ("setting", by_setting)):
        for k, v in sorted(part.items()):
            print(f"{name} {k}: {v / 60:.1f} min")
    total = sum(by_group.values()) / 60
    print(f"planned {planned} runs; {total:.1f} min of runtime_s in all; {missing} without data")


if __name__ == "__main__":
    main()
