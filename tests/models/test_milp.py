"""MILP model: agrees with CP-SAT on proven optima, limits, warm start, infeasibility."""

from __future__ import annotations

from dataclasses import replace

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from instances.generate import GeneratorConfig, config_for, generate
from models.cpsat import solve_cpsat
from models.milp import solve_milp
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
@pytest.mark.parametrize("lines", [2, 4])
@pytest.mark.parametrize("seed", [0, 1])
def test_agrees_with_cpsat(agents: int, lines: int, seed: int) -> None:
    inst = small(agents, lines, seed)
    a, b = solve_cpsat(inst, P), solve_milp(inst, P)
    assert a.status == b.status == "optimal", (a.summary(), b.summary())
    assert a.makespan == b.makespan
    check_result(inst, b)


@pytest.mark.slow
@pytest.mark.parametrize("agents", [2, 3, 4])
@pytest.mark.parametrize("seed", [0, 1])
def test_agrees_with_cpsat_12_tasks(agents: int, seed: int) -> None:
    inst = small(agents, 6, seed)
    a, b = solve_cpsat(inst, P), solve_milp(inst, P)
    assert a.status == b.status == "optimal", (a.summary(), b.summary())
    assert a.makespan == b.makespan
    check_result(inst, b)


@settings(max_examples=10)
@given(data=st.data())
def test_optimum_below_greedy_and_random_plans(data: st.DataObject) -> None:
    inst = data.draw(small_instances(max_agents=3, max_tasks=6))
    res = solve_milp(inst, P)
    if res.status == "infeasible":
        assert solve_cpsat(inst, P).status == "infeasible"
        return
    assert res.status == "optimal", res.summary()
    check_result(inst, res)
    check_below_heuristics(inst, res, data)


def test_infeasible_reported() -> None:
    inst = small(2, 4, seed=1)
    opt = solve_cpsat(inst, P).makespan
    assert opt is not None
    res = solve_milp(squeeze_last_stage(inst, opt - 1), P)
    assert res.status == "infeasible", res.summary()
    assert res.stats.solver_status == "infeasible"
    tight = replace(inst, tasks=tuple(replace(t, deadline=1, tau=0) for t in inst.tasks))
    assert solve_milp(tight, P).status == "infeasible"


def test_warm_start_passed_to_highs() -> None:
    inst = small(2, 4, seed=1)  # 8 tasks: CP-SAT proves it in well under a second
    best = solve_cpsat(inst, ExactParams(time_limit=NO_CAP))
    assert best.plan is not None
    res = solve_milp(inst, ExactParams(work=2.0, time_limit=NO_CAP, warm_start=best.plan))
    assert res.stats.extra.get("warm_start_passed") is True
    assert res.makespan is not None and res.makespan <= best.makespan
    assert res.stats.horizon == best.makespan
    check_result(inst, res)


def test_paper_preset_small_budget() -> None:
    """A small deterministic budget on the paper preset: the start plan and a valid bound,
    stopped by the budget (the model is too large to build within it)."""
    inst = generate(config_for("paper", agents=10, seed=0))
    res = solve_milp(inst, ExactParams(work=2.0, time_limit=NO_CAP))
    assert res.status in ("feasible", "optimal") and res.stats.stopped_by == "budget"
    assert res.bound is not None and res.makespan is not None and res.bound <= res.makespan
    check_result(inst, res)


def test_a_cut_by_the_wall_clock_is_named() -> None:
    inst = generate(config_for("paper", agents=10, seed=0))
    res = solve_milp(inst, ExactParams(time_limit=0.001))
    assert res.stats.stopped_by == "wall_clock" and res.stats.wall_cuts
    assert res.bound is not None and res.makespan is not None and res.bound <= res.makespan


@pytest.mark.slow
def test_paper_preset_solver_runs() -> None:
    # budget enough for the model to be built and handed to HiGHS
    inst = generate(config_for("paper", agents=10, seed=0))
    res = solve_milp(inst, ExactParams(work=200.0, time_limit=NO_CAP))
    assert res.stats.solver_status is not None
    assert res.bound is not None and res.makespan is not None and res.bound <= res.makespan


def test_log_streams_highs_output(capfd: pytest.CaptureFixture[str]) -> None:
    res = solve_milp(small(2, 2, seed=0), ExactParams(time_limit=NO_CAP, log=True, threads=2))
    assert res.status == "optimal"
    assert "HiGHS" in capfd.readouterr().out


def test_no_tasks_is_trivially_optimal() -> None:
    inst = small(2, 2, seed=0)
    empty = replace(inst, tasks=(), lines=(), batches=())
    for solve in (solve_cpsat, solve_milp):
        res = solve(empty, P)
        assert res.status == "optimal" and res.makespan == 0 and res.bound == 0
        assert res.plan is not None and res.plan.n_tasks == 0


@pytest.mark.slow
@pytest.mark.parametrize("path", shipped_small())
def test_shipped_small_set_agrees(path: str) -> None:
    from instances.io import load_instance

    inst = load_instance(path)
    a = solve_cpsat(inst, ExactParams(time_limit=NO_CAP))
    b = solve_milp(inst, ExactParams(time_limit=NO_CAP))
    assert a.status == b.status == "optimal", (a.summary(), b.summary())
    assert a.makespan == b.makespan
    check_result(inst, b)


def test_presolve_error_is_retried() -> None:
    # HiGHS 1.16's presolve fails its postsolve on this K = 1 instance ("Solve error"); the
    # retry without presolve must give the proven optimum, not a timeout without a plan
    cfg = config_for(
        "small",
        seed=4,
        agents=1,
        lines=4,
        tasks_per_line=1,
        batches=1,
        release_interval=0,
        width=7,
        blocked=0,
        resupply_points=1,
        refill_time=2,
    )
    inst = generate(cfg)
    res = solve_milp(inst, ExactParams(time_limit=NO_CAP))
    ref = solve_cpsat(inst, ExactParams(time_limit=NO_CAP))
    assert res.status == "optimal" and res.makespan == ref.makespan


def test_a_stale_presolved_solution_is_solved_again() -> None:
    """Found by hypothesis: HiGHS's presolve with the MIP start returned the start's values
    (C = 27) under the optimum's objective (26); the brute-force optimum is 26."""
    cfg = GeneratorConfig(
        preset="small", seed=295, agents=2, width=7, height=5, lines=2, tasks_per_line=2,
        batches=1, release_interval=0, stations_per_type=2, resupply_points=1, blocked=1,
        t_p=(5, 10), d_plus=(5, 10), d_minus=(5, 10), tau=(5, 10), capacity=20,
        initial_stock=(5, 10), refill_time=1, deadline_slack=1.5, deadline_ref_agents=2,
    )  # fmt: skip
    inst = generate(cfg)
    tight = tuple(replace(t, tau=0, deadline=t.deadline * 2 // 3) for t in inst.tasks)
    inst = replace(inst, tasks=tight)
    res = solve_milp(inst, ExactParams(time_limit=NO_CAP))
    assert res.status == "optimal" and res.makespan == 26, res.summary()
    check_result(inst, res)


def test_solves_after_another_highs_user_started_the_thread_pool() -> None:
    """In a fresh process the window-energy LP runs first (HiGHS starts its pool with its
    thread count); the MILP asking for another count then came back unsolved ('unknown')."""
    import subprocess
    import sys
    from pathlib import Path

    code = (
        "from tests.models.conftest import small\n"
        "from models.energy import window_excess\n"
        "from models.common import prepare\n"
        "from models.milp import solve_milp\n"
        "from models.params import ExactParams\n"
        "inst = small(2, 2, 0)\n"
        "one = inst.with_agents(inst.agents[:1])\n"
        "window_excess(one, prepare(one, None).est_t, step=1)\n"
        "for threads in (1, 2):\n"
        "    r = solve_milp(inst, ExactParams(time_limit=3600.0, threads=threads))\n"
        "    print(r.status, r.stats.solver_status)\n"
    )
    root = Path(__file__).resolve().parents[2]
    out = subprocess.run(
        [sys.executable, "-c", code], cwd=root, capture_output=True, text=True, check=True
    ).stdout.split()
    assert out == ["optimal", "optimal", "optimal", "optimal"], out
