"""The validator: hand-made broken schedules, slack it must accept, and random breakage."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace

from hypothesis import assume, given
from hypothesis import strategies as st

from instances.evaluate import EvalState, cut_schedule, evaluate
from instances.greedy import greedy_plan
from instances.model import Agent, Instance
from instances.plan import Plan, Schedule, TaskTimes
from instances.validate import validate_schedule
from tests.strategies import consistent_plans, plans, small_instances


def edit(s: Schedule, m: int, **changes: int) -> Schedule:
    """``s`` with task m's times changed (makespan kept: the caller decides)."""
    times = tuple(replace(t, **changes) if t.task == m else t for t in s.times)
    return replace(s, times=times)


def has(errs: list[str], *words: str) -> bool:
    return any(all(w in e for w in words) for e in errs)


# ---------------------------------------------------------------- hand-made violations


def test_valid_schedule_passes(chain: Instance) -> None:
    assert validate_schedule(chain, evaluate(chain, Plan.of([[0, 1]]))) == []


def test_slack_is_accepted(chain: Instance) -> None:
    s = evaluate(chain, Plan.of([[0, 1]]))
    # task 1 leaves 2 slots later than it could (delivered 9 instead of 7).
    late = replace(edit(s, 1, depart_pickup=8, delivered=9), makespan=9)
    assert validate_schedule(chain, late) == []


def test_delivery_too_early(chain: Instance) -> None:
    s = evaluate(chain, Plan.of([[0, 1]]))
    errs = validate_schedule(chain, edit(s, 0, delivered=3))
    assert has(errs, "AGV 0 task 0", "delivered at 3", "station 1")


def test_arrival_too_early(chain: Instance) -> None:
    s = evaluate(chain, Plan.of([[0, 1]]))
    errs = validate_schedule(chain, edit(s, 0, arrive_pickup=0))
    assert has(errs, "AGV 0 task 0", "arrives at pickup station 0 at 0")


def test_departure_before_ready(chain: Instance) -> None:
    s = evaluate(chain, Plan.of([[0, 1]]))
    errs = validate_schedule(chain, edit(s, 0, depart_pickup=2, delivered=3))
    assert has(errs, "AGV 0 task 0", "before the product is ready at 3")


def test_departure_before_arrival(chain: Instance) -> None:
    s = evaluate(chain, Plan.of([[0, 1]]))
    errs = validate_schedule(chain, edit(s, 0, arrive_pickup=5))
    assert has(errs, "AGV 0 task 0", "before arriving at 5")


def test_ready_must_be_start_plus_tp(chain: Instance) -> None:
    s = evaluate(chain, Plan.of([[0, 1]]))
    errs = validate_schedule(chain, edit(s, 0, ready=2))
    assert has(errs, "task 0", "ready 2 != start 0 + t_p 3", "station 0")


def test_processing_before_input(chain: Instance) -> None:
    s = evaluate(chain, Plan.of([[0, 1]]))
    errs = validate_schedule(chain, edit(s, 1, start_processing=3, ready=5))
    assert has(errs, "task 1", "station 1", "before its input arrives at 4")


def test_processing_before_release(make_instance: Callable[..., Instance]) -> None:
    from tests.instances.conftest import T

    inst = make_instance([[T(0, 1, 3)]], [((0, 0), 10)], releases=(10,))
    s = evaluate(inst, Plan.of([[0]]))
    assert validate_schedule(inst, s) == []
    errs = validate_schedule(inst, edit(s, 0, start_processing=9, ready=12))
    assert has(errs, "task 0", "before batch 0 is released at 10")


def test_station_overlap(contention: Instance) -> None:
    s = evaluate(contention, Plan.of([[0], [1]]))
    errs = validate_schedule(contention, edit(s, 1, start_processing=2, ready=6))
    assert has(errs, "station 0", "task 1 starts at 2 while task 0 is processed until 3")


def test_station_order_of_plan(contention: Instance) -> None:
    s = evaluate(contention, Plan.of([[0], [1]]))
    told = replace(s, plan=Plan.of([[0], [1]], station_orders={0: (1, 0)}))
    assert has(validate_schedule(contention, told), "station 0", "differs from the plan")


def test_dropped_resupply_breaks_stock(resupply_inst: Instance) -> None:
    s = evaluate(resupply_inst, Plan.of([[0]]))
    assert s.times[0].resupply == 1
    errs = validate_schedule(resupply_inst, edit(s, 0, resupply=-1))
    assert has(errs, "AGV 0 task 0", "stock 2 below d_minus 5")


def test_capacity_exceeded(resupply_inst: Instance) -> None:
    s = evaluate(resupply_inst, Plan.of([[0]]))
    full = resupply_inst.with_agents((Agent(id=0, start=(0, 2), stock=18, capacity=20),))
    # the same times without the resupply visit: 18 + d_plus 6 > 20.
    errs = validate_schedule(full, edit(s, 0, resupply=-1))
    assert has(errs, "AGV 0 task 0", "exceeds capacity 20")


def test_wrong_recorded_stock(resupply_inst: Instance) -> None:
    s = evaluate(resupply_inst, Plan.of([[0]]))
    errs = validate_schedule(resupply_inst, edit(s, 0, stock_after=10))
    assert has(errs, "AGV 0 task 0", "recorded stock after delivery 10")


def test_tardiness(make_instance: Callable[..., Instance]) -> None:
    from tests.instances.conftest import T

    inst = make_instance([[T(0, 1, 3, deadline=2, tau=1)]], [((0, 0), 10)])
    s = evaluate(inst, Plan.of([[0]]))  # delivered 4: tardiness 2 > 1
    assert has(validate_schedule(inst, s), "task 0", "tardiness 2 exceeds tau 1")
    assert has(validate_schedule(inst, edit(s, 0, tardiness=0)), "recorded tardiness 0")


def test_makespan_must_be_last_delivery(chain: Instance) -> None:
    s = evaluate(chain, Plan.of([[0, 1]]))
    assert has(validate_schedule(chain, replace(s, makespan=6)), "makespan 6 != last delivery 7")


def test_interleaving_caught(two_lines: Instance) -> None:
    s = evaluate(two_lines, Plan.of([[0, 2], [1, 3]]))
    assert validate_schedule(two_lines, s) == []
    t0, t2 = s.times[0], s.times[2]
    # AGV 0 would pick up task 2 before delivering task 0: carries two tasks at once.
    bad = edit(
        s,
        2,
        arrive_pickup=t0.depart_pickup,
        depart_pickup=t0.depart_pickup,
        start_processing=t2.start_processing,
    )
    assert has(validate_schedule(two_lines, bad), "AGV 0 task 2", "arrives at pickup")


def test_coverage(two_lines: Instance) -> None:
    s = evaluate(two_lines, Plan.of([[0, 2], [1, 3]]))
    missing = replace(s, plan=Plan.of([[0, 2], [1]]))
    assert has(validate_schedule(two_lines, missing), "task 3", "in no AGV's sequence")
    twice = replace(s, plan=Plan.of([[0, 2, 3], [1, 3]]))
    assert has(validate_schedule(two_lines, twice), "task 3", "again by AGV 1")
    wrong = edit(s, 3, agent=0)
    assert has(validate_schedule(two_lines, wrong), "task 3", "times say AGV 0, plan says AGV 1")
    dropped = replace(s, times=tuple(t for t in s.times if t.task != 3))
    assert has(validate_schedule(two_lines, dropped), "task 3", "has no times")
    assert has(validate_schedule(two_lines, dropped, tasks={0, 1, 2, 3, 4}), "task 4", "not served")


def test_state_start_honoured(chain: Instance, chain_state: EvalState) -> None:
    state = chain_state
    s = evaluate(chain, Plan.of([[1]]), state)
    assert validate_schedule(chain, s, state=state) == []
    # pretending the AGV was free at 0: arrival 11 is fine then, but the station was busy.
    early = edit(
        s, 1, start_processing=8, ready=10, arrive_pickup=10, depart_pickup=10, delivered=11
    )
    errs = validate_schedule(chain, replace(early, makespan=11), state=state)
    assert has(errs, "task 1", "station 1 is busy until 9")
    assert has(errs, "AGV 0 task 1", "earliest possible 11")


# ---------------------------------------------------------------- random breakage


def feasible_schedule(data: st.DataObject) -> tuple[Instance, Schedule]:
    inst = data.draw(small_instances())
    s = evaluate(inst, data.draw(consistent_plans(inst)))
    assume(s.feasible)
    return inst, s


@given(st.data())
def test_earlier_delivery_caught(data: st.DataObject) -> None:
    inst, s = feasible_schedule(data)
    t: TaskTimes = data.draw(st.sampled_from(s.times))
    shift = data.draw(st.integers(1, 3))
    errs = validate_schedule(inst, edit(s, t.task, delivered=t.delivered - shift))
    assert has(errs, f"task {t.task}", "delivered at")


@given(st.data())
def test_station_overlap_caught(data: st.DataObject) -> None:
    inst, s = feasible_schedule(data)
    pick = inst.arrays.pickup
    shared = [
        (a, b) for a in s.times for b in s.times if a.task < b.task and pick[a.task] == pick[b.task]
    ]
    assume(shared)
    a, b = data.draw(st.sampled_from(shared))
    first, second = sorted((a, b), key=lambda t: t.start_processing)
    # move the later job onto the earlier one's slot
    moved = edit(
        s,
        second.task,
        start_processing=first.start_processing,
        ready=first.start_processing + inst.tasks[second.task].t_p,
    )
    assert has(validate_schedule(inst, moved), f"station {pick[a.task]}")


@given(st.data())
def test_dropped_stock_caught(data: st.DataObject) -> None:
    inst, s = feasible_schedule(data)
    visits = [t for t in s.times if t.resupply >= 0]
    use_visit: bool = data.draw(st.booleans())
    if visits and use_visit:
        t = data.draw(st.sampled_from(visits))
        errs = validate_schedule(inst, edit(s, t.task, resupply=-1))
        assert has(errs, f"task {t.task}", "stock")
        return
    # an AGV whose first task does not resupply starts with no stock instead
    firsts = [
        seq[0]
        for seq in s.plan.sequences
        if seq and s.times[seq[0]].resupply < 0 and inst.tasks[seq[0]].d_minus > 0
    ]
    assume(firsts)
    m = data.draw(st.sampled_from(firsts))
    k = s.times[m].agent
    agents = tuple(replace(a, stock=0) if a.id == k else a for a in inst.agents)
    errs = validate_schedule(inst.with_agents(agents), s)
    assert has(errs, f"AGV {k} task {m}", "below d_minus")


@given(st.data())
def test_from_state_agrees(data: st.DataObject) -> None:
    """Random plans over the tasks left at a cut of the greedy schedule."""
    inst = data.draw(small_instances())
    full = evaluate(inst, greedy_plan(inst))
    state, left = cut_schedule(inst, full, data.draw(st.integers(0, max(1, full.makespan))))
    plan = data.draw(plans(inst, left))
    s = evaluate(inst, plan, state)
    errs = validate_schedule(inst, s, tasks=set(left), state=state)
    assert (errs == []) == s.feasible, (errs, s.violations, s.deadlock)


def test_own_distances_catch_a_changed_floor(chain: Instance) -> None:
    """The validator measures the floor itself: block (3,1) and the old times are too short."""
    s = evaluate(chain, Plan.of([[0, 1]]))
    walled = replace(chain, blocked=frozenset({(3, 1)})).checked()
    assert walled.dist[0, 1] == 3  # (2,1) -> (2,0) -> (3,0) -> (4,0)
    errs = validate_schedule(walled, s)
    assert has(errs, "AGV 0 task 0", "delivered at 4", "earliest possible 6")
