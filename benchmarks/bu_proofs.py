"""The table of docs/benchmarks.md ("Bilge-Ulusoy"): per original instance, our optimum or
bounds and the time to proof, CP-SAT and the MILP, beside the published values.

    python -m benchmarks.bu_proofs --solve cpsat --time-limit 60 --threads 2 > cpsat.json
    python -m benchmarks.bu_proofs --solve milp --time-limit 60 --threads 1 > milp.json
    python -m benchmarks.bu_proofs --table cpsat.json milp.json
    python -m benchmarks.bu_proofs --table instances/sets/bu/references.json milp.json

    python -m benchmarks.bu_proofs --heuristics --iterations 3000 > heur.json
    python -m benchmarks.bu_proofs --gaps heur.json

``--solve`` runs the 40 originals one after another (the ``agvbench solve --method ... ``
path without its process start-up) and prints one JSON line per instance; ``--table``
prints the markdown table. Wall times depend on the machine's load: record ``uptime``.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from bench.references import load_references
from instances.build_sets import SETS_DIR

BU = SETS_DIR / "bu"
# published values (makespan, seconds), compiled in Markovien/Fatigue-aware-JSSPT,
# fajsspt/data/published_bu_original.csv @ ece62866b70bdc6a0c14cf6fc514e368f312895b:
# Ham 2020 (CP Optimizer, doi:10.1080/00207543.2019.1709671), Fontes, Homayouni &
# Goncalves 2023 (doi:10.1016/j.ejor.2022.09.006) and Bilge & Ulusoy 1995 (heuristic)
PUBLISHED = Path(__file__).with_name("bu_published.json")


def originals() -> list[str]:
    man = json.loads((BU / "manifest.json").read_text())
    return [r["file"].removesuffix(".json") for r in man["files"] if r["tp_variant"] is None]


def solve(method: str, time_limit: float, threads: int, names: list[str]) -> None:
    from bench.hybrid import solve_exact
    from instances.io import load_instance
    from models.params import ExactParams

    for name in names:
        inst = load_instance(BU / f"{name}.json")
        res = solve_exact(inst, method, ExactParams(time_limit=time_limit, threads=threads))  # type: ignore[arg-type]
        row = {
            "instance": name,
            "method": method,
            "status": res.status,
            "makespan": res.makespan,
            "bound": None if res.bound is None else int(res.bound),
            "runtime_s": round(res.runtime_s, 2),
            "threads": threads,
        }
        print(json.dumps(row), flush=True)


def heuristics(iterations: int, seeds: int, names: list[str]) -> None:
    """Greedy and SA/LNS (``iterations`` moves, no clock: deterministic per seed, seeds
    0..seeds-1) on each instance; one JSON line per instance."""
    import time

    import numpy as np

    from heuristics.sa import SAParams, solve_sa
    from instances.greedy import solve_greedy
    from instances.io import load_instance

    for name in names:
        inst = load_instance(BU / f"{name}.json")
        t0 = time.perf_counter()
        sa = [
            solve_sa(
                inst, SAParams(iterations=iterations, time_limit=None), np.random.default_rng(s)
            )
            for s in range(seeds)
        ]
        row = {
            "instance": name,
            "greedy": solve_greedy(inst).makespan,
            "sa": [r.makespan for r in sa],
            "iterations": iterations,
            "sa_wall_s": round((time.perf_counter() - t0) / seeds, 2),
        }
        print(json.dumps(row), flush=True)


def gaps(path: str) -> str:
    """Markdown: greedy's and SA/LNS's gaps (min / mean / max over the seeds) to the optimum."""
    pub = json.loads(PUBLISHED.read_text())
    rows = _rows(path)
    out = [
        "| instance | optimum | greedy | gap | SA/LNS min / mean / max | gap mean | s per run |",
        "|---|---|---|---|---|---|---|",
    ]
    tot_g, tot_s = [], []
    for name in originals():
        if name not in rows:
            continue
        r, opt = rows[name], pub[name]["best"]
        g = 100 * (r["greedy"] - opt) / opt
        sa = r["sa"]
        mean = sum(sa) / len(sa)
        gs = 100 * (mean - opt) / opt
        tot_g.append(g)
        tot_s.append(gs)
        out.append(
            f"| {name} | {opt} | {r['greedy']} | {g:.1f}% | {min(sa)} / {mean:.1f} / {max(sa)} "
            f"| {gs:.1f}% | {r['sa_wall_s']} |"
        )
    if tot_g:
        out.append(
            f"| **mean** | | | {sum(tot_g) / len(tot_g):.1f}% | | "
            f"{sum(tot_s) / len(tot_s):.1f}% | |"
        )
    return "\n".join(out)


def _rows(path: str) -> dict[str, dict[str, Any]]:
    """Rows by instance: ``--solve`` JSON lines, or a references.json (its entries)."""
    if path.endswith("references.json"):
        entries = load_references(Path(path).parent)
        return {
            name: {
                "status": e["status"],
                "makespan": e["best_makespan"],
                "bound": e["lower_bound"],
                "runtime_s": e["bound_provenance"]["runtime_s"],  # the run that proved it
            }
            for name, e in entries.items()
        }
    out = {}
    for line in Path(path).read_text().splitlines():
        if line.strip():
            row = json.loads(line)
            out[row["instance"]] = row
    return out


def _ours(row: dict[str, Any] | None) -> str:
    if row is None:
        return "-"
    if row["status"] == "optimal":
        return f"**{row['makespan']}** in {row['runtime_s']:.1f} s"
    return f"[{row['bound']}, {row['makespan']}] (limit)"


def table(cpsat: str, milp: str | None) -> str:
    pub = json.loads(PUBLISHED.read_text())
    cp = _rows(cpsat)
    mp = _rows(milp) if milp else {}
    head = (
        "| instance | CP-SAT (2 threads) | MILP (HiGHS) | Ham 2020 CP | Fontes et al. 2023 "
        "| Bilge & Ulusoy 1995 |\n|---|---|---|---|---|---|"
    )
    lines = [head]
    for name in originals():
        p = pub.get(name, {})
        ham = f"{p['ham']} ({p['ham_s']} s)" if "ham" in p else "-"
        fon = f"{p['fontes']} ({p['fontes_s']} s)" if "fontes" in p else "-"
        lines.append(
            f"| {name} | {_ours(cp.get(name))} | {_ours(mp.get(name))} | {ham} | {fon} "
            f"| {p.get('bu', '-')} |"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.bu_proofs", description=__doc__)
    ap.add_argument("--solve", choices=["cpsat", "milp"])
    ap.add_argument("--time-limit", type=float, default=60.0)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--only", nargs="*", help="instance names (default: the 40 originals)")
    ap.add_argument("--table", nargs="+", metavar="JSONL", help="cpsat rows [milp rows]")
    ap.add_argument("--heuristics", action="store_true", help="greedy and SA/LNS rows")
    ap.add_argument("--iterations", type=int, default=3000, help="SA/LNS moves per run")
    ap.add_argument("--seeds", type=int, default=10, help="SA/LNS seeds 0..N-1")
    ap.add_argument("--gaps", metavar="JSONL", help="the gap table of --heuristics rows")
    args = ap.parse_args(argv)
    if args.heuristics:
        heuristics(args.iterations, args.seeds, args.only or originals())
    if args.gaps:
        print(gaps(args.gaps))
    if args.solve:
        solve(args.solve, args.time_limit, args.threads, args.only or originals())
    if args.table:
        print(table(args.table[0], args.table[1] if len(args.table) > 1 else None))
    return 0


if __name__ == "__main__":
    sys.exit(main())
