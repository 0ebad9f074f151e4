"""Fixtures and helpers of the exact-model tests: in-memory small instances, result checks."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from hypothesis import strategies as st

from heuristics.sa import SAParams, solve_sa
from instances.evaluate import evaluate
from instances.generate import config_for, generate
from instances.greedy import solve_greedy
from instances.model import Instance
from instances.plan import Schedule
from instances.result import Result
from instances.validate import validate_schedule
from tests.strategies import plans, with_explicit_choices


def small(agents: int, lines: int, seed: int) -> Instance:
    """The ``small`` preset as the shipped set builds it (2 tasks per line)."""
    return generate(config_for("small", agents=agents, lines=lines, seed=seed))


def feasible_schedules(inst: Instance, data: st.DataObject, n_random: int) -> list[Schedule]:
    """The feasible ones among greedy's, SA/LNS's (300 iterations, no clock: deterministic)
    and ``n_random`` random plans' schedules with random explicit resupply visits and station
    orders: the plans a bound must never exceed."""
    heuristic = (
        solve_greedy(inst),
        solve_sa(inst, SAParams(iterations=300), np.random.default_rng(0)),
    )
    out = [r.schedule for r in heuristic if r.schedule is not None]
    for _ in range(n_random):
        plan = data.draw(plans(inst))
        out.append(evaluate(inst, data.draw(with_explicit_choices(inst, plan))))
    return [s for s in out if s.feasible]


def check_result(inst: Instance, res: Result) -> None:
    """Properties every exact result with a plan must have."""
    assert res.plan is not None and res.makespan is not None
    sched = evaluate(inst, res.plan)
    assert sched.feasible, sched.violations
    assert sched.makespan == res.makespan  # re-evaluation gives exactly the reported makespan
    assert res.bound is not None and res.bound <= res.makespan
    assert "extraction_error" not in res.stats.extra
    assert not res.stats.extra.get("objective_mismatch")
    assert not res.stats.extra.get("bound_above_makespan")
    assert "bug" not in res.message
    if res.status == "optimal":
        assert res.bound == res.makespan
    assert validate_schedule(inst, sched) == []


def check_below_heuristics(inst: Instance, res: Result, data: st.DataObject) -> None:
    """A proven optimum is at most greedy's makespan and that of random feasible plans."""
    assert res.makespan is not None
    greedy = solve_greedy(inst)
    if greedy.is_feasible():
        assert greedy.makespan is not None and res.makespan <= greedy.makespan
    for _ in range(5):
        sched = evaluate(inst, data.draw(plans(inst)))
        if sched.feasible:
            assert res.makespan <= sched.makespan


def squeeze_last_stage(inst: Instance, latest: int) -> Instance:
    """Every line must end by ``latest`` (no slack); earlier stages keep their deadlines."""
    tasks = tuple(
        replace(t, deadline=latest, tau=0) if t.downstream is None else t for t in inst.tasks
    )
    return replace(inst, tasks=tasks)


@pytest.fixture(scope="session")
def tiny_instances() -> list[Instance]:
    """K=2 with 2 and 4 tasks, two seeds: small enough for the brute force."""
    return [small(2, lines, seed) for lines in (1, 2) for seed in (0, 1, 2)]


def shipped_small() -> list[str]:
    """Paths of the shipped ``small`` set (empty if the set is not there)."""
    from pathlib import Path

    from instances.build_sets import instance_files

    root = Path(__file__).resolve().parents[2] / "instances" / "sets" / "small"
    return [str(p) for p in instance_files(root)] if root.is_dir() else []
