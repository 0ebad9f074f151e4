"""Does SA/LNS task assignment pay on the floor? Paired SA-vs-greedy comm episodes.

``agvbench table sa-floor --agents 20,40,60,100 --seeds 0:9 --csv results/sa_floor.csv``

For each K and seed: the paper-preset instance of that seed, one comm episode with
``mrta=sa`` and one with ``mrta=greedy``, same episode seed (so the same reception trace and
recovery jitter streams): the runs of :func:`bench.experiments.table_sweeps.sa_floor_sweep`,
read back from the store. The paired difference of simulated makespans, in % of greedy's, is
summarised per K with a 95% t confidence interval; the episodes' wall times are recorded too.
"""

from __future__ import annotations

import csv
import math
import statistics
from collections.abc import Sequence
from pathlib import Path
from typing import cast

import numpy as np

from bench.experiments.gap_sweep import excess
from bench.report.aggregate import ci95
from bench.report.stored import StoredRun, by_case
from bench.report.tables import md_table
from instances.writers import atomic_path

Row = dict[str, float]  # K, seed, makespans and wall seconds of one pair
COLUMNS = ("agents", "seed", "greedy_makespan", "greedy_s", "sa_makespan", "sa_s")


def episode_rows(runs: Sequence[StoredRun]) -> list[Row]:
    """One row per (K, seed): both episodes' makespans and wall seconds."""
    rows: list[Row] = []
    for mine in by_case(runs).values():
        pairs: dict[int, Row] = {}
        for r in mine:
            row = pairs.setdefault(r.seed, {"agents": r.point["K"], "seed": r.seed})
            row[f"{r.point['mrta']}_makespan"] = r.metrics["makespan"]
            row[f"{r.point['mrta']}_s"] = r.metrics["runtime_s"]
        rows += [{k: row[k] for k in COLUMNS} for _, row in sorted(pairs.items())]
    return rows


def summary(rows: list[Row]) -> str:
    head = ["K", "pairs", "SA better / tie / worse", "mean diff (SA - greedy)", "95% CI"]
    head += ["median", "wall SA / greedy"]
    table: list[list[object]] = []
    for k in sorted({int(r["agents"]) for r in rows}):
        mine = [r for r in rows if r["agents"] == k]
        diffs = [100.0 * cast(float, excess(r["sa_makespan"], r["greedy_makespan"])) for r in mine]
        n = len(diffs)
        mean = statistics.fmean(diffs)
        half = ci95(np.asarray(diffs)) if n > 1 else math.inf
        better = sum(d < 0 for d in diffs)
        tie = sum(d == 0 for d in diffs)
        wall = sum(float(r["sa_s"]) for r in mine) / sum(float(r["greedy_s"]) for r in mine)
        ci = f"[{mean - half:+.2f}%, {mean + half:+.2f}%]"
        counts = f"{better} / {tie} / {n - better - tie}"
        median = f"{statistics.median(diffs):+.2f}%"
        table.append([k, n, counts, f"{mean:+.2f}%", ci, median, f"{wall:.2f}"])
    return md_table(head, table)


def write_csv(rows: list[Row], path: Path) -> None:
    with atomic_path(path) as tmp, tmp.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
