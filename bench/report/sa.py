"""SA/LNS quality and speed: gap to the CP-SAT optimum on small instances, and the paper preset.

    agvbench table sa                          # small set K in {2,3}, 12 tasks, + paper K=60
    agvbench table sa --extra-seeds 2:7 --sa-seeds 5 -o table.md

Small part: every 12-task instance with K in {2, 3} of the shipped small set (``--set-dir``),
plus instances generated with ``config_for("small", agents=K, lines=6, seed=s)`` for the
``--extra-seeds``. CP-SAT proves the optimum; SA runs once per seed (``--sa-seeds``) with:
``default`` (``SAParams()``, what ``agvbench solve --method sa`` does: on these 12-task
instances the exact models' plan space, explicit station orders and resupply visits, with
2 moves per temperature and 2 cooling schedules), ``fcfs`` (the same effort in the heuristic space:
first-come-first-served stations, resupply only when needed, what the simulator executes
online) and ``paper x1`` (exact space, the paper's single schedule of 919 moves).
Gap = (median SA - optimum) / optimum.
Paper part: one full cooling schedule on the paper preset (240 tasks) per seed against greedy.
"""

from __future__ import annotations

import json
import platform
import statistics
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from bench.experiments.runs import ROOT
from bench.report.tables import md_table
from heuristics.sa import SAParams, solve_sa
from instances.generate import config_for, generate
from instances.greedy import solve_greedy
from instances.io import load_instance
from instances.model import Instance
from models.cpsat import solve_cpsat
from models.params import budgeted

SMALL = ROOT / "instances" / "sets" / "small"
FCFS: dict[str, bool | int] = {"station_orders": False, "early_resupply": False}
SPACES: dict[str, dict[str, bool | int]] = {
    "default": {},
    "fcfs": FCFS,
    "paper x1": {"station_orders": True, "early_resupply": True, "steps": 1, "restarts": 1},
}


def _small_instances(set_dir: Path, extra: list[int]) -> list[Instance]:
    out: list[Instance] = []
    shipped: set[tuple[int, int]] = set()
    manifest = set_dir / "manifest.json"
    if manifest.exists():
        for e in json.loads(manifest.read_text())["files"]:
            if e["tasks"] == 12 and e["agents"] in (2, 3):
                out.append(load_instance(set_dir / e["file"]))
                shipped.add((e["agents"], e["seed"]))
    for seed in extra:
        for k in (2, 3):
            if (k, seed) not in shipped:
                out.append(generate(config_for("small", agents=k, lines=6, seed=seed)))
    return sorted(out, key=lambda i: (i.n_agents, i.name))


def _gap(value: float, opt: float) -> float:
    return 100.0 * (value - opt) / opt


def small_table(
    instances: list[Instance],
    sa_seeds: int,
    limit: float,
    alpha: float = 0.995,
    first_seed: int = 0,
) -> list[str]:
    head = ["instance", "K", "optimum (CP-SAT)", "greedy"]
    for name in SPACES:
        head += [f"SA {name} (median)", f"gap {name}", f"max s {name}"]
    rows: list[list[object]] = []
    gaps: dict[str, list[float]] = {n: [] for n in SPACES}
    times: dict[str, list[float]] = {n: [] for n in SPACES}
    for inst in instances:
        opt = solve_cpsat(inst, budgeted(limit))
        greedy = solve_greedy(inst).makespan
        proven = opt.status == "optimal" and opt.makespan is not None
        label = f"{opt.makespan}" if proven else f"{opt.makespan} ({opt.status})"
        row: list[object] = [inst.name, inst.n_agents, label, greedy]
        for name, kw in SPACES.items():
            params = SAParams(alpha=alpha, time_limit=60.0, **kw)
            seeds = range(first_seed, first_seed + sa_seeds)
            runs = [solve_sa(inst, params, np.random.default_rng(s)) for s in seeds]
            med = statistics.median(r.cost() for r in runs)
            slowest = max(r.runtime_s for r in runs)
            times[name].append(slowest)
            if proven and opt.makespan:
                gap = _gap(med, opt.makespan)
                gaps[name].append(gap)
                row += [f"{med:g}", f"{gap:.1f}%", f"{slowest:.2f}"]
            else:
                row += [f"{med:g}", "-", f"{slowest:.2f}"]
        rows.append(row)
    lines = [md_table(head, rows), ""]
    for name in SPACES:
        g = gaps[name]
        if g:
            lines.append(
                f"- **{name}**: median gap {statistics.median(g):.1f}%, largest "
                f"{max(g):.1f}% over {len(g)} proven instances; slowest run "
                f"{max(times[name]):.2f} s."
            )
    return lines


def paper_table(seeds: list[int], agents: int) -> list[str]:
    rows = []
    for seed in seeds:
        inst = generate(config_for("paper", agents=agents, seed=seed))
        greedy = solve_greedy(inst).makespan
        res = solve_sa(inst, SAParams(time_limit=60.0), np.random.default_rng(seed))
        assert res.makespan is not None and greedy is not None
        gain = f"{100 * (greedy - res.makespan) / greedy:.1f}%"
        rows.append(
            [inst.name, greedy, res.makespan, gain, res.stats.iterations, f"{res.runtime_s:.2f}"]
        )
    head = ["instance", "greedy", "SA (fcfs)", "improvement", "iterations", "s"]
    return [md_table(head, rows)]


def sa_tables(
    set_dir: Path = SMALL,
    extra_seeds: Sequence[int] = range(2, 6),
    sa_seeds: int = 5,
    first_seed: int = 0,
    alpha: float = 0.995,
    cpsat_limit: float = 30.0,
    paper_seeds: Sequence[int] = range(3),
    paper_agents: int = 60,
) -> str:
    """The small-instance table (gaps to the CP-SAT optimum) and, if ``paper_seeds``, the
    paper-preset table, as markdown."""
    lines = [f"Machine: {platform.machine()}, Python {platform.python_version()}.", ""]
    small = _small_instances(set_dir, list(extra_seeds))
    lines += small_table(small, sa_seeds, cpsat_limit, alpha, first_seed)
    if paper_seeds:
        lines += ["", *paper_table(list(paper_seeds), paper_agents)]
    return "\n".join(lines) + "\n"
