"""Gap tables against the reference files (docs/benchmarks.md, "Gaps against the references").

For every instance of a set with ``references.json``, greedy and SA/LNS (defaults, seed 0)
against the reference, with the two gaps defined once in docs/benchmarks.md:

    gap to best  = (W - best_makespan) / best_makespan
    gap to bound = (W - lower_bound) / lower_bound

    python -m bench.reference_gaps --set small medium paper -o gaps.md
"""

from __future__ import annotations

import argparse
import statistics
import sys
from pathlib import Path
from typing import Any

import numpy as np

from bench.references import load_references
from instances.build_sets import SETS_DIR
from instances.io import load_instance


def gap(value: int | None, ref: int | None) -> float | None:
    if value is None or ref is None or ref <= 0:
        return None
    return (value - ref) / ref


def rows(set_name: str, root: Path = SETS_DIR) -> list[dict[str, Any]]:
    """One row per referenced instance: K, tasks, reference, greedy and SA with both gaps."""
    from heuristics.sa import SAParams, solve_sa
    from instances.greedy import solve_greedy

    out = []
    for name, e in load_references(root / set_name).items():
        inst = load_instance(root / set_name / f"{name}.json")
        g = solve_greedy(inst)
        sa = solve_sa(inst, SAParams(), np.random.default_rng(0))
        row: dict[str, Any] = {
            "instance": name,
            "K": inst.n_agents,
            "tasks": inst.n_tasks,
            "best": e["best_makespan"],
            "lb": e["lower_bound"],
            "status": e["status"],
        }
        for label, res in (("greedy", g), ("sa", sa)):
            w = res.makespan if res.is_feasible() else None
            row.update(
                {label: w, f"{label}_best": gap(w, row["best"]), f"{label}_lb": gap(w, row["lb"])}
            )
        out.append(row)
    return out


def _pct(x: float | None) -> str:
    return "-" if x is None else f"{100 * x:.1f}%"


def by_fleet(rs: list[dict[str, Any]]) -> str:
    """Mean gaps per (K, tasks) group, markdown."""
    groups: dict[tuple[int, int], list[dict[str, Any]]] = {}
    for r in rs:
        groups.setdefault((r["K"], r["tasks"]), []).append(r)
    cols = ["K", "tasks", "n", "optimal", "(best - bound) / best"]
    cols += ["greedy vs best", "greedy vs bound", "SA vs best", "SA vs bound"]
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for (k, m), g in sorted(groups.items()):
        mean = _mean_of(g)
        ref_gap = statistics.fmean((r["best"] - r["lb"]) / r["best"] for r in g)
        n_opt = sum(r["status"] == "optimal" for r in g)
        lines.append(
            f"| {k} | {m} | {len(g)} | {n_opt} | {_pct(ref_gap)} | {_pct(mean('greedy_best'))} | "
            f"{_pct(mean('greedy_lb'))} | {_pct(mean('sa_best'))} | {_pct(mean('sa_lb'))} |"
        )
    return "\n".join(lines)


def _mean_of(group: list[dict[str, Any]]) -> Any:
    def mean(key: str) -> float | None:
        vals = [r[key] for r in group if r[key] is not None]
        return statistics.fmean(vals) if vals else None

    return mean


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m bench.reference_gaps", description=__doc__)
    ap.add_argument("--set", nargs="+", default=["small", "medium", "paper"])
    ap.add_argument("-o", "--output", type=Path)
    args = ap.parse_args(argv)
    parts = []
    for s in args.set:
        parts.append(f"### {s}\n\n{by_fleet(rows(s))}\n")
    text = "\n".join(parts)
    if args.output:
        args.output.write_text(text, encoding="utf-8")
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
