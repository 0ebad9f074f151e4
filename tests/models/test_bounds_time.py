"""The time-indexed bound (models.timeidx): every horizon it refutes is below the makespan of
every feasible plan (random, with early resupply visits, heuristic) and below the brute-force
optimum; the plan's own makespan is never refuted, neither by the LP nor by the MILP."""

from __future__ import annotations

from dataclasses import replace

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from instances.evaluate import evaluate
from instances.model import Instance
from models import timeidx
from models.common import Deadline, Prep, prepare
from tests.models.conftest import feasible_schedules, small
from tests.models.test_bruteforce import brute_force
from tests.strategies import small_instances

# Hypothesis draws the same instance again and again with other schedules (one seed drew an
# instance five times, 4 s of MILPs each); the results depend only on the instance and the
# horizon, so each is computed once
_SOLVED: dict[Instance, tuple[int, dict[int, tuple[bool | None, ...]]]] = {}


def _solved(inst: Instance, prep: Prep, horizon: int) -> tuple[int, tuple[bool | None, ...]]:
    """The time-indexed bound, and the LP (per-slot and running-sum rows) and MILP verdicts
    at ``horizon``."""
    if inst not in _SOLVED:  # instances are frozen: equal drawn instances are one key
        _SOLVED[inst] = (timeidx.time_indexed_bound(prep, 30.0).bound, {})
    bound, verdicts = _SOLVED[inst]
    if horizon not in verdicts:
        md = timeidx.build(prep, horizon)
        sums = timeidx.build(prep, horizon, cumulative=True)
        assert md is not None and sums is not None
        verdicts[horizon] = (
            timeidx.refute(md, 30.0, integral=False),
            timeidx.refute(sums, 30.0, integral=False),
            timeidx.refute(md, 30.0, integral=True),
        )
    return bound, verdicts[horizon]


@settings(max_examples=15, deadline=None)
@given(data=st.data())
def test_a_feasible_plans_makespan_is_never_refuted(data: st.DataObject) -> None:
    inst = data.draw(small_instances(max_agents=2, max_tasks=6))
    prep = prepare(inst, None)
    if prep.infeasible is not None or not prep.uniform_cap:
        return
    makespans = [s.makespan for s in feasible_schedules(inst, data, 5)]
    if not makespans:
        return
    # the least makespan is the strongest case: a horizon the model admits stays admitted
    # when it grows (the LP's feasibility only gets easier), so the others follow from it
    bound, verdicts = _solved(inst, prep, min(makespans))
    # True refutes; None is a solve its 30 s wall cap cut (a loaded machine), which refutes
    # nothing: no clock decides this test (it failed beside 8 CPU-bound processes, issue 24)
    assert True not in verdicts
    assert bound <= min(makespans)


@pytest.fixture(scope="module")
def optima(tiny_instances: list[Instance]) -> list[tuple[Instance, int, Prep]]:
    """Each tiny instance with its brute-force optimum and its preparation."""
    out = []
    for inst in tiny_instances:
        best = brute_force(inst)
        assert best is not None
        out.append((inst, best, prepare(inst, None)))
    return out


def test_running_sum_links_give_the_same_lp(optima: list[tuple[Instance, int, Prep]]) -> None:
    # the two link forms are one polytope on the original columns: same verdict at every
    # horizon from the a-priori bound to the optimum, refuted ones included
    refuted = 0
    for _, best, prep in optima:
        for h in range(max(0, prep.lb - 3), best + 1):
            per_slot, sums = timeidx.build(prep, h), timeidx.build(prep, h, cumulative=True)
            if per_slot is None or sums is None:
                assert per_slot is None and sums is None
                continue
            verdict = timeidx.refute(per_slot, 30.0, integral=False)
            assert verdict is not None
            assert timeidx.refute(sums, 30.0, integral=False) is verdict
            refuted += verdict
    assert refuted >= 1  # some horizon is refuted, so the comparison covers both verdicts


def test_bound_at_most_the_brute_force_optimum_and_reaches_it(
    optima: list[tuple[Instance, int, Prep]],
) -> None:
    reached = 0
    for _, best, prep in optima:
        tb = timeidx.time_indexed_bound(replace(prep, lb=0), 30.0)
        assert tb.bound <= best
        reached += tb.bound == best
        md = timeidx.build(prep, best)
        assert md is not None and timeidx.refute(md, 30.0, integral=True) is False
    assert reached >= 1  # the bound is not vacuous: it proves some optimum on its own


def test_raises_the_bound_where_the_other_parts_fall_short() -> None:
    inst = small(2, 4, 2)  # K = 2, 8 tasks: the other parts give 28, this one 32
    prep = prepare(inst, None)
    tb = timeidx.time_indexed_bound(prep, 60.0)
    assert tb.bound > prep.lb or tb.stopped == "incumbent"
    assert prep.incumbent is not None and tb.bound <= prep.incumbent.schedule.makespan


def test_skips_itself() -> None:
    inst = small(3, 3, 0)
    prep = prepare(inst, None)
    dl = Deadline.start(10.0)
    assert timeidx.tighten(prep, 10.0, dl, 0.0) == (prep, {})  # K = 3: not run
    two = prepare(small(2, 3, 0), None)
    assert timeidx.tighten(two, 0.0, dl, 0.0) == (two, {})  # no time
    big = replace(two, lb=10**6, horizon=10**6 + 5)
    assert timeidx.time_indexed_bound(big, 10.0).stopped == "too large"


def test_the_milps_point_is_a_plan_within_the_horizon(
    optima: list[tuple[Instance, int, Prep]],
) -> None:
    plans_found = 0
    for inst, best, prep in optima:
        md = timeidx.build(prep, best)
        assert md is not None
        verdict, x = timeidx.solve(md, 30.0, integral=True)
        assert verdict is False and x is not None
        plan = timeidx.plan_of(prep, md, x)
        assert plan is not None
        sched = evaluate(inst, plan)
        if sched.feasible:  # a refill may leave another task's stock (module docstring)
            plans_found += 1
            assert sched.makespan <= best
    assert plans_found >= len(optima) // 2
