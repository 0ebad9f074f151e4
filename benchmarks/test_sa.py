"""SA/LNS timing: one full cooling schedule (array engine and the reference path, for the
ratio; goal >= 8x at K=60), and a K=60 comm episode with SA against greedy task assignment
(goal: SA <= 1.5x greedy).

Run: ``.venv/bin/python -m pytest benchmarks/test_sa.py --benchmark-only -o addopts=''``

Each benchmark also records the makespans in ``extra_info`` so a speed-up that costs quality
is visible in the saved JSON.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

from bench.compose import simulate
from bench.experiments.cases import ROOT
from heuristics.incremental import FastEvaluator
from heuristics.lns import LNSState, best_insertion, remove_by_mu
from heuristics.sa import SAParams, initial_state, solve_sa
from instances.evaluate import estimated_makespan
from instances.greedy import greedy_plan
from instances.io import load_instance
from instances.model import Instance
from sim.config import SimConfig

NO_LIMIT = SAParams(time_limit=60.0)
REFERENCE = SAParams(time_limit=60.0, engine="reference")
# the paper's single schedule (one move per temperature) in each plan space, for the ratio
PAPER_FCFS = SAParams(
    time_limit=60.0, steps=1, restarts=1, station_orders=False, early_resupply=False
)
PAPER_EXACT = SAParams(
    time_limit=60.0, steps=1, restarts=1, station_orders=True, early_resupply=True
)


def _run(
    benchmark: Any, inst: Instance, params: SAParams, make_rng: Callable[[int], np.random.Generator]
) -> None:
    res = benchmark.pedantic(
        lambda: solve_sa(inst, params, make_rng(0)), rounds=3, iterations=1, warmup_rounds=0
    )
    search = res.stats.search
    assert search is not None
    benchmark.extra_info.update(
        makespan=res.makespan, greedy=search.greedy_makespan, iterations=res.stats.iterations
    )
    assert res.makespan is not None and res.makespan <= search.greedy_makespan


def test_sa_full_schedule_paper_k60(
    benchmark: Any, paper_k60: Instance, make_rng: Callable[[int], np.random.Generator]
) -> None:
    _run(benchmark, paper_k60, NO_LIMIT, make_rng)


def test_sa_full_schedule_paper_k60_reference(
    benchmark: Any, paper_k60: Instance, make_rng: Callable[[int], np.random.Generator]
) -> None:
    """The same schedule on the pure-Python reference path (same plan), for the ratio."""
    _run(benchmark, paper_k60, REFERENCE, make_rng)


@pytest.mark.parametrize("mrta", ["sa", "greedy"])
def test_comm_episode_k60_mrta(benchmark: Any, paper_k60: Instance, mrta: str) -> None:
    """A K=60 comm episode with SA/LNS at every release against greedy assignment."""
    cfg = SimConfig(scheme="comm", mrta=mrta)
    simulate(paper_k60, cfg, 0)  # warm: compiled kernels loaded, instance caches built
    res = benchmark.pedantic(simulate, args=(paper_k60, cfg, 0), rounds=3, iterations=1)
    benchmark.extra_info.update(makespan=res.metrics["makespan"])
    assert not res.metrics["failed"]


def test_sa_full_schedule_paper_k20(
    benchmark: Any, paper_k20: Instance, make_rng: Callable[[int], np.random.Generator]
) -> None:
    _run(benchmark, paper_k20, NO_LIMIT, make_rng)


def test_sa_full_schedule_small(
    benchmark: Any, small_instance: Instance, make_rng: Callable[[int], np.random.Generator]
) -> None:
    """The defaults on 12 tasks, a tiny solve: exact space, critical-path destroy, 6 moves
    per level, 8 schedules of T 1.5 -> 0.3, no polish (issue 11, session 3)."""
    _run(benchmark, small_instance, NO_LIMIT, make_rng)


def test_sa_offline_medium_k3_m40(
    benchmark: Any, make_rng: Callable[[int], np.random.Generator]
) -> None:
    """The defaults on a 40-task medium instance (issue 11): 4 x 4 schedules of the compiled
    FCFS search, then 2 x 2 in the exact space on the reference path (the polish)."""
    inst = load_instance(ROOT / "instances" / "sets" / "medium" / "medium-s0-k3-m40.json")
    _run(benchmark, inst, NO_LIMIT, make_rng)


def test_sa_paper_schedule_small_fcfs(
    benchmark: Any, small_instance: Instance, make_rng: Callable[[int], np.random.Generator]
) -> None:
    _run(benchmark, small_instance, PAPER_FCFS, make_rng)


def test_sa_paper_schedule_small_exact(
    benchmark: Any, small_instance: Instance, make_rng: Callable[[int], np.random.Generator]
) -> None:
    _run(benchmark, small_instance, PAPER_EXACT, make_rng)


def test_destroy_repair_move_paper_k60(
    benchmark: Any, paper_k60: Instance, make_rng: Callable[[int], np.random.Generator]
) -> None:
    """One LNS move (mu-biased destroy of up to 4 tasks + best insertion) on 240 tasks."""
    fast = FastEvaluator(paper_k60, None)
    plan = greedy_plan(paper_k60)
    base = LNSState.start(
        paper_k60,
        plan.sequences,
        fast(plan),
        list(range(240)),
        None,
        penalty=10.0,
        destroy_size=4,
        removal_bias=1.0,
    )
    rng = make_rng(0)

    def move() -> None:
        cand = base.copy()
        remove_by_mu(cand, rng)
        best_insertion(cand, rng)

    benchmark(move)


def test_fast_evaluator_online_k60(benchmark: Any, paper_k60: Instance) -> None:
    """The search's evaluator pass from a mid-episode state (origin rows cached)."""
    state = initial_state(paper_k60)
    plan = greedy_plan(paper_k60, list(range(240)), state)
    fast = FastEvaluator(paper_k60, state)
    benchmark(lambda: fast(plan))


def test_evaluator_online_k60_reference(benchmark: Any, paper_k60: Instance) -> None:
    """``estimated_makespan`` from the same state, for the ratio (it rebuilds origin rows)."""
    state = initial_state(paper_k60)
    plan = greedy_plan(paper_k60, list(range(240)), state)
    benchmark.pedantic(lambda: estimated_makespan(paper_k60, plan, state), rounds=20, iterations=1)
