"""LNS operators and the incremental timing: deadlock safety, coverage, exactness."""

from __future__ import annotations

from itertools import pairwise

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from heuristics.incremental import Estimates, FastEvaluator, SeqTimer, fcfs_ready
from heuristics.lns import (
    LNSState,
    _remove,
    best_insertion,
    critical_path,
    insert_best,
    remove_by_mu,
    remove_critical,
    remove_critical_path,
)
from heuristics.sa import initial_state, objective, penalised, task_limits
from instances.evaluate import EvalState, evaluate, evaluate_times
from instances.generate import config_for, generate
from instances.greedy import greedy_plan
from instances.model import Instance
from instances.plan import Plan


def _inst(seed: int, agents: int, lines: int, preset: str = "small") -> Instance:
    if preset == "small":
        return generate(config_for("small", agents=agents, lines=lines, seed=seed))
    return generate(config_for("paper", agents=agents, lines=lines, batches=2, seed=seed))


def _state(
    inst: Instance, destroy_size: int = 4, bias: float = 1.0, exact: bool = False
) -> LNSState:
    plan = greedy_plan(inst)
    todo = list(range(inst.n_tasks))
    times = evaluate_times(inst, plan, None)
    return LNSState.start(
        inst,
        plan.sequences,
        times,
        todo,
        None,
        penalty=10.0,
        destroy_size=destroy_size,
        removal_bias=bias,
        station_orders=exact,
        early_resupply=exact,
    )


def _assert_keys_topological(st_: LNSState) -> None:
    up = st_.inst.arrays.upstream
    for seq in st_.seqs:
        for a, b in pairwise(seq):
            assert st_.key[a] < st_.key[b]
    for m in st_.tasks():
        if up[m] >= 0:
            assert st_.key[up[m]] < st_.key[m]


def test_evaluate_times_equal_evaluate() -> None:
    inst = _inst(3, 5, 12, "paper")
    plan = greedy_plan(inst)
    sched, raw = evaluate(inst, plan), evaluate_times(inst, plan, None)
    assert raw.makespan == sched.makespan and raw.feasible == sched.feasible
    for t in sched.times:
        assert raw.delivered[t.task] == t.delivered
        assert raw.ready[t.task] == t.ready
        assert raw.stock_after[t.task] == t.stock_after


@settings(max_examples=25, deadline=None)
@given(
    seed=st.integers(0, 10_000),
    agents=st.integers(1, 4),
    lines=st.integers(1, 6),
    rounds=st.integers(1, 15),
)
def test_destroy_repair_never_deadlocks_and_keeps_tasks(
    seed: int, agents: int, lines: int, rounds: int
) -> None:
    inst = _inst(seed, agents, lines)
    rng = np.random.default_rng(seed)
    cur = _state(inst)
    for r in range(rounds):
        cand = cur.copy()
        (remove_by_mu, remove_critical, remove_critical_path)[r % 3](cand, rng)
        assert cand.removed and not set(cand.removed) & set(cand.tasks())
        best_insertion(cand, rng)
        assert not cand.removed
        assert sorted(cand.tasks()) == list(range(inst.n_tasks))
        _assert_keys_topological(cand)
        sched = evaluate(inst, cand.plan())
        assert not sched.deadlock
        cand.refresh(cand.plan().sequences, evaluate_times(inst, cand.plan(), None))
        _assert_keys_topological(cand)
        cur = cand


def _assert_critical_chain(inst: Instance, st_: LNSState) -> None:
    """Each link of the critical path is a binding constraint of the true schedule."""
    sched = evaluate(inst, st_.plan())
    times = {t.task: t for t in sched.times}
    path = critical_path(st_)
    assert path and times[path[0]].delivered == sched.makespan
    assert len(set(path)) == len(path)
    a = inst.arrays
    for m, j in pairwise(path):
        t = times[m]
        if t.arrive_pickup > t.ready:  # the AGV was late: its previous task
            seq = next(q for q in st_.plan().sequences if m in q)
            assert seq.index(j) == seq.index(m) - 1
        elif j == a.upstream[m]:  # waited for the input
            assert t.start_processing == times[j].delivered
        else:  # waited for the station
            assert a.pickup[j] == a.pickup[m] and times[j].ready == t.start_processing


@settings(max_examples=25, deadline=None)
@given(
    seed=st.integers(0, 10_000),
    agents=st.integers(1, 4),
    lines=st.integers(1, 6),
    exact=st.booleans(),
)
def test_critical_path_follows_binding_constraints(
    seed: int, agents: int, lines: int, exact: bool
) -> None:
    """From the last delivery back, every link is the reason the later task is not earlier;
    the destroy removes 1..destroy_size of its tasks and the repair puts them back."""
    inst = _inst(seed, agents, lines)
    rng = np.random.default_rng(seed)
    cur = _state(inst, exact=exact)
    for _ in range(4):
        _assert_critical_chain(inst, cur)
        path = critical_path(cur)
        cand = cur.copy()
        remove_critical_path(cand, rng)
        assert 1 <= len(cand.removed) <= min(cand.destroy_size, len(path))
        assert set(cand.removed) <= set(path)
        best_insertion(cand, rng)
        assert sorted(cand.tasks()) == list(range(inst.n_tasks))
        plan = cand.plan()
        assert not evaluate(inst, plan).deadlock
        cand.refresh(plan.sequences, evaluate_times(inst, plan, None))
        cur = cand


def test_adversarial_repair_stays_deadlock_free() -> None:
    """Remove whole lines, many tasks at once, on a larger fleet: still no cycle."""
    inst = _inst(7, 6, 16, "paper")
    rng = np.random.default_rng(1)
    cur = _state(inst, destroy_size=30, bias=3.0)
    for _ in range(30):
        cand = cur.copy()
        remove_by_mu(cand, rng)
        best_insertion(cand, rng)
        assert not evaluate(inst, cand.plan()).deadlock
        cur = cand


def test_removal_bias_prefers_high_mu() -> None:
    inst = _inst(0, 3, 20, "paper")  # 4 stages per line
    rng = np.random.default_rng(0)
    base = _state(inst, destroy_size=1, bias=2.0)
    counts = np.zeros(5)
    for _ in range(400):
        cand = base.copy()
        remove_by_mu(cand, rng)
        counts[inst.arrays.mu[cand.removed[0]]] += 1
    # P(mu) proportional to mu^2 over equal numbers of tasks per stage: 1:4:9:16
    assert counts[4] > 8 * counts[1] and counts[1] > 0
    uniform = _state(inst, destroy_size=1, bias=0.0)
    counts[:] = 0
    for _ in range(400):
        cand = uniform.copy()
        remove_by_mu(cand, rng)
        counts[inst.arrays.mu[cand.removed[0]]] += 1
    assert counts[4] < 2 * counts[1]


def test_retime_is_exact_given_true_ready_times() -> None:
    """The per-AGV recursion equals the evaluator when fed the evaluator's ready times."""
    inst = _inst(5, 8, 20, "paper")
    plan = greedy_plan(inst)
    raw = evaluate_times(inst, plan, None)
    timer = SeqTimer(inst, None)
    deliv, qafter = [0] * inst.n_tasks, [0] * inst.n_tasks
    for k, seq in enumerate(plan.sequences):
        timer.retime(k, list(seq), 0, raw.ready, deliv, qafter)
    for seq in plan.sequences:
        for m in seq:
            assert deliv[m] == raw.delivered[m] and qafter[m] == raw.stock_after[m]


def test_insertion_estimate_matches_evaluator_when_nothing_else_moves() -> None:
    """Insert a last-stage task anywhere: whenever the true evaluation leaves every other
    AGV's times unchanged and m's ready time is the FCFS estimate, the estimated new end of
    the AGV must equal the evaluator's."""
    inst = _inst(2, 4, 10, "paper")
    plan = greedy_plan(inst)
    a = inst.arrays
    state0 = initial_state(inst)
    checked = 0
    for m in [t for t in range(inst.n_tasks) if a.downstream[t] < 0][:12]:
        rest = [[t for t in s if t != m] for s in plan.sequences]
        tasks = [t for s in rest for t in s]
        part = Plan.of(rest)
        raw = evaluate_times(inst, part, state0)
        st_ = LNSState.start(
            inst, part.sequences, raw, tasks, state0, penalty=0.0, destroy_size=1, removal_bias=1.0
        )
        st_.planned[m] = True
        inp = raw.delivered[a.upstream[m]] if a.upstream[m] >= 0 else a.release[m]
        est_ready = fcfs_ready(st_.jobs[a.pickup[m]], inp, m, a.t_p[m])
        est = Estimates(st_.ready, st_.deliv, st_.qafter, list(a.upstream))
        for k, seq in enumerate(rest):
            for i in range(len(seq) + 1):
                res = st_.timer.try_insert(k, seq, i, m, est_ready, est, 0, 0.0, None)
                assert res is not None
                new = [list(s) for s in rest]
                new[k].insert(i, m)
                true = evaluate_times(inst, Plan.of(new), state0)
                others_same = all(
                    true.delivered[t] == raw.delivered[t]
                    for j, s in enumerate(rest)
                    if j != k
                    for t in s
                )
                ready_same = all(true.ready[t] == raw.ready[t] for t in seq)
                if others_same and ready_same and true.ready[m] == est_ready:
                    assert res[0] == true.delivered[new[k][-1]]
                    checked += 1
    assert checked > 20


def test_insert_best_places_task_and_updates_estimates() -> None:
    inst = _inst(4, 3, 6)
    st_ = _state(inst)
    m = st_.tasks()[-1]
    cand = st_.copy()
    _remove(cand, [m])
    cand.removed = []
    insert_best(cand, m)
    assert cand.agent[m] >= 0 and m in cand.seqs[cand.agent[m]]
    assert any(j[1] == m for j in cand.jobs[inst.arrays.pickup[m]])


@pytest.mark.parametrize("slack", [1.0, 1.5])
def test_penalised_equals_objective(slack: float) -> None:
    inst = generate(
        config_for(
            "paper",
            agents=3,
            lines=12,
            batches=2,
            seed=9,
            deadline_slack=slack,
            deadline_ref_agents=12,
        )
    )
    plan = greedy_plan(inst)
    sched = evaluate(inst, plan)
    w = penalised(
        task_limits(inst), list(range(inst.n_tasks)), evaluate_times(inst, plan, None), 10.0
    )
    assert w == objective(sched, inst, 10.0)
    if not sched.feasible:
        assert w > sched.makespan


def _random_state(inst: Instance, rng: np.random.Generator) -> EvalState:
    free_cells = [
        (x, y) for y in range(inst.height) for x in range(inst.width) if inst.is_free((x, y))
    ]
    return EvalState(
        agent_time=tuple(int(t) for t in rng.integers(0, 30, inst.n_agents)),
        agent_cell=tuple(
            free_cells[int(i)] for i in rng.integers(0, len(free_cells), inst.n_agents)
        ),
        agent_stock=tuple(int(q) for q in rng.integers(0, 11, inst.n_agents)),
        input_time={},
        station_free=tuple(int(t) for t in rng.integers(0, 20, inst.n_stations)),
    )


@settings(max_examples=40, deadline=None)
@given(
    seed=st.integers(0, 10_000),
    agents=st.integers(1, 4),
    lines=st.integers(1, 5),
    with_state=st.booleans(),
    orders=st.booleans(),
    resupply=st.booleans(),
)
def test_fast_evaluator_equals_evaluate(
    seed: int, agents: int, lines: int, with_state: bool, orders: bool, resupply: bool
) -> None:
    """Random plans (any order, so deadlocks too), states, station orders, resupply maps."""
    inst = _inst(seed, agents, lines)
    rng = np.random.default_rng(seed)
    perm = [int(m) for m in rng.permutation(inst.n_tasks)]
    owner = rng.integers(0, agents, inst.n_tasks)
    seqs = [[m for m in perm if owner[m] == k] for k in range(agents)]
    a = inst.arrays
    station_orders = None
    if orders:
        station_orders = {}
        for s in range(inst.n_stations):
            mine = [m for m in perm if a.pickup[m] == s]
            if mine:
                station_orders[s] = tuple(int(m) for m in rng.permutation(mine))
    resupply_map = None
    if resupply and inst.n_resupply:
        resupply_map = {m: int(rng.integers(inst.n_resupply)) for m in perm if rng.random() < 0.4}
    plan = Plan.of(seqs, resupply=resupply_map, station_orders=station_orders)
    state = _random_state(inst, rng) if with_state else None
    sched = evaluate(inst, plan, state)
    fast = FastEvaluator(inst, state)(plan)
    assert fast.makespan == sched.makespan
    assert bool(fast.deadlock) == bool(sched.deadlock)
    assert fast.feasible == sched.feasible
    assert len(fast.violations) == len(sched.violations)
    for t in sched.times:
        assert fast.delivered[t.task] == t.delivered
        assert fast.ready[t.task] == t.ready
        assert fast.start[t.task] == t.start_processing
        assert fast.stock_after[t.task] == t.stock_after
    assert fast == FastEvaluator(inst, state)(plan)  # no state leaks between calls
    if state is not None:  # extra inputs behave exactly like the state's known inputs
        first = {m for s in seqs for m in s[:1]}
        extra = {m: 5 + m for m in first if a.upstream[m] >= 0}
        partial = [[m for m in s if m not in {a.upstream[x] for x in extra}] for s in seqs]
        plan2 = Plan.of(partial)
        with_inputs = EvalState(
            state.agent_time, state.agent_cell, state.agent_stock, {**extra}, state.station_free
        )
        ref = evaluate(inst, plan2, with_inputs, check=False)
        got = FastEvaluator(inst, state)(plan2, extra)
        assert got.makespan == ref.makespan and bool(got.deadlock) == bool(ref.deadlock)
