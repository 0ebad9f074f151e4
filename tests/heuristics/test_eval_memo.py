"""heuristics.incremental.FastEvaluator's memo of timed plans: it must return exactly what
the evaluator pass returns, and a search must find the same plans with it as without it."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import heuristics.incremental as inc
import heuristics.sa as sa
from heuristics.incremental import FastEvaluator, plan_key
from heuristics.sa import SAParams, solve_sa
from instances.evaluate import EvalTimes, evaluate_times
from instances.generate import config_for, generate
from instances.plan import Plan
from tests.strategies import plans, small_instances, with_explicit_choices


@settings(max_examples=25, deadline=None)
@given(data=st.data())
def test_memo_returns_the_evaluators_times(data: st.DataObject) -> None:
    inst = data.draw(small_instances(max_agents=3, max_tasks=8))
    drawn = data.draw(st.lists(plans(inst), min_size=1, max_size=4))
    explicit = [data.draw(with_explicit_choices(inst, p)) for p in drawn]
    pool = drawn + explicit
    order = data.draw(st.lists(st.integers(0, len(pool) - 1), min_size=1, max_size=12))
    fast = FastEvaluator(inst, None, memo_size=2)  # small: entries are evicted and re-timed
    for i in order:
        assert fast(pool[i]) == evaluate_times(inst, pool[i])
    assert len(fast._memo) <= 2


def test_plan_key_tells_explicit_choices_apart() -> None:
    seqs = ((0, 1), (2,))
    keys = {
        plan_key(Plan(seqs)),
        plan_key(Plan(seqs, resupply={})),  # no visits at all, not "by need"
        plan_key(Plan(seqs, resupply={1: 0})),
        plan_key(Plan(seqs, station_orders={0: (0, 1)})),
        plan_key(Plan(seqs, station_orders={0: (1, 0)})),
    }
    assert len(keys) == 5
    assert plan_key(Plan(seqs, resupply={1: 0})) == plan_key(Plan(seqs, resupply={1: 0}))


def _solve(monkeypatch: pytest.MonkeyPatch, memo: int) -> tuple[object, ...]:
    """An exact-space tiny solve (station orders, resupply visits), cut to 1500 moves; then
    every plan the memo still keeps is timed afresh: no caller wrote into the kept times."""
    made: list[Spy] = []

    class Spy(FastEvaluator):
        def __init__(self, *args: Any, **kw: Any) -> None:
            super().__init__(*args, **kw)
            self.seen: dict[object, Plan] = {}
            made.append(self)

        def __call__(self, plan: Plan, inputs: dict[int, int] | None = None) -> EvalTimes:
            self.seen[plan_key(plan)] = plan
            return super().__call__(plan, inputs)

    sa.warm_kernels()  # its own solves are not this one's
    monkeypatch.setattr(inc, "MEMO_SIZE", memo)
    monkeypatch.setattr(sa, "FastEvaluator", Spy)
    inst = generate(config_for("small", agents=3, lines=5, seed=1))
    rng = np.random.default_rng(3)
    res = solve_sa(inst, SAParams(iterations=1500, time_limit=None), rng)
    assert res.stats.search.station_orders and res.stats.iterations == 1500
    assert len(made) == 1 and len(made[0]._memo) >= (memo > 0)
    for key, times in made[0]._memo.items():
        assert times == evaluate_times(inst, made[0].seen[key])
    assert res.plan is not None
    return res.plan, res.makespan, res.stats, str(rng.bit_generator.state)


def test_a_search_is_the_same_with_and_without_the_memo(monkeypatch: pytest.MonkeyPatch) -> None:
    with_memo = _solve(monkeypatch, inc.MEMO_SIZE)
    assert with_memo == _solve(monkeypatch, 0)
