"""CPU seconds of two Fig. 5 episodes, to compare machines or commits side by side.

The episodes are the reproduction's (paper preset, SA/LNS assignment as the figure sweeps run
it): K = 2 comm sigma = 0.3 and K = 60 comm sigma = 0.1, seed 1, each run once to warm the
kernels and caches, then ``--rounds`` times timed with ``time.process_time``::

    python -m benchmarks.episode_cpu --rounds 2

It prints one line per episode and round: K, sigma, the makespan (equal across commits whose
results agree) and the CPU seconds.
"""

from __future__ import annotations

import argparse
import time
from typing import Any

from bench.experiments.paper_sweeps import episode_mrta
from bench.experiments.runs import episode_run

CASES = ((2, 0.3), (60, 0.1))


def config(agents: int, sigma: float) -> dict[str, Any]:
    """The figure sweeps' episode config at ``agents`` AGVs, comm with error ``sigma``."""
    sim = {**episode_mrta("sa", quick=False), "scheme": "comm", "sigma": sigma}
    return {"instance": {"preset": "paper", "agents": agents}, "sim": sim}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args(argv)
    for agents, sigma in CASES:  # warm-up: kernel loads, instance caches
        episode_run(config(agents, sigma), args.seed)
    for r in range(args.rounds):
        for agents, sigma in CASES:
            t0 = time.process_time()
            m = episode_run(config(agents, sigma), args.seed)
            cpu = time.process_time() - t0
            head = f"round {r + 1}: K = {agents}, sigma = {sigma}"
            print(f"{head}: makespan {m['makespan']}, {cpu:.2f} s CPU")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
