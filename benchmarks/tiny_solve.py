"""Tiny solves timed and fingerprinted, to compare two commits side by side.

A tiny solve is ``solve_sa`` offline on a whole small-set instance in the exact space
(``heuristics.sa.tiny_solve``, 15,456 moves in pure Python). Run this from a checkout of each
commit with the same interpreter, alternating, and compare the CPU seconds; the fingerprints
(plan, schedule, statistics with the histories, the generator's final state) must be equal
if a change is to leave every result alone::

    cd /path/to/old && python -m benchmarks.tiny_solve
    cd /path/to/new && python -m benchmarks.tiny_solve

It prints one JSON object: the total CPU seconds and, per ``instance/seed``, the seconds, the
fingerprint, the makespan and the iterations. The compiled kernels are warmed first.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import time
from pathlib import Path

import numpy as np

from heuristics.sa import SAParams, solve_sa, warm_kernels
from instances.io import load_instance
from instances.result import Result
from instances.statistics import Statistics

SMALL = Path(__file__).resolve().parents[1] / "instances" / "sets" / "small"
INSTANCES = ("small-s0-k2-m12", "small-s0-k3-m12", "small-s1-k4-m12", "small-s1-k3-m8")


def old_form(stats: Statistics) -> dict[str, object]:
    """The statistics as the dict they were before :class:`Statistics` (the histories as
    lists), so that fingerprints compare across that change."""
    out: dict[str, object] = dict(stats.as_dict())
    if stats.search is not None:
        out["history_current"] = list(stats.search.history_current)
        out["history_best"] = list(stats.search.history_best)
    return out


def fingerprint(res: Result, rng: np.random.Generator) -> str:
    """A short hash of everything a solve returns and of where it left the generator."""
    assert res.plan is not None and res.schedule is not None
    plan = res.plan
    seen = (
        plan.sequences,
        sorted((plan.resupply or {}).items()),
        sorted((plan.station_orders or {}).items()),
        res.makespan,
        res.schedule.times,
        res.schedule.violations,
        sorted(old_form(res.stats).items()),
        rng.bit_generator.state,
    )
    return hashlib.sha1(repr(seen).encode()).hexdigest()[:12]


def run(names: list[str], seeds: list[int], params: SAParams | None = None) -> dict[str, object]:
    """Solve each instance with each seed (no time limit by default): CPU seconds and
    fingerprints, as the module docstring describes."""
    params = params or SAParams(time_limit=None)
    warm_kernels()
    runs: dict[str, tuple[float, str, int | None, int | None]] = {}
    total = 0.0
    for name in names:
        inst = load_instance(SMALL / f"{name}.json")
        for seed in seeds:
            rng = np.random.default_rng(seed)
            t = time.process_time()
            res = solve_sa(inst, params, rng)
            dt = time.process_time() - t
            total += dt
            runs[f"{name}/{seed}"] = (
                round(dt, 3), fingerprint(res, rng), res.makespan, res.stats.iterations,
            )  # fmt: skip
    return {"total": round(total, 3), "runs": runs}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--instances", default=",".join(INSTANCES), help="small-set names")
    ap.add_argument("--seeds", default="0,1", help="comma-separated seeds")
    args = ap.parse_args()
    seeds = [int(s) for s in args.seeds.split(",")]
    print(json.dumps(run(args.instances.split(","), seeds)))


if __name__ == "__main__":
    main()
