"""Production-side state handed to the task assigner at batch releases, and plan replay."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from heuristics.assigners import GreedyAssigner
from heuristics.policies import make_policy
from instances.errors import InputError
from instances.evaluate import evaluate
from instances.generate import config_for, generate
from instances.greedy import greedy_plan
from instances.model import Instance
from instances.plan import Plan
from sim.config import SimConfig
from sim.episode import run_episode
from sim.floor import Grid
from sim.production import FixedPlanAssigner
from sim.protocols import AssignmentRequest
from sim.trace import IdealTrace


class Recording:
    """Greedy MRTA that keeps every request, the plan it returned and the episode's record."""

    def __init__(self) -> None:
        self.calls: list[tuple[AssignmentRequest, Plan]] = []

    def assign(self, inst: Instance, req: AssignmentRequest, rng: np.random.Generator) -> Plan:
        plan = GreedyAssigner().assign(inst, req, rng)
        self.calls.append((req, plan))
        return plan


def run(inst: Instance, assigner: Any, scheme: str = "comm") -> Any:
    cfg = SimConfig(scheme=scheme, mrta="greedy", record_events=True)
    grid = Grid.of(inst)
    policy = make_policy(inst, grid, cfg, IdealTrace(inst.n_agents))
    return run_episode(
        inst, cfg, grid, assigner, policy, np.random.default_rng(0), np.random.default_rng(1)
    )


@pytest.fixture(scope="module")
def inst() -> Instance:
    return generate(config_for("paper", agents=8, seed=2, lines=16, batches=4, release_interval=25))


def test_requests_describe_the_floor(inst: Instance) -> None:
    rec = Recording()
    res = run(inst, rec)
    assert len(rec.calls) == 4
    a = inst.arrays
    for req, plan in rec.calls:
        t = req.time
        assert all(a.release[m] <= t for m in req.tasks)
        assert all(res.tasks.picked[m] < 0 or res.tasks.picked[m] >= t for m in req.tasks)
        for m, k in req.locked.items():
            assert res.tasks.picked[m] < t and res.tasks.agent[m] == k and m not in req.tasks
        assert all(x >= t for x in req.state.agent_time)
        sched = evaluate(inst, plan, req.state)
        assert sched.feasible or not sched.deadlock
        for tt in sched.times:  # jobs already started keep their real ready time
            m = tt.task
            if 0 <= res.tasks.start[m] <= t:
                assert tt.ready == res.tasks.ready[m], f"task {m} at request {t}"
            else:
                assert tt.start_processing >= min(t, res.tasks.start[m])


def test_first_request_is_the_static_problem(inst: Instance) -> None:
    rec = Recording()
    run(inst, rec)
    req, plan = rec.calls[0]
    first = sorted(m for m in range(inst.n_tasks) if inst.arrays.release[m] == 0)
    assert sorted(req.tasks) == first and not req.locked
    assert plan == greedy_plan(inst, tasks=first)


def test_fixed_plan_assigner_restricts_and_keeps_order(inst: Instance) -> None:
    plan = greedy_plan(inst)
    fixed = FixedPlanAssigner(inst, plan)
    rec = Recording()
    run(inst, rec)
    for req, _ in rec.calls:
        sub = fixed.assign(inst, req, np.random.default_rng(0))
        for full, part in zip(plan.sequences, sub.sequences, strict=True):
            assert list(part) == [m for m in full if m in req.tasks]
    with pytest.raises(InputError):
        FixedPlanAssigner(inst, Plan.of([[0]] + [[] for _ in range(inst.n_agents - 1)]))


def test_bad_assigner_is_caught(inst: Instance) -> None:
    class Lazy:
        def assign(self, inst: Instance, req: AssignmentRequest, rng: Any) -> Plan:
            return Plan.of([[] for _ in range(inst.n_agents)])

    with pytest.raises(InputError):
        run(inst, Lazy())
