"""CP-SAT model: proven optima on the small preset, bounds, limits, warm start, infeasibility."""

from __future__ import annotations

import time
from dataclasses import replace

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from instances.errors import InputError
from instances.evaluate import evaluate
from instances.generate import config_for, generate
from instances.greedy import solve_greedy
from instances.model import Agent, Instance
from models.cpsat import solve_cpsat
from models.params import ExactParams
from tests.budgets import NO_CAP
from tests.models.conftest import (
    check_below_heuristics,
    check_result,
    shipped_small,
    small,
    squeeze_last_stage,
)
from tests.strategies import small_instances

P = ExactParams(time_limit=NO_CAP)


@pytest.mark.parametrize("agents", [2, 3, 4])
@pytest.mark.parametrize("lines", [2, 4, 6])
def test_small_preset_proven_optimal(agents: int, lines: int) -> None:
    inst = small(agents, lines, seed=0)
    res = solve_cpsat(inst, P)
    assert res.status == "optimal", res.summary()
    check_result(inst, res)
    assert res.makespan <= solve_greedy(inst).makespan


@settings(max_examples=12)
@given(data=st.data())
def test_optimum_below_greedy_and_random_plans(data: st.DataObject) -> None:
    inst = data.draw(small_instances(max_agents=3, max_tasks=6))
    res = solve_cpsat(inst, P)
    greedy = solve_greedy(inst)
    if res.status == "infeasible":
        assert not greedy.is_feasible()
        return
    assert res.status == "optimal", res.summary()
    check_result(inst, res)
    check_below_heuristics(inst, res, data)


def test_infeasible_deadlines_are_reported() -> None:
    inst = small(2, 2, seed=0)
    tight = replace(inst, tasks=tuple(replace(t, deadline=1, tau=0) for t in inst.tasks))
    res = solve_cpsat(tight, P)
    assert res.status == "infeasible"
    assert res.plan is None and res.makespan is None
    assert "deadline" in res.message


def test_infeasible_found_by_search() -> None:
    # windows alone allow each task, but the station cannot serve all of them in time
    inst = small(2, 4, seed=1)
    opt = solve_cpsat(inst, P).makespan
    assert opt is not None
    res = solve_cpsat(squeeze_last_stage(inst, opt - 1), P)
    assert res.status == "infeasible", res.summary()
    assert res.stats.solver_status == "INFEASIBLE"
    assert res.message.startswith("infeasible")


def _identical_fleet(inst: Instance) -> Instance:
    a0 = inst.agents[0]
    agents = tuple(
        Agent(id=k, start=a0.start, stock=a0.stock, capacity=a0.capacity)
        for k in range(inst.n_agents)
    )
    return inst.with_agents(agents)


def test_symmetry_breaking_keeps_the_optimum() -> None:
    from tests.models.test_bruteforce import brute_force

    for seed in (0, 1, 2):
        inst = _identical_fleet(small(2, 2, seed))
        res = solve_cpsat(inst, P)
        assert res.stats.lb_parts["chain"] >= 0
        assert res.makespan == brute_force(inst), res.summary()
        check_result(inst, res)


def test_warm_start_is_used_and_kept() -> None:
    inst = small(3, 6, seed=1)
    best = solve_cpsat(inst, P)
    assert best.plan is not None
    res = solve_cpsat(inst, ExactParams(time_limit=0.05, warm_start=best.plan))
    # with almost no time the warm start is at least the incumbent
    assert res.makespan is not None and res.makespan <= best.makespan
    assert res.stats.horizon == best.makespan
    check_result(inst, res)


def test_bad_warm_start_is_an_input_error() -> None:
    from instances.plan import Plan

    inst = small(2, 2, seed=0)
    with pytest.raises(InputError):
        solve_cpsat(inst, ExactParams(warm_start=Plan.of([[0], [1]])))


def test_mixed_capacities_match_brute_force() -> None:
    from models.milp import solve_milp
    from tests.models.test_bruteforce import brute_force

    for seed in (0, 1, 2):
        inst = small(2, 2, seed)
        big = replace(inst.agents[1], capacity=30, stock=2)
        inst = inst.with_agents((replace(inst.agents[0], stock=3), big))
        want = brute_force(inst)
        for solve in (solve_cpsat, solve_milp):
            res = solve(inst, P)
            assert res.status == "optimal" and res.makespan == want, (solve, res.summary(), want)
            check_result(inst, res)


@pytest.mark.parametrize(
    "bad",
    [
        dict(time_limit=0),
        dict(time_limit=float("nan")),
        dict(threads=0),
        dict(threads=1.5),
        dict(log="yes"),
    ],
)
def test_params_check_themselves(bad: dict[str, object]) -> None:
    with pytest.raises(InputError):
        ExactParams(**bad)  # type: ignore[arg-type]


def test_paper_preset_time_limited() -> None:
    inst = generate(config_for("paper", agents=10, seed=0))
    limit = 2.0
    t0 = time.perf_counter()
    res = solve_cpsat(inst, ExactParams(time_limit=limit))
    took = time.perf_counter() - t0
    assert took <= limit + 3.0, took  # honoured, with room for a loaded machine
    assert res.status in ("feasible", "optimal")
    assert res.bound is not None and res.makespan is not None and res.bound <= res.makespan
    check_result(inst, res)


def test_threads_and_log(capfd: pytest.CaptureFixture[str]) -> None:
    inst = small(2, 2, seed=0)
    res = solve_cpsat(inst, ExactParams(time_limit=NO_CAP, threads=2, log=True, time_share=0))
    assert res.status == "optimal" and res.stats.extra["threads"] == 2
    assert "CP-SAT" in capfd.readouterr().out


def test_no_incumbent_at_the_limit_is_timeout() -> None:
    from models.common import Deadline, build_result, prepare

    inst = small(2, 2, seed=0)
    prep = replace(prepare(inst, None), incumbent=None)
    res = build_result("cpsat", prep, Deadline.start(1.0), None, False, None, None, {})
    assert res.status == "timeout" and res.plan is None and res.makespan is None
    assert res.bound == prep.lb and "time limit" in res.message


def test_polished_incumbent_is_feasible_and_no_worse() -> None:
    from instances.greedy import greedy_plan
    from models.common import Incumbent, polish

    inst = small(2, 6, seed=0)
    plan = greedy_plan(inst)
    inc = Incumbent(plan, evaluate(inst, plan), "greedy")
    out = polish(inst, inc, 5_000)
    again = evaluate(inst, out.plan)
    assert again.feasible and again.makespan == out.schedule.makespan
    assert out.schedule.makespan <= inc.schedule.makespan


@pytest.mark.parametrize("path", shipped_small())
def test_shipped_small_set_proven(path: str) -> None:
    from instances.io import load_instance

    inst = load_instance(path)
    res = solve_cpsat(inst, ExactParams(time_limit=NO_CAP))
    assert res.status == "optimal", res.summary()
    check_result(inst, res)


@pytest.mark.slow
def test_capped_at_4000_tasks() -> None:
    """Its wall time is timed by benchmarks/test_exact.py (4000 tasks), not asserted here."""
    inst = generate(config_for("paper", agents=60, lines=1000, seed=0))
    res = solve_cpsat(inst, ExactParams(time_limit=5))
    assert res.status in ("feasible", "optimal") and res.bound is not None
    assert res.makespan is not None and res.bound <= res.makespan


def test_paper_k60_proven_by_the_relaxation_cover() -> None:
    from pathlib import Path

    from instances.io import load_instance

    sets = Path(__file__).resolve().parents[2] / "instances" / "sets"
    inst = load_instance(sets / "paper" / "paper-s1-k60.json")
    res = solve_cpsat(inst, ExactParams(time_limit=NO_CAP))
    assert res.status == "optimal", res.summary()
    assert res.stats.lb_parts["relax"] == res.makespan
    check_result(inst, res)
