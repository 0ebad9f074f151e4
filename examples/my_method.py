"""A user's offline method with its own parameters: copy this file anywhere, then run

    agvbench solve INSTANCE.json --method my_method:METHOD --param bias=2.0 --param tries=20
    agvbench solve INSTANCE.json --config solve.toml     # method, params and seed in a file

from the directory that holds it (or with it on PYTHONPATH). ``METHOD`` is a
:class:`bench.methods.Method` whose ``params`` is a pydantic model: agvbench checks every
``--param key=value`` (and a config file's ``[params]`` table) against it before any work,
so a misspelt key or a value out of range is one line naming it, exit 2.
"""

from __future__ import annotations

import time

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from bench.methods import Method
from instances.evaluate import evaluate
from instances.model import Instance
from instances.plan import Plan
from instances.result import Result
from instances.statistics import Statistics


class BiasParams(BaseModel):
    """Parameters of the biased nearest-first restarts."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    bias: float = Field(1.0, ge=0, le=100, description="Noise added to each task's priority.")
    tries: int = Field(10, ge=1, le=10_000, description="Random restarts; the best plan wins.")


def nearest_first(inst: Instance, keys: np.ndarray) -> Plan:
    """Tasks in the order of ``keys``, each to the AGV with the fewest tasks, ties to the
    nearest one (Manhattan distance from its last delivery to the pickup)."""
    seqs: list[list[int]] = [[] for _ in range(inst.n_agents)]
    where = [agent.start for agent in inst.agents]
    for m in np.argsort(keys, kind="stable"):
        px, py = inst.stations[inst.tasks[m].pickup].cell
        k = min(
            range(inst.n_agents),
            key=lambda k: (len(seqs[k]), abs(where[k][0] - px) + abs(where[k][1] - py), k),
        )
        seqs[k].append(int(m))
        where[k] = inst.stations[inst.tasks[m].delivery].cell
    return Plan.of(seqs)


def solve(inst: Instance, params: BiasParams, rng: np.random.Generator) -> Result:
    """The best of ``params.tries`` nearest-first plans, tasks ordered by release, then by
    priority plus ``params.bias`` times uniform noise."""
    t0 = time.perf_counter()
    a = inst.arrays
    best = None
    for _ in range(params.tries):
        keys = (
            np.asarray(a.release) * 1e6 + np.asarray(a.mu) + params.bias * rng.random(inst.n_tasks)
        )
        sched = evaluate(inst, nearest_first(inst, keys))
        if best is None or (sched.feasible, -sched.makespan) > (best.feasible, -best.makespan):
            best = sched
    assert best is not None
    # its own figures go in ``extra`` (a plain dict would be converted: Statistics.of)
    stats = Statistics(extra={"bias": params.bias, "tries": params.tries})
    return Result.of_schedule("my_method", best, time.perf_counter() - t0, stats)


METHOD = Method("my_method", "biased nearest-first restarts", solve=solve, params=BiasParams)
