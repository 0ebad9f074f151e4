"""Big-map scaling: generation and one K-AGV space-time-A* episode on a MovingAI map, with
wall time and peak memory, each case in a fresh process (so peaks do not mix).

    python -m benchmarks.big_map                      # the table of docs/benchmarks.md
    python -m benchmarks.big_map --maps warehouse-20-40-10-2-2.map --agents 100

Peak memory is the child's peak RSS (``ru_maxrss``) and its growth over the RSS after the
imports (``delta``: what the instance, the distance fields, the episode and its A* hold).
The all-pairs table the package no longer builds would be (W*H)^2 int32 ("all-pairs" column).
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import time

DEFAULT_MAPS = ("room-32-32-4.map", "warehouse.map", "warehouse-20-40-10-2-2.map")
DEFAULT_AGENTS = (10, 100)


def _rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024  # Linux: KiB


def measure(
    map_name: str, agents: int, scheme: str, seed: int, sigma: float = 0.0
) -> dict[str, object]:
    """One case, in this process: generation, then one episode (greedy MRTA, so the time
    is the floor's and A*'s, not the assigner's)."""
    from bench.compose import simulate
    from instances.generate import config_for, generate
    from sim.config import SimConfig

    base = _rss_mb()
    t0 = time.perf_counter()
    inst = generate(config_for("paper", map=map_name, agents=agents, seed=seed))
    gen_s = time.perf_counter() - t0
    gen_rss = _rss_mb()
    t0 = time.perf_counter()
    cfg = SimConfig(scheme=scheme, mrta="greedy", sigma=sigma)
    res = simulate(inst, cfg, seed).metrics
    ep_s = time.perf_counter() - t0
    free = inst.width * inst.height - len(inst.blocked) - inst.n_stations
    return {
        "map": map_name.removesuffix(".map"),
        "size": f"{inst.width}x{inst.height}",
        "free_cells": free,
        "agents": agents,
        "sigma": sigma,
        "tasks": inst.n_tasks,
        "generate_s": round(gen_s, 2),
        "episode_s": round(ep_s, 2),
        "makespan": res["makespan"],
        "delivered": res["tasks_done"],
        "astar_calls": res["astar_calls"],
        "base_rss_mb": round(base),
        "gen_delta_mb": round(gen_rss - base),
        "peak_rss_mb": round(_rss_mb()),
        "peak_delta_mb": round(_rss_mb() - base),
        "all_pairs_mb": round((inst.width * inst.height) ** 2 * 4 / 2**20),
    }


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.big_map", description=__doc__)
    ap.add_argument("--maps", default=",".join(DEFAULT_MAPS))
    ap.add_argument("--agents", default=",".join(map(str, DEFAULT_AGENTS)))
    ap.add_argument("--scheme", default="comm", choices=["uncontrolled", "local", "comm"])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--sigma", default="0", help="per-copy uplink error(s), comma-separated")
    ap.add_argument("--one", action="store_true", help=argparse.SUPPRESS)  # child mode
    a = ap.parse_args(argv)
    if a.one:
        print(json.dumps(measure(a.maps, int(a.agents), a.scheme, a.seed, float(a.sigma))))
        return
    rows = []
    cases = [
        (m, k, sg)
        for m in a.maps.split(",")
        for k in a.agents.split(",")
        for sg in a.sigma.split(",")
    ]
    for m, k, sg in cases:
        cmd = [sys.executable, "-m", "benchmarks.big_map", "--one", "--maps", m]
        cmd += ["--agents", k, "--scheme", a.scheme, "--seed", str(a.seed), "--sigma", sg]
        out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
        rows.append(json.loads(out.strip().splitlines()[-1]))
        print(json.dumps(rows[-1]), file=sys.stderr, flush=True)
    keys = list(rows[0])
    print("| " + " | ".join(keys) + " |")
    print("|" + "---|" * len(keys))
    for r in rows:
        print("| " + " | ".join(str(r[k]) for k in keys) + " |")


if __name__ == "__main__":
    main()
