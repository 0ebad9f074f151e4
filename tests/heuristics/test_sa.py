"""SA/LNS (Algorithm 1): bounds, determinism, validity, online re-planning, parameters."""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from heuristics.acceptance import Metropolis
from heuristics.plots import plot_convergence
from heuristics.sa import (
    MEDIUM_TASKS,
    SMALL_TASKS,
    TINY_EFFORT,
    SAParams,
    default_effort,
    initial_state,
    objective,
    polish_phase,
    solve_sa,
    tiny_solve,
)
from instances.errors import InputError
from instances.evaluate import EvalState, estimated_makespan, evaluate
from instances.generate import config_for, generate
from instances.greedy import greedy_plan
from instances.model import Instance
from instances.plan import Plan, Schedule
from tests.budgets import NO_CAP

SMALL_SET = Path(__file__).resolve().parents[2] / "instances" / "sets" / "small"


def _small(agents: int, lines: int, seed: int) -> Instance:
    return generate(config_for("small", agents=agents, lines=lines, seed=seed))


def _validate(
    inst: Instance, sched: Schedule, state: EvalState | None = None, tasks: set[int] | None = None
) -> list[str]:
    from instances.validate import validate_schedule

    return validate_schedule(inst, sched, tasks=tasks, state=state)


def _brute_force(inst: Instance) -> int:
    """Best estimated makespan over every plan (FCFS stations, resupply when needed)."""
    n, k = inst.n_tasks, inst.n_agents
    best = 1 << 60
    for perm in itertools.permutations(range(n)):
        for cuts in itertools.combinations_with_replacement(range(n + 1), k - 1):
            bounds = (0, *cuts, n)
            seqs = [list(perm[bounds[i] : bounds[i + 1]]) for i in range(k)]
            ms, ok = estimated_makespan(inst, Plan.of(seqs))
            if ok and ms < best:
                best = ms
    return best


FAST = SAParams(time_limit=None)
FCFS = SAParams(time_limit=None, station_orders=False, early_resupply=False)


@pytest.mark.parametrize(("agents", "lines", "seed"), [(2, 2, 0), (2, 3, 1), (3, 2, 2), (2, 3, 4)])
def test_tiny_instances_reach_the_brute_force_optimum(agents: int, lines: int, seed: int) -> None:
    inst = _small(agents, lines, seed)
    opt = _brute_force(inst)  # over the FCFS space, so SA searches that one here
    res = solve_sa(inst, FCFS, np.random.default_rng(seed))
    assert res.makespan is not None and res.makespan >= opt  # nothing beats the optimum
    assert res.makespan == opt


@settings(max_examples=12, deadline=None)
@given(seed=st.integers(0, 10_000), agents=st.integers(1, 4), lines=st.integers(1, 6))
def test_never_above_greedy_and_always_valid(seed: int, agents: int, lines: int) -> None:
    inst = _small(agents, lines, seed)
    res = solve_sa(inst, SAParams(iterations=150), np.random.default_rng(seed))
    greedy = evaluate(inst, greedy_plan(inst))
    assert res.schedule is not None and res.plan is not None and res.makespan is not None
    if greedy.feasible:
        assert res.makespan <= greedy.makespan
    assert objective(res.schedule, inst, 10.0) <= objective(greedy, inst, 10.0)
    assert res.status == ("feasible" if res.schedule.feasible else "infeasible")
    if greedy.feasible:  # feasible plans rank first, so SA never trades feasibility away
        assert res.schedule.feasible
    assert evaluate(inst, res.plan).makespan == res.makespan
    assert res.stats.search.search_agrees
    # K = 1 can miss deadlines made for the generator's 2-AGV reference fleet: then the
    # validator must name the violations the evaluator found, and only then
    assert (_validate(inst, res.schedule) == []) == res.schedule.feasible


def test_never_below_cpsat_optimum() -> None:
    """SA/LNS never reports a makespan below the proven optimum. Capped at 2000 iterations
    (the tiny solve's full effort here is 15,456, about 3 s of CPU each): both runs reach the
    optimum within the cap, so the check is still made where it can fail, at the optimum."""
    from instances.io import load_instance
    from models.cpsat import solve_cpsat
    from models.params import ExactParams

    for name in ("small-s0-k2-m8", "small-s1-k3-m8"):
        inst = load_instance(SMALL_SET / f"{name}.json")
        opt = solve_cpsat(inst, ExactParams(time_limit=NO_CAP))
        lower = opt.makespan if opt.status == "optimal" else opt.bound  # bound if not proven
        res = solve_sa(inst, FAST.with_(iterations=2000), np.random.default_rng(0))
        assert lower is not None and res.makespan is not None and res.makespan >= lower


def test_same_seed_same_plan_other_seed_runs() -> None:
    inst = generate(config_for("paper", agents=6, lines=16, batches=2, seed=3))
    params = SAParams(iterations=120)
    a = solve_sa(inst, params, np.random.default_rng(42))
    b = solve_sa(inst, params, np.random.default_rng(42))
    assert a.plan == b.plan and a.makespan == b.makespan
    assert a.stats.search.history_current == b.stats.search.history_current
    c = solve_sa(inst, params, np.random.default_rng(43))
    assert c.makespan is not None


def test_stats_and_history() -> None:
    inst = generate(config_for("paper", agents=5, lines=12, batches=2, seed=1))
    res = solve_sa(inst, SAParams(iterations=200), np.random.default_rng(0))
    s = res.stats.search
    assert s is not None
    assert res.stats.iterations == 200 == len(s.history_current) == len(s.history_best)
    assert 0 <= s.accepted <= 200
    best = s.history_best
    assert all(x >= y for x, y in itertools.pairwise(best))
    assert best[-1] == res.makespan <= s.greedy_makespan
    assert all(c >= b for c, b in zip(s.history_current, best, strict=True))
    assert s.t0 is not None and s.t_end is not None and s.t0 > s.t_end > 0
    assert res.to_json()["iterations"] == 200


def test_full_cooling_schedule_length() -> None:
    """Without an iteration cap the temperature stops it: ceil(ln(t0/t_end)/-ln(alpha))."""
    inst = _small(2, 3, 0)
    one = SAParams(t0=10.0, t_end=1.0, alpha=0.9, steps=1, restarts=1, exact_polish=False)
    res = solve_sa(inst, one, np.random.default_rng(0))
    assert res.stats.iterations == 22  # 0.9^22 = 0.098 <= 0.1 < 0.9^21
    three = solve_sa(inst, one.with_(steps=3), np.random.default_rng(0))
    assert three.stats.iterations == 66 and three.stats.search.steps == 3


def test_default_effort_and_plan_space_scale_with_the_instance() -> None:
    """At most SMALL_TASKS tasks offline: the exact space, 6 moves per level, 8 schedules
    (2 up to 12 tasks), the critical-path destroy, no polish; up to MEDIUM_TASKS
    offline: 4 x 4 in the FCFS space, then the exact polish (2 x 2); larger or online: the
    paper's single schedule in the FCFS space, no polish."""
    assert default_effort(SMALL_TASKS, offline=True, exact=True) == TINY_EFFORT == (6, 8)
    assert default_effort(13, offline=True, exact=True) == (6, 8)
    assert default_effort(12, offline=True, exact=True) == (6, 2)
    assert default_effort(4, offline=True, exact=True) == (6, 2)
    assert default_effort(SMALL_TASKS) == (2, 2) and default_effort(SMALL_TASKS + 1) == (1, 1)
    assert tiny_solve(SMALL_TASKS, True, True) and not tiny_solve(SMALL_TASKS + 1, True, True)
    assert not tiny_solve(SMALL_TASKS, False, True) and not tiny_solve(SMALL_TASKS, True, False)
    assert default_effort(MEDIUM_TASKS, offline=True) == (4, 4)
    assert default_effort(MEDIUM_TASKS + 1, offline=True) == (1, 1)
    assert polish_phase(MEDIUM_TASKS, True) and not polish_phase(MEDIUM_TASKS + 1, True)
    assert not polish_phase(SMALL_TASKS, False)
    cool = SAParams(t0=10.0, t_end=1.0, alpha=0.9)
    small = _small(2, 3, 0)  # 6 tasks
    res = solve_sa(small, cool, np.random.default_rng(0))
    assert res.stats.search.schedules == 2 and res.stats.search.polish_iterations == 0
    assert res.stats.iterations == 6 * 2 * 22 and res.stats.search.engine == "reference"
    assert res.stats.search.station_orders and res.stats.search.early_resupply
    heur = cool.with_(station_orders=False, early_resupply=False)
    fcfs = solve_sa(small, heur, np.random.default_rng(0))
    assert fcfs.stats.search.schedules == 2 and fcfs.stats.search.polish_iterations == 2 * 2 * 22
    assert fcfs.stats.search.engine == "array"  # not a tiny solve: the agv critical destroy
    big = _small(2, 9, 0)  # 18 tasks
    res = solve_sa(big, cool, np.random.default_rng(0))
    assert res.stats.search.steps == 4 and res.stats.search.schedules == 4
    assert res.stats.iterations == 4 * 4 * 22 + 2 * 2 * 22
    assert not res.stats.search.station_orders and not res.stats.search.early_resupply
    improved = res.stats.search.polish_improved
    assert res.plan is not None and (res.plan.station_orders is None) != improved
    sub = {m for m in range(small.n_tasks) if small.arrays.upstream[m] < 0}
    res = solve_sa(small, cool, np.random.default_rng(0), tasks=sub)  # a re-plan: FCFS
    assert not res.stats.search.station_orders and res.stats.iterations == 2 * 2 * 22
    assert res.stats.search.polish_iterations == 0


@pytest.mark.parametrize("seed", [0, 1])
def test_exact_polish_never_worsens_and_stays_valid(seed: int) -> None:
    """The polish starts from the search's best plan and keeps it unless it finds a better
    one: W with it is at most W without it (same seed, so the same search before it)."""
    inst = _small(3, 10, seed)  # 20 tasks: FCFS search, then the exact space
    base = SAParams(time_limit=None, alpha=0.95)
    off = solve_sa(inst, base.with_(exact_polish=False), np.random.default_rng(seed))
    on = solve_sa(inst, base, np.random.default_rng(seed))
    assert on.stats.search.polish_iterations > 0 and off.stats.search.polish_iterations == 0
    assert on.schedule is not None and off.schedule is not None
    w_on, w_off = objective(on.schedule, inst, 10.0), objective(off.schedule, inst, 10.0)
    assert w_on <= w_off
    assert (w_on < w_off) == on.stats.search.polish_improved
    assert on.stats.search.search_agrees and _validate(inst, on.schedule) == []
    if not on.stats.search.polish_improved:
        assert on.plan == off.plan


def test_exact_polish_respects_the_iteration_cap() -> None:
    """The cap counts both phases: the polish gets what the search left."""
    inst = _small(3, 10, 0)  # 20 tasks: 4 x 4 schedules of 22 levels = 352 iterations
    cool = SAParams(t0=10.0, t_end=1.0, alpha=0.9)
    res = solve_sa(inst, cool.with_(iterations=400), np.random.default_rng(0))
    assert res.stats.iterations == 400 == len(res.stats.search.history_current)
    assert res.stats.search.polish_iterations == 48
    res = solve_sa(inst, cool.with_(iterations=300), np.random.default_rng(0))
    assert res.stats.iterations == 300 and res.stats.search.polish_iterations == 0


def test_zero_iterations_returns_greedy() -> None:
    inst = _small(2, 4, 5)
    res = solve_sa(inst, SAParams(iterations=0), np.random.default_rng(0))
    assert res.plan == greedy_plan(inst)


def test_a_cut_by_the_wall_clock_is_named() -> None:
    """A cap far below the search's time cuts it, and the result says so (no timed assert:
    the paper preset's ~3.6 million iterations never fit in 0.01 s)."""
    inst = generate(config_for("paper", agents=30, seed=0))
    res = solve_sa(inst, SAParams(time_limit=0.01, t0=50.0, t_end=1e-9), np.random.default_rng(0))
    assert res.status == "feasible" and res.stats.stopped_by == "wall_clock"


def test_the_budget_stops_an_uncapped_search() -> None:
    inst = _small(2, 4, 5)
    res = solve_sa(inst, SAParams(iterations=200, time_limit=None), np.random.default_rng(0))
    assert res.stats.stopped_by == "budget" and res.stats.iterations == 200


def test_pluggable_acceptance_stops_by_the_parameters() -> None:
    class Never:
        def accept(self, delta: float, temperature: float, rng: np.random.Generator) -> bool:
            return False

    inst = _small(3, 4, 2)
    res = solve_sa(
        inst, SAParams(t0=5.0, iterations=7), np.random.default_rng(0), acceptance=Never()
    )
    assert res.stats.iterations == 7 and res.stats.search.accepted == 0
    assert res.plan == greedy_plan(inst)


def test_metropolis_and_temperature_stop() -> None:
    rng = np.random.default_rng(0)
    acc = Metropolis()
    assert acc.accept(-1.0, 1e-9, rng)
    assert not acc.accept(float("inf"), 100.0, rng)
    hits = sum(acc.accept(1.0, 1.0 / np.log(2.0), rng) for _ in range(4000))
    assert 1800 < hits < 2200  # exp(-ln 2) = 0.5


@pytest.mark.parametrize(
    ("kw", "field"),
    [
        ({"alpha": 1.0}, "alpha"),
        ({"alpha": 0.0}, "alpha"),
        ({"t0": -1.0}, "t0"),
        ({"t0": 1.0, "t_end": 2.0}, "t_end"),
        ({"t_end": 0.0}, "t_end"),
        ({"iterations": -1}, "iterations"),
        ({"time_limit": 0.0}, "time_limit"),
        ({"destroy_size": 0}, "destroy_size"),
        ({"removal_bias": -0.5}, "removal_bias"),
        ({"critical_share": 1.5}, "critical_share"),
        ({"penalty": -1.0}, "penalty"),
        ({"steps": 0}, "steps"),
        ({"optimistic_share": -0.1}, "optimistic_share"),
        ({"restarts": 0}, "restarts"),
        ({"small_share": 1.5}, "small_share"),
        ({"small_moves": ("swap", "teleport")}, "small_moves"),
    ],
)
def test_bad_params_raise_input_error(kw: dict[str, float], field: str) -> None:
    with pytest.raises(InputError) as err:
        SAParams(**kw)  # type: ignore[arg-type]
    assert err.value.field == field


def test_cli_keyword_names_exist() -> None:
    p = SAParams(alpha=0.99, t0=None, t_end=None, iterations=None, time_limit=1.0)
    assert p.alpha == 0.99


def test_tardiness_is_penalised_not_hidden() -> None:
    """With impossible deadlines the result is reported infeasible, never silently feasible."""
    inst = generate(
        config_for(
            "paper", agents=2, lines=8, batches=1, seed=4, deadline_slack=1.0, deadline_ref_agents=8
        )
    )
    res = solve_sa(inst, SAParams(iterations=100), np.random.default_rng(0))
    assert res.schedule is not None
    assert res.status == ("feasible" if res.schedule.feasible else "infeasible")
    greedy = evaluate(inst, greedy_plan(inst))
    if not greedy.feasible:
        excess = [max(0, t.tardiness - inst.tasks[t.task].tau) for t in res.schedule.times]
        g_excess = [max(0, t.tardiness - inst.tasks[t.task].tau) for t in greedy.times]
        assert res.makespan is not None
        assert res.makespan + 10 * sum(excess) <= greedy.makespan + 10 * sum(g_excess)


# --------------------------------------------------------------------------- online
def mid_episode(
    inst: Instance, sched: Schedule, now: int
) -> tuple[EvalState, set[int], dict[int, int]]:
    """State at ``now`` of executing ``sched``: tasks picked up by then stay with their AGV."""
    a = inst.arrays
    locked = {t.task: t.agent for t in sched.times if t.depart_pickup <= now}
    agent_time, agent_cell, agent_stock = [], [], []
    for k, ag in enumerate(inst.agents):
        mine = [t for t in sched.times if t.agent == k and t.task in locked]
        if mine:
            last = max(mine, key=lambda t: t.delivered)
            agent_time.append(max(now, last.delivered))
            agent_cell.append(inst.access_cells[a.delivery[last.task]][0])
            agent_stock.append(last.stock_after)
        else:
            agent_time.append(now)
            agent_cell.append(ag.start)
            agent_stock.append(ag.stock)
    todo = set(range(inst.n_tasks)) - set(locked)
    inputs = {
        m: sched.times[a.upstream[m]].delivered
        for m in todo
        if a.upstream[m] >= 0 and a.upstream[m] in locked
    }
    free = [0] * inst.n_stations
    for m in locked:
        free[a.pickup[m]] = max(free[a.pickup[m]], sched.times[m].ready)
    state = EvalState(tuple(agent_time), tuple(agent_cell), tuple(agent_stock), inputs, tuple(free))
    return state, todo, locked


def test_online_replan_keeps_picked_up_tasks_and_agent_timing() -> None:
    inst = generate(config_for("paper", agents=6, lines=20, batches=1, seed=2))
    sched = evaluate(inst, greedy_plan(inst))
    state, todo, locked = mid_episode(inst, sched, now=sched.makespan // 3)
    assert locked and todo
    res = solve_sa(
        inst, SAParams(iterations=200), np.random.default_rng(0), state=state, tasks=todo
    )
    assert res.plan is not None and res.schedule is not None
    planned = {t for s in res.plan.sequences for t in s}
    assert planned == todo and not planned & set(locked)
    for t in res.schedule.times:  # no AGV starts a new task before it is free
        first = res.plan.sequences[t.agent][0]
        if t.task == first:
            assert t.arrive_pickup >= state.agent_time[t.agent]
    assert res.makespan is not None
    assert res.makespan <= evaluate(inst, greedy_plan(inst, sorted(todo), state), state).makespan
    assert evaluate(inst, res.plan, state).makespan == res.makespan
    assert _validate(inst, res.schedule, state=state, tasks=todo) == []


def test_subset_without_state_uses_the_initial_state() -> None:
    inst = _small(2, 4, 3)
    first_stage = {m for m in range(inst.n_tasks) if inst.arrays.upstream[m] < 0}
    res = solve_sa(inst, SAParams(iterations=50), np.random.default_rng(0), tasks=first_stage)
    assert res.plan is not None
    assert {t for s in res.plan.sequences for t in s} == first_stage
    assert evaluate(inst, res.plan, initial_state(inst)).makespan == res.makespan


def test_plot_convergence_writes_png(tmp_path: Path) -> None:
    inst = _small(2, 3, 1)
    res = solve_sa(inst, SAParams(iterations=60), np.random.default_rng(0))
    out = plot_convergence(res, tmp_path / "conv.png")
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize(
    "kw",
    [
        {"station_orders": True},
        {"early_resupply": True},
        {"station_orders": True, "early_resupply": True, "confirm_top": 3},
        {"confirm_top": 4},
    ],
)
def test_extended_plan_spaces_are_valid_and_no_worse_than_greedy(kw: dict[str, object]) -> None:
    inst = _small(3, 5, 11)
    kw = {"station_orders": False, "early_resupply": False, **kw}
    res = solve_sa(inst, SAParams(iterations=150, **kw), np.random.default_rng(1))  # type: ignore[arg-type]
    assert res.plan is not None and res.schedule is not None and res.makespan is not None
    assert res.makespan <= evaluate(inst, greedy_plan(inst)).makespan
    assert (res.plan.station_orders is not None) == bool(kw.get("station_orders"))
    assert (res.plan.resupply is not None) == bool(kw.get("early_resupply"))
    assert res.stats.search.search_agrees
    assert evaluate(inst, res.plan).makespan == res.makespan
    assert _validate(inst, res.schedule) == []
    again = solve_sa(inst, SAParams(iterations=150, **kw), np.random.default_rng(1))  # type: ignore[arg-type]
    assert again.plan == res.plan


def test_extended_space_online() -> None:
    inst = generate(config_for("paper", agents=4, lines=10, batches=1, seed=8))
    sched = evaluate(inst, greedy_plan(inst))
    state, todo, _ = mid_episode(inst, sched, now=sched.makespan // 2)
    params = SAParams(iterations=100, station_orders=True, early_resupply=True, confirm_top=2)
    res = solve_sa(inst, params, np.random.default_rng(0), state=state, tasks=todo)
    assert res.plan is not None and res.schedule is not None
    assert {t for s in res.plan.sequences for t in s} == todo
    assert res.stats.search.search_agrees
    assert _validate(inst, res.schedule, state=state, tasks=todo) == []


def test_restarts_run_whole_cooling_schedules_from_the_best() -> None:
    inst = _small(2, 3, 0)
    cool = SAParams(t0=10.0, t_end=1.0, alpha=0.9, steps=1, exact_polish=False)
    one = solve_sa(inst, cool.with_(restarts=1), np.random.default_rng(0))
    three = solve_sa(inst, cool.with_(restarts=3), np.random.default_rng(0))
    assert three.stats.search.schedules == 3 and three.stats.iterations == 66
    assert three.stats.search.history_current[:22] == one.stats.search.history_current
    assert three.makespan is not None and one.makespan is not None
    assert three.makespan <= one.makespan


@pytest.mark.parametrize("moves", [("swap",), ("relocate", "line"), ("station", "relocate_best")])
@pytest.mark.parametrize("space", [False, True])
def test_small_moves_are_valid_deterministic_and_no_worse(
    moves: tuple[str, ...], space: bool
) -> None:
    inst = _small(2, 5, 3)
    params = SAParams(
        iterations=120,
        small_share=0.7,
        small_moves=moves,
        station_orders=space,
        early_resupply=space,
    )
    res = solve_sa(inst, params, np.random.default_rng(4))
    again = solve_sa(inst, params, np.random.default_rng(4))
    assert res.plan == again.plan and res.plan is not None and res.schedule is not None
    assert res.makespan is not None
    assert res.makespan <= evaluate(inst, greedy_plan(inst)).makespan
    assert sorted(t for s in res.plan.sequences for t in s) == list(range(inst.n_tasks))
    assert res.stats.search.search_agrees and _validate(inst, res.schedule) == []


@pytest.mark.parametrize("share", [0.0, 1.0])
def test_optimistic_repairs_are_valid_and_deterministic(share: float) -> None:
    inst = _small(2, 6, 3)  # 12 tasks: exact space by default
    params = SAParams(iterations=200, optimistic_share=share)
    res = solve_sa(inst, params, np.random.default_rng(2))
    again = solve_sa(inst, params, np.random.default_rng(2))
    assert res.plan == again.plan and res.plan is not None and res.schedule is not None
    assert res.stats.search.station_orders and res.makespan is not None
    assert res.makespan <= evaluate(inst, greedy_plan(inst)).makespan
    assert res.stats.search.search_agrees and _validate(inst, res.schedule) == []


def test_optimistic_share_leaves_the_fcfs_space_alone() -> None:
    """Only repairs with explicit station orders draw for it: FCFS runs are unchanged."""
    inst = _small(3, 5, 6)
    runs = [
        solve_sa(inst, FCFS.with_(iterations=150, optimistic_share=s), np.random.default_rng(0))
        for s in (0.0, 1.0)
    ]
    assert runs[0].plan == runs[1].plan
    assert runs[0].stats.search.history_current == runs[1].stats.search.history_current
