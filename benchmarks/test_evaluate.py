"""Timing of the evaluator on the paper preset, K = 60 (240 tasks); target <= 2 ms a call.

Run: ``.venv/bin/python -m pytest benchmarks/test_evaluate.py --benchmark-only -o addopts=''``
Figures: ``docs/results/evaluator.md``.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from instances.evaluate import EvalState, cut_schedule, estimated_makespan, evaluate
from instances.greedy import greedy_plan
from instances.model import Instance
from instances.plan import Plan
from instances.validate import validate_schedule


@pytest.fixture(scope="module")
def greedy60(paper_k60: Instance) -> Plan:
    paper_k60.arrays  # noqa: B018  (warm the cached tables outside the timing)
    return greedy_plan(paper_k60)


@pytest.fixture(scope="module")
def random60(paper_k60: Instance) -> Plan:
    """A random assignment, sequences in (release, mu, id) order (deadlock-free, like SA's)."""
    rng = np.random.default_rng(0)
    a = paper_k60.arrays
    seqs: list[list[int]] = [[] for _ in range(paper_k60.n_agents)]
    for m in range(paper_k60.n_tasks):
        seqs[int(rng.integers(paper_k60.n_agents))].append(m)
    return Plan.of([sorted(s, key=lambda m: (a.release[m], a.mu[m], m)) for s in seqs])


@pytest.fixture(scope="module")
def state60(paper_k60: Instance, greedy60: Plan) -> tuple[EvalState, Plan]:
    """The greedy schedule cut at t = 100 (about the second batch), re-planned greedily."""
    state, left = cut_schedule(paper_k60, evaluate(paper_k60, greedy60), 100)
    return state, greedy_plan(paper_k60, tasks=left, state=state)


def test_estimated_makespan_greedy(benchmark: Any, paper_k60: Instance, greedy60: Plan) -> None:
    ms, ok = benchmark(estimated_makespan, paper_k60, greedy60)
    assert ok and ms > 0


def test_estimated_makespan_random(benchmark: Any, paper_k60: Instance, random60: Plan) -> None:
    ms, _ = benchmark(estimated_makespan, paper_k60, random60)
    assert ms > 0


def test_estimated_makespan_from_state(
    benchmark: Any, paper_k60: Instance, state60: tuple[EvalState, Plan]
) -> None:
    state, plan = state60
    ms, ok = benchmark(estimated_makespan, paper_k60, plan, state)
    assert ok and ms > 100


def test_evaluate_greedy(benchmark: Any, paper_k60: Instance, greedy60: Plan) -> None:
    s = benchmark(evaluate, paper_k60, greedy60)
    assert s.feasible and len(s.times) == 240


def test_evaluate_greedy_unchecked(benchmark: Any, paper_k60: Instance, greedy60: Plan) -> None:
    s = benchmark(evaluate, paper_k60, greedy60, None, False)
    assert s.feasible


def test_validate_greedy(benchmark: Any, paper_k60: Instance, greedy60: Plan) -> None:
    s = evaluate(paper_k60, greedy60)
    assert benchmark(validate_schedule, paper_k60, s) == []
