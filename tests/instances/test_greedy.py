"""The greedy baseline: covers every task, never deadlocks, passes the validator."""

from __future__ import annotations

from hypothesis import given
from hypothesis import strategies as st

from instances.evaluate import cut_schedule, evaluate
from instances.generate import config_for, generate
from instances.greedy import greedy_plan, solve_greedy
from instances.model import Instance
from instances.validate import validate_schedule
from tests.strategies import small_configs, small_instances


def test_greedy_on_chain(chain: Instance) -> None:
    plan = greedy_plan(chain)
    assert plan.sequences == ((0, 1),)
    assert evaluate(chain, plan).makespan == 7


def test_greedy_spreads_contention(contention: Instance) -> None:
    # AGV 0 takes task 0 (delivered 4); task 1 is ready at 7 either way, but AGV 1 is
    # free at 0 while AGV 0 is busy until 4: both finish it at 13; the tie goes to AGV 0.
    plan = greedy_plan(contention)
    s = evaluate(contention, plan)
    assert sorted(m for seq in plan.sequences for m in seq) == [0, 1]
    assert s.makespan == 13 and validate_schedule(contention, s) == []


def test_solve_greedy_result() -> None:
    inst = generate(config_for("paper", agents=60, seed=1))
    res = solve_greedy(inst)
    assert res.method == "greedy" and res.status == "feasible" and res.plan is not None
    assert res.schedule is not None and res.makespan == res.schedule.makespan
    assert validate_schedule(inst, res.schedule) == []


@given(st.data())
def test_greedy_covers_and_validates(data: st.DataObject) -> None:
    inst = data.draw(small_instances())
    plan = greedy_plan(inst)
    assert sorted(m for seq in plan.sequences for m in seq) == list(range(inst.n_tasks))
    s = evaluate(inst, plan)
    assert not s.deadlock
    errs = validate_schedule(inst, s)
    assert (errs == []) == s.feasible, (errs, s.violations)


@given(st.data())
def test_greedy_meets_deadlines_on_reference_fleet(data: st.DataObject) -> None:
    """Deadlines come from greedy on the first ``deadline_ref_agents`` AGVs: with exactly that
    fleet, greedy has zero tardiness."""
    cfg = data.draw(small_configs())
    inst = generate(cfg.model_copy(update={"agents": cfg.deadline_ref_agents}))
    s = evaluate(inst, greedy_plan(inst))
    assert s.feasible and s.total_tardiness == 0
    assert validate_schedule(inst, s) == []


@given(st.data())
def test_greedy_from_state(data: st.DataObject) -> None:
    inst = data.draw(small_instances())
    full = evaluate(inst, greedy_plan(inst))
    state, left = cut_schedule(inst, full, data.draw(st.integers(0, max(1, full.makespan))))
    plan = greedy_plan(inst, tasks=left, state=state)
    assert sorted(m for seq in plan.sequences for m in seq) == left
    s = evaluate(inst, plan, state)
    assert not s.deadlock
    errs = validate_schedule(inst, s, tasks=set(left), state=state)
    assert (errs == []) == s.feasible, (errs, s.violations)
