"""Whole episodes: invariants under every scheme, determinism, failure at the slot cap,
simulated >= estimated makespan, and the collisions the uncontrolled scheme must produce."""

from __future__ import annotations

from typing import Any

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from bench.compose import simulate
from instances.evaluate import evaluate
from instances.generate import config_for, generate
from instances.greedy import greedy_plan
from instances.model import Instance
from instances.plan import Plan
from sim.config import SimConfig
from sim.episode import METRIC_NAMES
from sim.trace import ArrayTrace
from tests.budgets import NO_CAP
from tests.sim.invariants import check_invariants
from tests.strategies import small_instances

SCHEMES = ("uncontrolled", "local", "comm")


def cfg(**kw: Any) -> SimConfig:
    return SimConfig(**{"mrta": "greedy", "record_events": True, **kw})


@pytest.fixture(scope="module")
def paper12() -> Instance:
    return generate(config_for("paper", agents=12, seed=3, lines=16, batches=2))


@pytest.mark.parametrize("scheme", SCHEMES)
def test_invariants_paper_floor(paper12: Instance, scheme: str) -> None:
    res = simulate(paper12, cfg(scheme=scheme), seed=1)
    check_invariants(paper12, res)
    assert not res.metrics["failed"]
    assert set(METRIC_NAMES) <= set(res.metrics)


@settings(max_examples=12)
@given(
    inst=small_instances(max_agents=4, max_tasks=8),
    scheme=st.sampled_from(SCHEMES),
    seed=st.integers(0, 50),
    downlink=st.sampled_from(["uplink_ok", "all"]),
)
def test_invariants_small(inst: Instance, scheme: str, seed: int, downlink: str) -> None:
    kw: dict[str, Any] = {"sigma": 0.3, "downlink": downlink} if scheme == "comm" else {}
    res = simulate(inst, cfg(scheme=scheme, **kw), seed)
    check_invariants(inst, res)
    assert not res.metrics["failed"]


@pytest.mark.parametrize("scheme", SCHEMES)
def test_same_seed_same_metrics(paper12: Instance, scheme: str) -> None:
    kw = {"sigma": 0.2} if scheme == "comm" else {}
    a = simulate(paper12, cfg(scheme=scheme, record_events=False, **kw), seed=7).metrics
    b = simulate(paper12, cfg(scheme=scheme, record_events=False, **kw), seed=7).metrics
    drop = {"runtime_s", "planner_cpu_s", "assign_cpu_s"}
    assert {k: v for k, v in a.items() if k not in drop} == {
        k: v for k, v in b.items() if k not in drop
    }


def test_slot_cap_is_a_failure(paper12: Instance) -> None:
    res = simulate(paper12, cfg(scheme="comm", slot_cap=30), seed=0)
    m = res.metrics
    assert m["failed"] and m["makespan"] == 30 and m["tasks_done"] < paper12.n_tasks
    check_invariants(paper12, res)


def test_uncontrolled_collides_at_load() -> None:
    inst = generate(config_for("paper", agents=40, seed=0, lines=12, batches=1))
    un = simulate(inst, cfg(scheme="uncontrolled", record_events=False), seed=0).metrics
    comm = simulate(inst, cfg(scheme="comm", record_events=False), seed=0).metrics
    assert un["collisions"] > 20
    assert un["congestion_events"] > 0
    assert comm["collisions"] < un["collisions"]


def _with_orders(inst: Instance, plan: Plan) -> tuple[Plan, int]:
    sched = evaluate(inst, plan)
    orders = sched.station_orders(inst.n_stations, inst.arrays.pickup)
    return Plan(plan.sequences, plan.resupply, orders), sched.makespan


@settings(max_examples=10)
@given(inst=small_instances(max_agents=3, max_tasks=8), scheme=st.sampled_from(SCHEMES))
def test_simulated_at_least_estimated(inst: Instance, scheme: str) -> None:
    """Holds when the sim keeps the plan's station orders and each AGV's sequence follows
    the release order (greedy plans do): every simulated time is then a max-plus function of
    travel times that are >= the shortest ones, hence >= the estimated time."""
    plan, est = _with_orders(inst, greedy_plan(inst))
    res = simulate(inst, cfg(scheme=scheme), seed=0, plan=plan)
    check_invariants(inst, res, fcfs=False)
    assert res.metrics["makespan"] >= est


def test_lone_agv_never_waits_for_traffic() -> None:
    """One AGV: every scheme drives the same shortest paths, with no collision, congestion or
    traffic wait, and never beats the estimate (node distances are a min over access cells,
    so they can only be shorter than the cell-level legs the AGV actually drives)."""
    inst = generate(config_for("small", agents=1, seed=5, lines=3, tasks_per_line=2))
    plan = greedy_plan(inst)
    est = evaluate(inst, plan).makespan
    runs = [simulate(inst, cfg(scheme=s), seed=0, plan=plan).metrics for s in SCHEMES]
    assert len({m["makespan"] for m in runs}) == 1
    for m in runs:
        assert m["makespan"] >= est
        assert m["collisions"] == m["congestion_events"] == m["waits"] == m["yields"] == 0


def test_fixed_plan_is_followed(paper12: Instance) -> None:
    plan = greedy_plan(paper12)
    res = simulate(paper12, cfg(scheme="comm"), seed=0, plan=plan)
    owner = plan.agent_of()
    assert all(res.tasks.agent[m] == owner[m] for m in range(paper12.n_tasks))
    for k, seq in enumerate(plan.sequences):
        picks = sorted(seq, key=lambda m: res.tasks.picked[m])
        assert picks == list(seq), f"AGV {k} changed the plan's order"


def test_comm_uplink_metrics(paper12: Instance) -> None:
    import numpy as np

    ok = np.zeros((4000, paper12.n_agents), dtype=bool)
    ok[::3] = True  # every third slot
    res = simulate(paper12, cfg(scheme="comm", record_events=False), 0, trace=ArrayTrace(ok))
    m = res.metrics
    assert m["uplink_success_rate"] == pytest.approx(1 / 3, abs=0.01)
    assert m["mean_info_age"] is not None and m["mean_info_age"] > 0.5
    ideal = simulate(paper12, cfg(scheme="comm", record_events=False), 0).metrics
    assert ideal["uplink_success_rate"] == 1.0 and ideal["mean_info_age"] == 0.0
    assert ideal["mean_map_age"] == 0.0
    assert len(res.per_agent["uplink_success_rate"]) == paper12.n_agents


def test_trace_must_fit_fleet(paper12: Instance) -> None:
    import numpy as np

    from instances.errors import InputError

    with pytest.raises(InputError):
        simulate(paper12, cfg(scheme="comm"), 0, trace=ArrayTrace(np.ones((5, 3), dtype=bool)))


@settings(max_examples=6)
@given(inst=small_instances(max_agents=3, max_tasks=6), scheme=st.sampled_from(SCHEMES))
def test_simulated_at_least_exact_optimum(inst: Instance, scheme: str) -> None:
    """The exact optimum (clairvoyant, no traffic) bounds every simulated makespan: online
    MRTA, and the solver's plan itself replayed on the floor. When CP-SAT is not proven
    optimal within its limit, its lower bound is the bound checked."""
    from models.cpsat import solve_cpsat
    from models.params import ExactParams

    res = solve_cpsat(inst, ExactParams(time_limit=NO_CAP))
    if res.status == "infeasible":  # no plan meets the deadlines (e.g. K = 1): no bound to
        return  # check, since the simulator runs late plans too
    lower = res.makespan if res.status == "optimal" else res.bound
    assert lower is not None, res.summary()
    online = simulate(inst, cfg(scheme=scheme), seed=0)
    check_invariants(inst, online)
    assert online.metrics["makespan"] >= lower
    if res.plan is not None:
        replay = simulate(inst, cfg(scheme=scheme), seed=0, plan=res.plan)
        check_invariants(inst, replay, fcfs=res.plan.station_orders is None)
        assert replay.metrics["makespan"] >= lower


def test_same_seed_same_metrics_with_sa(paper12: Instance) -> None:
    c = cfg(scheme="comm", mrta="sa", params={"iterations": 150}, record_events=False)
    a, b = (simulate(paper12, c, seed=4).metrics for _ in range(2))
    drop = {"runtime_s", "planner_cpu_s", "assign_cpu_s"}
    assert {k: v for k, v in a.items() if k not in drop} == {
        k: v for k, v in b.items() if k not in drop
    }


def test_downlink_all_keeps_maps_fresher(paper12: Instance) -> None:
    base = {"scheme": "comm", "sigma": 0.5, "record_events": False}
    ok = simulate(paper12, cfg(**base), seed=2).metrics
    every = simulate(paper12, cfg(**base, downlink="all"), seed=2).metrics
    assert ok["uplink_success_rate"] == pytest.approx(every["uplink_success_rate"], abs=0.03)
    assert every["mean_map_age"] == 0.0 < ok["mean_map_age"]
    # the map is fresh under downlink=all, the routes it carries are not (issue 25)
    assert every["mean_info_age"] > 0.5 and ok["mean_info_age"] >= ok["mean_map_age"]


@settings(max_examples=8, deadline=None)
@given(
    inst=small_instances(max_agents=4, max_tasks=8),
    p=st.sampled_from([0.2, 0.5]),
    gap=st.integers(1, 4),
    downlink=st.sampled_from(["uplink_ok", "all"]),
    seed=st.integers(0, 20),
)
def test_info_age_is_the_age_of_the_routes(
    inst: Instance, p: float, gap: int, downlink: str, seed: int
) -> None:
    """``mean_info_age`` is the age of the routes an AGV planned with, ``mean_map_age`` that of
    the map carrying them. Every AGV gets through in slot 0 (so every map carries every
    route) and then at random: a route in a map is never younger than the map, so the mean
    route age is at least the mean map age; with every uplink through in every ``gap``-th
    slot only, no information is older than gap - 1 slots."""
    import numpy as np

    rng = np.random.default_rng(seed)
    ok = rng.random((501, inst.n_agents)) < p
    ok[0] = True
    run = cfg(scheme="comm", downlink=downlink, slot_cap=500, record_events=False)
    m = simulate(inst, run, seed, trace=ArrayTrace(ok)).metrics
    if m["mean_info_age"] is not None:
        assert m["mean_info_age"] >= m["mean_map_age"] - 1e-6
    periodic = np.zeros((501, inst.n_agents), dtype=bool)
    periodic[::gap] = True
    m = simulate(inst, run, seed, trace=ArrayTrace(periodic)).metrics
    for name in ("mean_info_age", "mean_map_age"):
        assert m[name] is None or 0 <= m[name] <= gap - 1
    if downlink == "all":
        assert m["mean_map_age"] in (None, 0.0)


def test_downlink_all_info_age_follows_the_uplink_gap(paper12: Instance) -> None:
    """Under downlink=all the map is this slot's, the routes in it as old as the uplink
    pattern makes them: every AGV through once every 6 slots gives route ages 0..5."""
    import numpy as np

    ok = np.zeros((4000, paper12.n_agents), dtype=bool)
    ok[::6] = True
    run = cfg(scheme="comm", downlink="all", record_events=False)
    m = simulate(paper12, run, 0, trace=ArrayTrace(ok)).metrics
    assert m["mean_map_age"] == 0.0 and 1.0 < m["mean_info_age"] <= 5.0
