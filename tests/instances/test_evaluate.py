"""The evaluator on hand-checked tiny instances, deadlocks, and random small instances.

Corridor geometry and distances are in ``conftest.py``; every expected time below is
worked out by hand from them.
"""

from __future__ import annotations

from collections.abc import Callable

import pytest
from hypothesis import given
from hypothesis import strategies as st

from instances.errors import InputError
from instances.evaluate import EvalState, cut_schedule, estimated_makespan, evaluate, origin_rows
from instances.generate import config_for, generate
from instances.greedy import greedy_plan
from instances.model import UNREACHABLE, Instance
from instances.plan import Plan, Schedule
from instances.result import Result
from instances.validate import validate_schedule
from tests.instances.conftest import T
from tests.strategies import (
    consistent_plans,
    plans,
    random_plans,
    small_instances,
    with_explicit_choices,
)


def times_of(s: Schedule, m: int) -> tuple[int, int, int, int, int]:
    """(arrive_pickup, start_processing, ready, depart_pickup, delivered) of task m."""
    t = next(t for t in s.times if t.task == m)
    return t.arrive_pickup, t.start_processing, t.ready, t.depart_pickup, t.delivered


def assert_valid(inst: Instance, s: Schedule) -> None:
    assert s.feasible, s.violations + s.deadlock
    assert validate_schedule(inst, s) == []


# ---------------------------------------------------------------- hand-checked times


def test_corridor_distances(chain: Instance) -> None:
    d = chain.dist
    assert (d[0, 1], d[1, 2], d[0, 2]) == (1, 1, 6)
    assert d[chain.start_node(0), 0] == 1
    assert d[chain.start_node(0), 1] == 4
    assert d[1, 1] == 0


def test_chain_waits_at_pickup(chain: Instance) -> None:
    s = evaluate(chain, Plan.of([[0, 1]]))
    # task 0: start 0 (release), ready 3; AGV arrives at 1 and waits to 3; 3 + d(S0,S1)=1.
    assert times_of(s, 0) == (1, 0, 3, 3, 4)
    # task 1: input = delivery of task 0 at 4; ready 6; AGV already at S1 (d = 0); 6 + 1.
    assert times_of(s, 1) == (4, 4, 6, 6, 7)
    assert s.makespan == 7
    assert s.total_wait == 2 + 2
    assert estimated_makespan(chain, Plan.of([[0, 1]])) == (7, True)
    assert_valid(chain, s)


def test_fcfs_ties_by_task_id(contention: Instance) -> None:
    s = evaluate(contention, Plan.of([[0], [1]]))
    # both inputs at 0: task 0 first (lower id) 0..3, task 1 3..7.
    assert times_of(s, 0) == (1, 0, 3, 3, 4)
    # AGV 1 arrives at 1, waits until 7, then d(S0,S2) = 6.
    assert times_of(s, 1) == (1, 3, 7, 7, 13)
    assert s.makespan == 13
    assert_valid(contention, s)


def test_explicit_station_order(contention: Instance) -> None:
    plan = Plan.of([[0], [1]], station_orders={0: (1, 0)})
    s = evaluate(contention, plan)
    assert times_of(s, 1) == (1, 0, 4, 4, 10)
    assert times_of(s, 0) == (1, 4, 7, 7, 8)
    assert s.makespan == 10
    assert_valid(contention, s)


def test_fcfs_by_input_arrival_and_contention(arrival_order: Instance) -> None:
    s = evaluate(arrival_order, Plan.of([[0, 1], [2]]))
    # task 0 at S1: ready 1; AGV 0 needs d((0,0),S1) = 4; delivered 4 + 1 = 5.
    assert times_of(s, 0) == (4, 0, 1, 4, 5)
    # task 2 (input at release 0) takes S0 first although its id is higher: 0..8.
    assert times_of(s, 2) == (1, 0, 8, 8, 9)
    # task 1: input 5, but S0 busy until 8 -> 8..10; AGV 0 is at S0 since 5; 10 + 6.
    assert times_of(s, 1) == (5, 8, 10, 10, 16)
    assert s.makespan == 16
    assert_valid(arrival_order, s)


def test_resupply_detour_least_cost_point(resupply_inst: Instance) -> None:
    s = evaluate(resupply_inst, Plan.of([[0]]))
    t = s.times[0]
    # stock 2 < d_minus 5: via R1 (2,0): d((0,2),R1)=4 + refill 2 + d(R1,S0)=1 = 7
    # (R0 (8,2) would cost 8 + 2 + 7 = 17).
    assert times_of(s, 0) == (7, 0, 1, 7, 8)
    assert (t.resupply, t.stock_before, t.stock_after) == (1, 20 - 6, 20 - 6 - 5)
    assert_valid(resupply_inst, s)


def test_explicit_resupply_point(resupply_inst: Instance) -> None:
    s = evaluate(resupply_inst, Plan.of([[0]], resupply={0: 0}))
    assert times_of(s, 0) == (17, 0, 1, 17, 18)
    assert s.times[0].resupply == 0
    assert_valid(resupply_inst, s)


def test_explicit_no_resupply_is_a_stock_violation(resupply_inst: Instance) -> None:
    s = evaluate(resupply_inst, Plan.of([[0]], resupply={}))
    assert not s.feasible
    assert times_of(s, 0)[0] == 1  # straight to S0
    assert any("AGV 0 task 0" in v and "stock 2" in v for v in s.violations)
    assert validate_schedule(resupply_inst, s) != []


def test_resupply_when_capacity_exceeded(make_instance: Callable[..., Instance]) -> None:
    inst = make_instance(
        [[T(0, 1, 1, d_plus=6, d_minus=1)], [T(1, 2, 1, d_plus=12, d_minus=2)]],
        [((0, 2), 10)],
        resupply=((8, 2), (2, 0)),
        refill_time=2,
    )
    s = evaluate(inst, Plan.of([[0, 1]]))
    assert times_of(s, 0) == (1, 0, 1, 1, 2)
    # stock 9 + d_plus 12 > 20: from S1 via R1 (2,0): 2 + refill 2 + 2 = 6 (R0: 4 + 2 + 4).
    assert times_of(s, 1) == (8, 0, 1, 8, 9)
    t1 = s.times[1]
    assert (t1.resupply, t1.stock_before, t1.stock_after) == (1, 8, 6)
    assert_valid(inst, s)


def test_tardiness_limit(make_instance: Callable[..., Instance]) -> None:
    # the chain delivers task 1 at 7: tardiness 7 - 3 = 4.
    late = make_instance([[T(0, 1, 3), T(1, 2, 2, deadline=3, tau=3)]], [((0, 0), 10)])
    s = evaluate(late, Plan.of([[0, 1]]))
    assert not s.feasible and s.times[1].tardiness == 4
    assert any("task 1" in v and "tardiness 4" in v for v in s.violations)
    assert any("task 1" in v and "tau" in v for v in validate_schedule(late, s))
    ok = make_instance([[T(0, 1, 3), T(1, 2, 2, deadline=3, tau=4)]], [((0, 0), 10)])
    s = evaluate(ok, Plan.of([[0, 1]]))
    assert s.feasible and s.total_tardiness == 4
    assert_valid(ok, s)


def test_batch_release_delays_processing(make_instance: Callable[..., Instance]) -> None:
    inst = make_instance(
        [[T(0, 1, 3)], [T(0, 1, 2)]], [((0, 0), 10)], batch_of_line=[0, 1], releases=(0, 20)
    )
    s = evaluate(inst, Plan.of([[0, 1]]))
    assert times_of(s, 0) == (1, 0, 3, 3, 4)
    # back from S1 to S0: 1 step, arrives 5, input released at 20 -> ready 22, then 1 step.
    assert times_of(s, 1) == (5, 20, 22, 22, 23)
    assert_valid(inst, s)


def test_from_state(chain: Instance, chain_state: EvalState) -> None:
    state = chain_state
    s = evaluate(chain, Plan.of([[1]]), state)
    # start max(9, 8) = 9, ready 11; (2,1) -> (3,1) is 1 step: arrive 11; deliver 12.
    assert times_of(s, 1) == (11, 9, 11, 11, 12)
    assert s.makespan == 12 and s.feasible
    assert validate_schedule(chain, s, state=state) == []
    assert estimated_makespan(chain, Plan.of([[1]]), state) == (12, True)


def test_state_needs_upstream_input(chain: Instance) -> None:
    state = EvalState(
        agent_time=(0,),
        agent_cell=((0, 0),),
        agent_stock=(5,),
        input_time={},
        station_free=(0, 0, 0),
    )
    with pytest.raises(InputError):
        evaluate(chain, Plan.of([[1]]), state)


@pytest.mark.parametrize("seqs", [[[0, 0, 1]], [[0]], [[0, 1, 5]], [[0], [1]]])
def test_bad_plans_rejected(chain: Instance, seqs: list[list[int]]) -> None:
    with pytest.raises(InputError):
        evaluate(chain, Plan.of(seqs))


# ---------------------------------------------------------------- deadlocks


def test_deadlock_self_cycle(chain: Instance) -> None:
    s = evaluate(chain, Plan.of([[1, 0]]))
    assert not s.feasible
    assert len(s.deadlock) == 1
    msg = s.deadlock[0]
    assert "AGV 0 waits: task 1 needs task 0 delivered (held by AGV 0)" in msg
    assert estimated_makespan(chain, Plan.of([[1, 0]]))[1] is False
    assert any("deadlock" in v for v in validate_schedule(chain, s))


def test_a_deadlocked_result_has_no_makespan(chain: Instance) -> None:
    res = Result.of_schedule("mine", evaluate(chain, Plan.of([[1, 0]])), 0.1)
    assert res.status == "infeasible" and res.makespan is None and res.cost() == float("inf")
    assert "AGV 0 waits" in res.message


def test_deadlock_two_agv_cycle(two_lines: Instance) -> None:
    s = evaluate(two_lines, Plan.of([[1, 2], [3, 0]]))
    assert not s.feasible
    msg = s.deadlock[0]
    assert "task 1 needs task 0 delivered (held by AGV 1)" in msg
    assert "task 3 needs task 2 delivered (held by AGV 0)" in msg


def test_deadlock_through_station_order(make_instance: Callable[..., Instance]) -> None:
    # line S0 -> S1 -> S0 -> S2; station 0 is told to process task 2 before task 0,
    # but task 2's input needs task 1, which needs task 0.
    inst = make_instance([[T(0, 1, 1), T(1, 0, 1), T(0, 2, 1)]], [((0, 0), 10), ((0, 2), 10)])
    s = evaluate(inst, Plan.of([[0], [1, 2]], station_orders={0: (2, 0)}))
    assert not s.feasible
    msg = s.deadlock[0]
    assert "task 0 queued at station 0 behind task 2, which needs task 1" in msg
    assert "task 1 needs task 0 delivered" in msg


def test_deadlock_large_plan_returns() -> None:
    # reversed greedy sequences on the paper preset: many cross-AGV cycles; must terminate.
    inst = generate(config_for("paper", agents=20, seed=0))
    plan = greedy_plan(inst)
    rev = Plan.of([list(reversed(s)) for s in plan.sequences])
    s = evaluate(inst, rev)
    assert not s.feasible and s.deadlock
    assert s.deadlock[0].startswith("deadlock: ")


# ---------------------------------------------------------------- random small instances


@given(st.data())
def test_consistent_plans_never_deadlock_and_validate(data: st.DataObject) -> None:
    inst = data.draw(small_instances())
    plan = data.draw(consistent_plans(inst))
    s = evaluate(inst, plan)
    assert not s.deadlock
    assert all(t.delivered >= 0 for t in s.times)
    errs = validate_schedule(inst, s)
    assert (errs == []) == s.feasible, (errs, s.violations)
    assert estimated_makespan(inst, plan) == (s.makespan, s.feasible)


@given(st.data())
def test_random_plans_agree_with_validator(data: st.DataObject) -> None:
    inst = data.draw(small_instances())
    plan = data.draw(plans(inst))
    s = evaluate(inst, plan)
    errs = validate_schedule(inst, s)
    assert (errs == []) == s.feasible, (errs, s.violations, s.deadlock)
    if s.deadlock:
        assert any(t.delivered < 0 for t in s.times)
    else:
        assert all(t.delivered >= 0 for t in s.times)
    assert estimated_makespan(inst, plan) == (s.makespan, s.feasible)


@given(st.data())
def test_evaluated_station_orders_reproduce_schedule(data: st.DataObject) -> None:
    """Feeding back the executed station orders and resupply visits changes nothing."""
    inst = data.draw(small_instances())
    plan = data.draw(random_plans(inst))
    s = evaluate(inst, plan)
    if s.deadlock:
        return
    orders = s.station_orders(inst.n_stations, inst.arrays.pickup)
    res = {t.task: t.resupply for t in s.times if t.resupply >= 0}
    s2 = evaluate(inst, Plan.of(plan.sequences, resupply=res, station_orders=orders))
    assert s2.times == s.times and s2.makespan == s.makespan
    assert validate_schedule(inst, s2) == validate_schedule(inst, s) or not s.feasible


@given(st.data())
def test_explicit_choices_agree_with_validator(data: st.DataObject) -> None:
    inst = data.draw(small_instances())
    plan = data.draw(with_explicit_choices(inst, data.draw(plans(inst))))
    s = evaluate(inst, plan)
    errs = validate_schedule(inst, s)
    assert (errs == []) == s.feasible, (errs, s.violations, s.deadlock)
    if not s.deadlock and any("stock" in v for v in s.violations):
        assert any("stock" in e for e in errs)


def test_state_input_and_planned_upstream_conflict(chain: Instance) -> None:
    state = EvalState(
        agent_time=(0,),
        agent_cell=((0, 0),),
        agent_stock=(5,),
        input_time={1: 3},
        station_free=(0, 0, 0),
    )
    with pytest.raises(InputError, match="upstream 0 is in the plan"):
        evaluate(chain, Plan.of([[0, 1]]), state)


@given(st.data())
def test_origin_rows_from_state_brute_force(data: st.DataObject) -> None:
    inst = data.draw(small_instances())
    full = evaluate(inst, greedy_plan(inst))
    state, _ = cut_schedule(inst, full, data.draw(st.integers(0, max(1, full.makespan))))
    rows, vias, points = origin_rows(inst, state)
    cd = inst.cell_distances
    r0 = inst.n_stations
    for k, cell in enumerate(state.agent_cell):
        d = [
            min(int(cd[inst.flat(cell), inst.flat(c)]) for c in cells) for cells in inst.node_cells
        ]
        n_t = inst.n_targets  # start columns are not computed: nothing travels to a start
        assert rows[k][:n_t] == d[:n_t] and set(rows[k][n_t:]) <= {UNREACHABLE}
        for n in range(len(d)):
            legs = [
                d[r0 + r] + inst.refill_time + int(inst.dist[r0 + r, n])
                for r in range(inst.n_resupply)
            ]
            assert vias[k][n] == min(legs) and legs[points[k][n]] == min(legs)
    # memoised: a caller replacing rows must not change the next answer
    rows[0] = []
    assert origin_rows(inst, state)[0][0][: inst.n_targets] == [
        min(int(cd[inst.flat(state.agent_cell[0]), inst.flat(c)]) for c in cells)
        for cells in inst.node_cells[: inst.n_targets]
    ]
