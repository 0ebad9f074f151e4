"""The route-length LP bound (models.routes): below the fleet's travel and the makespan of every
feasible plan (random, with early resupply visits, heuristic), below the brute-force optimum,
and never below the older work bound it replaces."""

from __future__ import annotations

import json
import math
from dataclasses import replace
from pathlib import Path

from hypothesis import given, settings
from hypothesis import strategies as st

from instances.io import load_instance
from instances.model import Instance
from models.common import prepare
from models.routes import least_visits, route_bound, travel
from tests.models.conftest import feasible_schedules
from tests.models.test_bruteforce import brute_force
from tests.strategies import small_instances

PAPER = Path(__file__).resolve().parents[2] / "instances" / "sets" / "paper"


@settings(max_examples=20, deadline=None)
@given(data=st.data())
def test_route_bound_below_the_travel_and_makespan_of_feasible_plans(data: st.DataObject) -> None:
    inst = data.draw(small_instances(max_agents=3, max_tasks=10))
    rb = route_bound(inst, least_visits(inst), 10.0)
    if rb is None:  # no plan can serve the demand (no resupply point, too little stock)
        return
    for sched in feasible_schedules(inst, data, 6):
        assert rb.total <= travel(inst, sched) + 1e-6
        assert rb.bound <= sched.makespan


@settings(max_examples=25, deadline=None)
@given(inst=small_instances(max_agents=3, max_tasks=12))
def test_route_bound_at_least_the_work_bound(inst: Instance) -> None:
    rb = route_bound(inst, least_visits(inst), 10.0)
    if rb is not None:
        assert rb.bound >= prepare(inst, None).lb_parts["work"]


def test_route_bound_at_least_the_work_bound_with_mixed_capacities(
    tiny_instances: list[Instance],
) -> None:
    for inst in tiny_instances:
        ags = tuple(replace(ag, capacity=30) if ag.id == 0 else ag for ag in inst.agents)
        mixed = inst.with_agents(ags)
        rb = route_bound(mixed, least_visits(mixed), 10.0)
        assert rb is not None and rb.bound >= prepare(mixed, None).lb_parts["work"]


def test_route_bound_below_the_brute_force_optimum(tiny_instances: list[Instance]) -> None:
    for inst in tiny_instances:
        best = brute_force(inst)
        rb = route_bound(inst, least_visits(inst), 10.0)
        assert rb is not None
        if best is not None:
            assert rb.bound <= best


def test_route_bound_on_the_paper_set_between_the_old_bound_and_the_best_plan() -> None:
    name = "paper-s0-k2"
    refs = json.loads((PAPER / "references.json").read_text())["entries"]
    best = next(e["best_makespan"] for e in refs if e["instance"] == name)
    inst = load_instance(PAPER / f"{name}.json")
    prep = prepare(inst, None)
    route = prep.lb_parts["route"]
    assert math.ceil(1.5 * prep.lb_parts["work"]) <= route <= best
    assert prep.lb == route


def test_no_time_no_bound(tiny_instances: list[Instance]) -> None:
    assert route_bound(tiny_instances[0], 0, 0.0) is None


def test_route_lp_skipped_where_it_cannot_raise_the_bound() -> None:
    inst = load_instance(PAPER / "paper-s0-k60.json")  # the stations decide with 60 AGVs
    prep = prepare(inst, None)
    assert "route" not in prep.lb_parts
    assert prep.incumbent is not None
    assert math.ceil(travel(inst, prep.incumbent.schedule) / inst.n_agents) <= prep.lb
