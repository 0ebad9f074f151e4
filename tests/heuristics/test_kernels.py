"""The array engine (heuristics.arraystate / kernels) against the reference path (lns.LNSState).

Same seed, same moves: the two engines must give the same plan, the same W history and the
same acceptance counts (the offline instances here have at most 60 tasks, so the exact polish
after either engine runs too); the evaluator kernel must give evaluate_times' times.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from heuristics import kernels as kn
from heuristics.acceptance import Metropolis
from heuristics.arraystate import ArrayEngine
from heuristics.sa import SAParams, initial_state, solve_sa
from instances.evaluate import EvalState, cut_schedule, evaluate, evaluate_times
from instances.generate import config_for, generate
from instances.greedy import greedy_plan
from instances.model import Instance
from instances.plan import Plan

FCFS = {"station_orders": False, "early_resupply": False, "time_limit": 60.0}


def _paper(agents: int, lines: int, seed: int, batches: int = 2, **kw: float) -> Instance:
    return generate(
        config_for("paper", agents=agents, lines=lines, batches=batches, seed=seed, **kw)
    )


def _both(
    inst: Instance,
    params: SAParams,
    seed: int,
    state: EvalState | None = None,
    tasks: set[int] | None = None,
) -> None:
    runs = [
        solve_sa(inst, params.with_(engine=e), np.random.default_rng(seed), state, tasks)
        for e in ("array", "reference")
    ]
    fast, ref = runs
    assert fast.stats.search.engine == "array" and ref.stats.search.engine == "reference"
    assert fast.plan == ref.plan
    assert fast.stats.search.history_current == ref.stats.search.history_current
    assert fast.stats.search.history_best == ref.stats.search.history_best
    keys = ("accepted", "improved", "iterations", "schedules", "t0", "best_objective")
    for k in (*keys, "polish_iterations", "polish_improved"):  # the shared exact polish
        assert fast.stats.as_dict()[k] == ref.stats.as_dict()[k], k
    assert fast.stats.search.search_agrees and ref.stats.search.search_agrees


@pytest.mark.parametrize(
    ("agents", "lines", "seed", "kw"),
    [
        (6, 12, 0, {}),
        (10, 16, 1, {"critical_share": 0.0}),
        (4, 10, 2, {"critical_share": 1.0, "destroy_size": 6}),
        (8, 12, 3, {"removal_bias": 0.0, "steps": 2, "restarts": 2}),
        (5, 12, 4, {"removal_bias": 2.5}),
    ],
)
def test_array_engine_gives_the_reference_plans(
    agents: int, lines: int, seed: int, kw: dict[str, float]
) -> None:
    params = SAParams(**FCFS, alpha=0.97, **kw)  # type: ignore[arg-type]
    _both(_paper(agents, lines, seed), params, seed)


def test_array_engine_same_plans_online() -> None:
    inst = _paper(8, 16, 5)
    sched = evaluate(inst, greedy_plan(inst))
    state, left = cut_schedule(inst, sched, sched.makespan // 3)
    assert left
    _both(inst, SAParams(**FCFS, alpha=0.97), 7, state, set(left))  # type: ignore[arg-type]
    subset = set(range(inst.n_tasks // 2))
    _both(inst, SAParams(**FCFS, alpha=0.97), 8, initial_state(inst), subset)  # type: ignore[arg-type]


def test_array_engine_same_plans_with_tardiness_penalties() -> None:
    inst = _paper(2, 8, 4, batches=1, deadline_slack=1.0, deadline_ref_agents=8)
    _both(inst, SAParams(**FCFS, alpha=0.95, iterations=150), 0)  # type: ignore[arg-type]


def test_array_engine_python_loop_equals_compiled_loop() -> None:
    """A custom acceptance runs the Python loop over the array engine: same plan."""
    inst = _paper(6, 12, 6)
    params = SAParams(**FCFS, alpha=0.97, exact_polish=False)  # type: ignore[arg-type]
    a = solve_sa(inst, params, np.random.default_rng(3))
    b = solve_sa(inst, params, np.random.default_rng(3), acceptance=Metropolis())
    assert a.stats.search.engine == b.stats.search.engine == "array"
    assert a.plan == b.plan and a.stats.search.history_current == b.stats.search.history_current


def test_exact_space_and_custom_operators_use_the_reference() -> None:
    inst = _paper(3, 3, 0, batches=1)  # 12 tasks: the exact space by default
    assert solve_sa(inst, SAParams(iterations=5), np.random.default_rng(0)).stats.search.engine == (
        "reference"
    )
    assert (
        solve_sa(
            inst, SAParams(iterations=5, engine="reference", **FCFS), np.random.default_rng(0)
        ).stats.search.engine
        == "reference"
    )  # type: ignore[arg-type]


@settings(max_examples=30, deadline=None)
@given(
    seed=st.integers(0, 10_000),
    agents=st.integers(1, 5),
    lines=st.integers(1, 6),
    online=st.booleans(),
)
def test_evaluator_kernel_equals_evaluate_times(
    seed: int, agents: int, lines: int, online: bool
) -> None:
    """Random sequences (deadlocks included) from the start or a mid-plan state."""
    inst = _paper(agents, lines, seed, batches=1)
    rng = np.random.default_rng(seed)
    state, tasks = None, list(range(inst.n_tasks))
    if online:
        sched = evaluate(inst, greedy_plan(inst))
        state, tasks = cut_schedule(inst, sched, int(rng.integers(0, sched.makespan + 1)))
        if not tasks:
            return
    perm = [tasks[int(i)] for i in rng.permutation(len(tasks))]
    owner = rng.integers(0, agents, len(perm))
    plan = Plan.of([[m for m, o in zip(perm, owner, strict=True) if o == k] for k in range(agents)])
    ref = evaluate_times(inst, plan, state)
    eng = ArrayEngine(
        inst, state, sorted(tasks), plan.sequences, penalty=10.0, destroy_size=4,
        removal_bias=1.0, critical_share=0.5,
    )  # fmt: skip
    scored = eng.evaluate(eng.cur)
    assert (scored.w == float("inf")) == bool(ref.deadlock)
    if ref.deadlock:
        return
    assert scored.makespan == ref.makespan
    assert scored.feasible == ref.feasible
    for m in tasks:
        assert eng.e[kn.E_READY, m] == ref.ready[m]
        assert eng.e[kn.E_DELIV, m] == ref.delivered[m]
        assert eng.e[kn.E_QAFTER, m] == ref.stock_after[m]
        assert eng.e[kn.E_START, m] == ref.start[m]


@pytest.mark.parametrize("n", [0, 1, 2, 3, 7, 31, 60])
def test_kernel_draws_are_numpys(n: int) -> None:
    """The kernels' permutation and bounded integer take numpy's draws, in numpy's order: the
    same values and the generator left at the same point of its stream."""
    for seed in range(4):
        ours, numpys = np.random.default_rng(seed), np.random.default_rng(seed)
        assert np.array_equal(kn.permutation(ours, n), numpys.permutation(n))
        for high in range(2, n + 3):
            assert kn.integer(ours, 1, high) == numpys.integers(1, high)
        assert ours.random() == numpys.random()
