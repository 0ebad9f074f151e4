"""The public Python API in one run (README, "Python API"): generate, solve, evaluate and
validate, simulate, sweep. ``python examples/api_tour.py`` takes a few seconds."""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np

from bench.compose import simulate
from bench.experiments.runner import run_sweep
from bench.experiments.store import Store
from bench.experiments.sweeps import get_sweep
from bench.registry import method
from instances.evaluate import evaluate
from instances.generate import config_for, generate
from instances.validate import validate_schedule
from sim.config import SimConfig


def main() -> None:
    inst = generate(config_for("small", agents=2, lines=4, seed=0))  # or instances.io.load_instance
    res = method("sa").run(inst, {"iterations": 200}, np.random.default_rng(0))
    assert res.plan is not None
    sched = evaluate(inst, res.plan)  # estimated times: no interference
    print(
        f"SA/LNS: estimated makespan {sched.makespan}, validator {validate_schedule(inst, sched)}"
    )
    ep = simulate(inst, SimConfig(scheme="comm", mrta="greedy", channel="C=4,S=1,D=2"), seed=0)
    print(f"simulated comm episode: makespan {ep.metrics['makespan']}")
    with tempfile.TemporaryDirectory() as tmp, Store(Path(tmp) / "r.sqlite") as store:
        summary = run_sweep(get_sweep("smoke", quick=True), store, workers=1)
        print(f"smoke sweep: {summary.done} of {summary.planned} runs done")


if __name__ == "__main__":
    main()
