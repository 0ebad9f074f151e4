"""The simulator-facing assigners (sim.protocols.TaskAssigner)."""

from __future__ import annotations

import numpy as np

from heuristics.assigners import GreedyAssigner, SAAssigner
from heuristics.sa import SAParams
from instances.evaluate import EvalState, evaluate
from instances.generate import config_for, generate
from instances.greedy import greedy_plan
from instances.model import Instance
from sim.protocols import AssignmentRequest, TaskAssigner


def _request(inst: Instance, now: int) -> AssignmentRequest:
    """Mid-episode request from executing the greedy plan until ``now``."""
    a = inst.arrays
    sched = evaluate(inst, greedy_plan(inst))
    locked = {t.task: t.agent for t in sched.times if t.depart_pickup <= now}
    times, cells, stocks = [], [], []
    for k, ag in enumerate(inst.agents):
        mine = [t for t in sched.times if t.agent == k and t.task in locked]
        last = max(mine, key=lambda t: t.delivered) if mine else None
        times.append(max(now, last.delivered) if last else now)
        cells.append(inst.access_cells[a.delivery[last.task]][0] if last else ag.start)
        stocks.append(last.stock_after if last else ag.stock)
    todo = frozenset(set(range(inst.n_tasks)) - set(locked))
    inputs = {
        m: sched.times[a.upstream[m]].delivered
        for m in todo
        if a.upstream[m] >= 0 and a.upstream[m] in locked
    }
    free = [0] * inst.n_stations
    for m in locked:
        free[a.pickup[m]] = max(free[a.pickup[m]], sched.times[m].ready)
    state = EvalState(tuple(times), tuple(cells), tuple(stocks), inputs, tuple(free))
    return AssignmentRequest(time=now, state=state, tasks=todo, locked=locked)


INST = generate(config_for("paper", agents=5, lines=12, batches=1, seed=6))


def test_greedy_assigner_plans_exactly_the_request() -> None:
    req = _request(INST, 30)
    assigner: TaskAssigner = GreedyAssigner()
    plan = assigner.assign(INST, req, np.random.default_rng(0))
    assert {t for s in plan.sequences for t in s} == set(req.tasks)
    assert plan == greedy_plan(INST, tasks=sorted(req.tasks), state=req.state)


def test_sa_assigner_is_no_worse_than_greedy_and_deterministic() -> None:
    req = _request(INST, 30)
    assigner: TaskAssigner = SAAssigner(SAParams(iterations=150))
    plan = assigner.assign(INST, req, np.random.default_rng(5))
    again = assigner.assign(INST, req, np.random.default_rng(5))
    assert plan == again
    assert {t for s in plan.sequences for t in s} == set(req.tasks)
    assert not set(req.locked) & {t for s in plan.sequences for t in s}
    sa = evaluate(INST, plan, req.state)
    greedy = evaluate(INST, GreedyAssigner().assign(INST, req, np.random.default_rng(0)), req.state)
    assert sa.makespan <= greedy.makespan and not sa.deadlock


def test_sa_assigner_with_nothing_to_plan() -> None:
    req = _request(INST, 10_000)
    assert not req.tasks
    plan = SAAssigner(SAParams()).assign(INST, req, np.random.default_rng(0))
    assert plan.sequences == tuple(() for _ in range(INST.n_agents))


def test_sa_assigner_keeps_the_paper_schedule_online() -> None:
    """Small re-plans are not given the offline small-instance effort or plan space."""
    inst = generate(config_for("small", agents=2, lines=4, seed=1))  # 8 tasks
    req = _request(inst, 5)
    assert req.tasks
    assigner = SAAssigner(SAParams(t0=10.0, t_end=1.0, alpha=0.9))
    p = assigner.params
    assert (p.steps, p.restarts, p.station_orders, p.early_resupply) == (1, 1, False, False)
    plan = assigner.assign(inst, req, np.random.default_rng(0))
    assert plan.station_orders is None and plan.resupply is None
    custom = SAAssigner(SAParams(steps=3, restarts=2)).params
    assert (custom.steps, custom.restarts) == (3, 2)
