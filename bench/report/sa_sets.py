"""SA/LNS quality on the shipped instance sets against their best known makespans.

    agvbench table sa-sets --sets small,medium --seeds 0:9 --workers 2

For every instance of each set (``instances/sets/<set>``): the ``sa`` method with the default
``SAParams(time_limit=60)`` (what ``agvbench solve --method sa`` runs, with a limit that
does not bind) once per SA seed (:func:`bench.experiments.table_sweeps.sa_sets_sweep`'s runs,
read back from the store), and the gap of each run to ``best_makespan`` of the set's
``references.json``. Per instance: the runs, the median and worst gap, the slowest run (CPU
seconds of the worker, so other jobs on the machine do not inflate it); per set: the median
and the largest gap over all runs, and how many runs are above 5%.
"""

from __future__ import annotations

import statistics
from collections.abc import Sequence

from bench.report.stored import StoredRun
from bench.report.tables import md_table

BOUND = 5.0  # % : the bound on every run's gap
Run = tuple[str, int, int, float]  # instance, SA seed, makespan, CPU seconds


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


def sa_sets_tables(runs: Sequence[StoredRun]) -> str:
    """Per set (in the sweep's order) its table and summary, from the stored runs: the point
    carries the set, the instance and its best known makespan."""
    refs: dict[str, dict[str, int]] = {}
    done: dict[str, list[Run]] = {}
    for r in runs:
        name, inst = r.point["set"], r.point["instance"]
        refs.setdefault(name, {})[inst] = int(r.point["best"])
        run = (inst, r.seed, int(r.metrics["makespan"]), float(r.metrics["cpu_s"]))
        done.setdefault(name, []).append(run)
    out: list[str] = []
    for name in refs:
        out += [f"### Set `{name}`", "", *rows_markdown(name, refs[name], done[name]), ""]
    return "\n".join(out)
