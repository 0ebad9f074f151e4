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
    again = SAAssigner(SAParams(iterations=150)).assign(INST, req, np.random.default_rng(5))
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


def test_effort_rule_and_warm_start() -> None:
    """A release re-plans from the previous plan with a schedule shortened to the new share."""
    inst = generate(config_for("paper", agents=6, lines=16, batches=2, seed=3))
    assigner = SAAssigner(SAParams())
    first = _request(inst, 0)
    assert assigner.effort(first.tasks) == 1.0
    lines1 = frozenset(m for m in first.tasks if inst.arrays.release[m] == 0)
    req1 = AssignmentRequest(time=0, state=first.state, tasks=lines1, locked={})
    plan1 = assigner.assign(inst, req1, np.random.default_rng(0))
    assert {t for s in plan1.sequences for t in s} == lines1
    later = _request(inst, 25)
    share = assigner.effort(later.tasks)
    new = later.tasks - lines1
    assert share == max(0.25, len(new) / len(later.tasks))
    plan2 = assigner.assign(inst, later, np.random.default_rng(1))
    assert {t for s in plan2.sequences for t in s} == set(later.tasks)
    sa = evaluate(inst, plan2, later.state)
    greedy = evaluate(inst, greedy_plan(inst, sorted(later.tasks), later.state), later.state)
    assert not sa.deadlock and sa.makespan <= greedy.makespan


def test_warm_plan_is_the_same_on_both_engines() -> None:
    from heuristics.sa import warm_plan

    inst = generate(config_for("paper", agents=6, lines=16, batches=2, seed=4))
    req = _request(inst, 20)
    todo = sorted(req.tasks)
    old = greedy_plan(inst, [m for m in todo if inst.arrays.release[m] == 0], req.state)
    params = SAParams(station_orders=False, early_resupply=False)
    plans = [warm_plan(inst, req.state, todo, old.sequences, params, a) for a in (True, False)]
    assert plans[0] == plans[1]
    assert sorted(t for s in plans[0].sequences for t in s) == todo
    assert not evaluate(inst, plans[0], req.state).deadlock
