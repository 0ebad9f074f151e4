"""SA/LNS quality on the shipped instance sets against their best known makespans.

    agvbench table sa-sets --sets small,medium --seeds 0:9 --workers 2

For every instance of each set (``instances/sets/<set>``): ``solve_sa`` with the default
``SAParams(time_limit=60)`` (what ``agvbench solve --method sa`` runs, with a limit that
does not bind) once per SA seed, and the gap of each run to ``best_makespan`` of the set's
``references.json``. Per instance: the runs, the median and worst gap, the slowest run (CPU
seconds of the worker, so other jobs on the machine do not inflate it); per set: the median
and the largest gap over all runs, and how many runs are above 5%.
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from bench.experiments.runs import ROOT
from bench.references import load_references
from bench.report.tables import md_table
from heuristics.sa import SAParams, solve_sa
from instances.errors import InputError
from instances.io import load_instance

SETS = ROOT / "instances" / "sets"
BOUND = 5.0  # % : the bound on every run's gap


def references(name: str) -> dict[str, int]:
    """``instance name -> best_makespan`` of a shipped set."""
    refs = load_references(SETS / name)
    if not refs:
        raise InputError(f"no references.json for set {name!r} ({SETS / name})", field="--sets")
    return {n: int(e["best_makespan"]) for n, e in refs.items()}


Run = tuple[str, int, int, float]  # instance, SA seed, makespan, CPU seconds


def _run(job: tuple[str, str, int]) -> Run:
    set_name, inst_name, seed = job
    inst = load_instance(SETS / set_name / f"{inst_name}.json")
    cpu = time.process_time()
    res = solve_sa(inst, SAParams(time_limit=60.0), np.random.default_rng(seed))
    assert res.makespan is not None
    return inst_name, seed, res.makespan, time.process_time() - cpu


def set_rows(set_name: str, seeds: Sequence[int], workers: int) -> list[str]:
    """Run SA on every instance of one set with each seed: its markdown table and summary."""
    refs = references(set_name)
    jobs = [(set_name, n, s) for n in refs for s in seeds]
    with ProcessPoolExecutor(max_workers=workers) as pool:
        done = list(pool.map(_run, jobs, chunksize=1))
    return rows_markdown(set_name, refs, done)


def rows_markdown(set_name: str, refs: dict[str, int], done: Sequence[Run]) -> list[str]:
    """Per instance (in ``refs`` order) its runs by seed and gaps; then the set's summary."""
    seeds = sorted({r[1] for r in done})
    head = (
        "instance",
        "best known",
        f"SA, seeds {seeds[0]}-{seeds[-1]}",
        "median gap",
        "worst gap",
        "slowest CPU s",
    )
    rows: list[list[str]] = []
    gaps: list[float] = []
    for name, best in refs.items():
        mine = sorted((r for r in done if r[0] == name), key=lambda r: r[1])
        g = [100.0 * (r[2] - best) / best for r in mine]
        gaps += g
        runs = " ".join(str(r[2]) for r in mine)
        slowest = max(r[3] for r in mine)
        rows.append(
            [
                name,
                str(best),
                runs,
                f"{statistics.median(g):.1f}%",
                f"{max(g):.1f}%",
                f"{slowest:.2f}",
            ]
        )
    over = sum(1 for g in gaps if g > BOUND)
    below = sum(1 for g in gaps if g < 0)
    return [
        md_table(head, rows),
        "",
        f"**{set_name}**: {len(gaps)} runs; median gap {statistics.median(gaps):.2f}% "
        f"(goal <= 1%), largest {max(gaps):.1f}% (goal <= {BOUND:g}%); {over} runs above "
        f"{BOUND:g}%; {below} runs below the best known.",
    ]


def sa_sets_tables(sets: Sequence[str], seeds: Sequence[int], workers: int) -> str:
    out: list[str] = []
    for name in sets:
        out += [f"### Set `{name}`", "", *set_rows(name, seeds, workers), ""]
    return "\n".join(out)
