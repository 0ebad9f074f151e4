"""Window energy (models.energy): the window LP is at most the travel of every feasible
plan's part inside the window, so a feasible schedule never breaks a window cut."""

from __future__ import annotations

from hypothesis import given, settings
from hypothesis import strategies as st

from instances.model import Instance
from instances.plan import Schedule
from models.common import prepare
from models.energy import WindowLp, window_excess
from tests.models.conftest import feasible_schedules
from tests.strategies import small_instances


def _window_travel(inst: Instance, sched: Schedule, lo: int, hi: int) -> tuple[list[int], int]:
    """The tasks departing at or after ``lo`` and delivered by ``hi``, and the fleet's travel
    from the first one's departure to the last one's delivery, per AGV, summed."""
    a, d = inst.arrays, inst.dist
    tasks, total = [], 0
    for k, seq in enumerate(sched.plan.sequences):
        prev = inst.start_node(k)
        first = True
        for m in seq:
            t = sched.times[m]
            if t.depart_pickup >= lo and t.delivered <= hi:
                tasks.append(m)
                if not first:
                    if t.resupply >= 0:
                        u = inst.resupply_node(t.resupply)
                        total += int(d[prev, u]) + inst.refill_time + int(d[u, a.pickup[m]])
                    else:
                        total += int(d[prev, a.pickup[m]])
                total += int(d[a.pickup[m], a.delivery[m]])
                first = False
            prev = a.delivery[m]
    return tasks, total


@settings(max_examples=20, deadline=None)
@given(data=st.data())
def test_window_lp_below_the_travel_and_no_window_cut_broken(data: st.DataObject) -> None:
    """Two properties of the same feasible schedules (drawing them, an SA/LNS run each, is
    the cost; one test draws them for both): the window LP is at most the travel inside
    each window, and a feasible schedule breaks no window cut (checked over 20 instances,
    formerly 15 in a test of its own)."""
    inst = data.draw(small_instances(max_agents=3, max_tasks=10))
    lp = WindowLp(inst)
    for sched in feasible_schedules(inst, data, 4):
        top = sched.makespan
        for _ in range(3):
            lo = data.draw(st.integers(0, max(0, top)))
            hi = data.draw(st.integers(lo, max(lo, top)))
            tasks, used = _window_travel(inst, sched, lo, hi)
            if not tasks:
                continue
            value = lp.travel(tasks)
            assert value is not None
            assert value <= used + 1e-6
            assert used <= inst.n_agents * (hi - lo)
        delivered = [t.delivered for t in sched.times]
        found = window_excess(inst, delivered, step=data.draw(st.integers(1, 5)))
        assert found is not None and found.complete
        assert found.excess <= 1e-6


def test_a_crowded_window_is_found(tiny_instances: list[Instance]) -> None:
    """Two lines delivered at their earliest possible times by one AGV: it cannot carry both
    first tasks at once, so some window cut is broken (the check is not vacuous)."""
    for inst in tiny_instances:
        if inst.n_tasks < 4:
            continue
        one = inst.with_agents(inst.agents[:1])
        found = window_excess(one, prepare(one, None).est_t, step=1)
        assert found is not None and found.excess > 0
