"""Does SA/LNS task assignment pay on the floor? Paired SA-vs-greedy comm episodes.

``agvbench table sa-floor --agents 20,40,60,100 --seeds 0:9 --csv results/sa_floor.csv``

For each K and seed: the paper-preset instance of that seed, one comm episode with
``mrta=sa`` and one with ``mrta=greedy``, same episode seed (so the same reception trace and
recovery jitter streams). The paired difference of simulated makespans, in % of greedy's, is
summarised per K with a 95% t confidence interval; the episodes' wall times are recorded too.
"""

from __future__ import annotations

import csv
import math
import statistics
import sys
from pathlib import Path
from typing import cast

import numpy as np

from bench.compose import simulate
from bench.experiments.runs import excess
from bench.report.aggregate import ci95
from bench.report.tables import md_table
from instances.generate import config_for, generate
from instances.writers import atomic_path
from sim.config import SimConfig

Row = dict[str, float]  # K, seed, makespans and wall seconds of one pair


def episode_rows(agents: list[int], seeds: list[int]) -> list[Row]:
    rows: list[Row] = []
    for k in agents:
        for seed in seeds:
            inst = generate(config_for("paper", agents=k, seed=seed))
            row: Row = {"agents": k, "seed": seed}
            for mrta in ("greedy", "sa"):
                m = simulate(inst, SimConfig(scheme="comm", mrta=mrta), seed).metrics
                row[f"{mrta}_makespan"] = m["makespan"]
                row[f"{mrta}_s"] = m["runtime_s"]
            rows.append(row)
            print(row, file=sys.stderr, flush=True)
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
