"""Every lower bound holds: a-priori parts, Jackson's preemptive bound, the relaxation; and the
relax-and-cover plan is feasible and never below the relaxation's bound."""

from __future__ import annotations

import itertools

from hypothesis import given, settings
from hypothesis import strategies as st

from models.bounds import jackson_preemptive
from models.common import prepare
from models.cover import cover_plan
from models.relax import relaxation_bound
from tests.models.conftest import feasible_schedules
from tests.strategies import small_instances


def _subset_bound(head: list[int], proc: list[int], tail: list[int]) -> int:
    """``max_J min_J head + sum_J proc + min_J tail`` by enumeration."""
    best = 0
    for r in range(1, len(head) + 1):
        for sub in itertools.combinations(range(len(head)), r):
            val = min(head[j] for j in sub) + sum(proc[j] for j in sub) + min(tail[j] for j in sub)
            best = max(best, val)
    return best


@settings(max_examples=60)
@given(
    jobs=st.lists(
        st.tuples(st.integers(0, 30), st.integers(1, 10), st.integers(0, 30)),
        min_size=1,
        max_size=7,
    )
)
def test_jackson_equals_the_best_subset_bound(jobs: list[tuple[int, int, int]]) -> None:
    head, proc, tail = (list(x) for x in zip(*jobs, strict=True))
    assert jackson_preemptive(head, proc, tail) == _subset_bound(head, proc, tail)


@settings(max_examples=15, deadline=None)
@given(data=st.data())
def test_every_bound_below_random_and_heuristic_plans(data: st.DataObject) -> None:
    inst = data.draw(small_instances(max_agents=3, max_tasks=8))
    prep = prepare(inst, None)
    relax = relaxation_bound(prep, 2.0)
    bounds = {**prep.lb_parts, "lb": prep.lb}
    if relax is not None:
        bounds["relax"] = relax.bound
    spans = [s.makespan for s in feasible_schedules(inst, data, 5)]
    for span in spans:
        for name, b in bounds.items():
            assert b <= span, (name, b, span)


@settings(max_examples=10, deadline=None)
@given(inst=small_instances(max_agents=4, max_tasks=8))
def test_cover_plan_is_feasible_and_respects_the_bound(inst: object) -> None:
    prep = prepare(inst, None)  # type: ignore[arg-type]
    relax = relaxation_bound(prep, 2.0)
    if relax is None or relax.start is None or relax.delivered is None:
        return
    sched = cover_plan(prep.inst, relax.start, relax.delivered)
    if sched is not None:
        assert sched.feasible
        assert sched.makespan >= relax.bound
