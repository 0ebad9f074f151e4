"""Simulated annealing with large-neighbourhood search for task assignment (paper Algorithm 1).

Start from the greedy plan B. Each iteration destroys a neighbourhood of B (removes a few
tasks, more likely the higher their mu), repairs it (re-inserts them sorted by mu, each at its
best deadlock-safe position, see :mod:`heuristics.lns`) into B_new and evaluates it with the
one evaluator. B_new replaces B if ``W(B_new) < W(B)``, else with probability
``exp(-(W(B_new) - W(B)) / T)``; the best B seen is kept; ``T <- alpha * T`` from T0 down to
T_end. The objective is

    W(B) = makespan(B) + penalty * sum_m max(0, TA_m - tau_m) + 100 * penalty * n_stock

(``TA_m`` tardiness, ``n_stock`` the number of stock violations), and ``W = inf`` for a
deadlocked plan, which is therefore never accepted. The best plan is the best *feasible* one
if any was found (feasible plans rank before infeasible ones, then by W).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from heuristics.acceptance import (
    Acceptance,
    AnyStop,
    IterationStop,
    Metropolis,
    Progress,
    StopRule,
    TemperatureStop,
    TimeStop,
)
from heuristics.incremental import FastEvaluator
from heuristics.lns import DESTROY, REORDER, REPAIR, SMALL, LNSState, Operator, polish
from instances.errors import InputError
from instances.evaluate import EvalState, EvalTimes, evaluate
from instances.greedy import greedy_plan
from instances.model import Instance
from instances.plan import Plan, Schedule
from instances.result import Result

END_RATIO = 100.0


@dataclass(frozen=True)
class SAParams:
    """Parameters of :func:`solve_sa`; checked on construction (bad values raise InputError).

    - ``alpha``: cooling factor, ``T <- alpha * T`` each iteration (paper: 0.995).
    - ``t0``: initial temperature. ``None`` fits it to the instance: a random walk of
      ``probes`` moves (each one taken) starts at the greedy plan, and ``T0 = median(the
      walk's worsening steps) / ln 2``, so a typical worsening move is accepted with
      probability 0.5 at the start (``T0 = 1 / ln 2``, a worsening of one slot, when no step
      worsens).
    - ``t_end``: termination temperature; ``None`` means ``T0 / 100``, so one full cooling
      schedule has ``ceil(ln 100 / -ln alpha)`` = 919 temperature levels at alpha = 0.995.
    - ``steps``: moves per temperature level (``T <- alpha * T`` after every ``steps``
      moves); ``None``: :func:`default_effort` (1 from 17 tasks on, the paper's rule; 2 for
      at most 16 tasks).
    - ``iterations``: iteration cap (``None``: only the temperature and time stop the search).
    - ``time_limit``: wall-clock seconds, honoured (checked every iteration; ``None``: no
      limit, the cooling schedule still ends).
    - ``destroy_size``: at most this many tasks are removed per iteration (uniform on 1..this).
    - ``removal_bias``: a task is removed with probability proportional to ``mu ** bias``.
    - ``critical_share``: probability that an iteration destroys tasks of the AGV that
      finishes last (otherwise tasks anywhere in the plan); 0 is the paper's pure rule.
    - ``penalty``: weight of tardiness beyond tau in W (per slot).
    - ``probes``: moves tried to fit T0 (not counted as iterations).
    - ``station_orders``: also search the processing order of each station; the plan then
      carries explicit ``station_orders`` (the exact models' space). ``None``: see
      :func:`exact_space` (on for an offline solve of at most 16 tasks; off online and on
      larger instances, where the heuristics and the simulator use first-come-first-served,
      DESIGN section 3).
    - ``order_share``: with ``station_orders``, the probability that a move reorders a
      station instead of destroying and repairing sequences.
    - ``optimistic_share``: with ``station_orders``, the probability that a repair ranks
      positions with an inserted task's ready time estimated as ``input + t_p`` (as if its
      station served it as soon as its input is there; its place in the station's order is
      then chosen just in time) instead of first-come-first-served. The FCFS estimate keeps
      a task's place in the station queue, so it never moves a product the station could
      make first to an early pickup; mixing both finds such plans (docs/results/sa.md).
    - ``early_resupply``: also search resupply visits made before they are needed; the plan
      then carries explicit ``resupply``. With ``station_orders`` this is the exact models'
      plan space. ``None``: as ``station_orders`` (DESIGN section 4: heuristics resupply only
      when needed).
    - ``resupply_share``: with ``early_resupply``, the probability that a move toggles a
      forced resupply before a random task.
    - ``restarts``: number of cooling schedules; each one after the first restarts at T0 from
      the best plan so far (1 = the paper's single schedule; ``None``: :func:`default_effort`,
      1 from 17 tasks on, 2 for at most 16 tasks).
    - ``small_share``: probability that a move is one of the whole-plan ``small_moves``
      (:data:`heuristics.lns.SMALL`: swap two tasks, relocate one task or a line's two
      steps at random, reorder a station at random, relocate one task to its best place by
      the evaluator) instead of a destroy/repair. 0 by default: on the small set they did
      not beat the LNS moves at equal time (docs/results/sa.md).
    - ``polish``: after the annealing, a best-improvement descent that moves one task at a
      time to any position (and any place in its station's order), each candidate timed by
      the evaluator, until a local optimum or the time limit; O(N^2) plans per round, for
      small instances.
    - ``confirm_top``: the repair ranks positions by the relaxed per-AGV estimate
      (:mod:`heuristics.incremental`); with c > 1 it times the c best of them with the true
      evaluator pass on the partial plan and takes the best (c more passes per inserted task:
      worth it on small instances, too slow at 240 tasks).
    """

    alpha: float = 0.995
    t0: float | None = None
    t_end: float | None = None
    iterations: int | None = None
    time_limit: float | None = 10.0
    destroy_size: int = 4
    removal_bias: float = 1.0
    critical_share: float = 0.5
    penalty: float = 10.0
    probes: int = 20
    station_orders: bool | None = None
    order_share: float = 0.15
    optimistic_share: float = 0.75
    early_resupply: bool | None = None
    resupply_share: float = 0.1
    confirm_top: int = 1
    small_share: float = 0.0
    steps: int | None = None
    small_moves: tuple[str, ...] = ("swap", "relocate")
    restarts: int | None = None
    polish: bool = False

    def __post_init__(self) -> None:
        _need(0.0 < self.alpha < 1.0, "alpha", f"must be in (0, 1), got {self.alpha}")
        _need(self.t0 is None or self.t0 > 0, "t0", f"must be > 0, got {self.t0}")
        _need(self.t_end is None or self.t_end > 0, "t_end", f"must be > 0, got {self.t_end}")
        if self.t0 is not None and self.t_end is not None:
            _need(self.t_end < self.t0, "t_end", f"must be below t0 ({self.t_end} >= {self.t0})")
        _need(
            self.iterations is None or self.iterations >= 0,
            "iterations",
            f"must be >= 0, got {self.iterations}",
        )
        _need(
            self.time_limit is None or self.time_limit > 0,
            "time_limit",
            f"must be > 0, got {self.time_limit}",
        )
        _need(self.destroy_size >= 1, "destroy_size", f"must be >= 1, got {self.destroy_size}")
        _need(self.removal_bias >= 0, "removal_bias", f"must be >= 0, got {self.removal_bias}")
        _need(
            0.0 <= self.critical_share <= 1.0,
            "critical_share",
            f"must be in [0, 1], got {self.critical_share}",
        )
        _need(self.penalty >= 0, "penalty", f"must be >= 0, got {self.penalty}")
        _need(self.probes >= 1, "probes", f"must be >= 1, got {self.probes}")
        _need(self.confirm_top >= 1, "confirm_top", f"must be >= 1, got {self.confirm_top}")
        _need(
            self.restarts is None or self.restarts >= 1,
            "restarts",
            f"must be >= 1, got {self.restarts}",
        )
        _need(self.steps is None or self.steps >= 1, "steps", f"must be >= 1, got {self.steps}")
        _need(
            0.0 <= self.small_share <= 1.0,
            "small_share",
            f"must be in [0, 1], got {self.small_share}",
        )
        for name in self.small_moves:
            _need(name in SMALL, "small_moves", f"unknown move {name!r} (one of {sorted(SMALL)})")

        _need(
            0.0 <= self.optimistic_share <= 1.0,
            "optimistic_share",
            f"must be in [0, 1], got {self.optimistic_share}",
        )
        _need(
            0.0 <= self.order_share < 1.0,
            "order_share",
            f"must be in [0, 1), got {self.order_share}",
        )


def _need(cond: bool, name: str, msg: str) -> None:
    if not cond:
        raise InputError(f"{name} {msg}", field=name)


def objective(schedule: Schedule, inst: Instance, penalty: float) -> float:
    """W of a schedule (module docstring): makespan plus penalties; inf when deadlocked."""
    if schedule.deadlock:
        return math.inf
    tau = inst.arrays.tau
    excess = sum(max(0, t.tardiness - tau[t.task]) for t in schedule.times)
    n_stock = sum(1 for v in schedule.violations if "stock" in v)
    return schedule.makespan + penalty * excess + 100.0 * penalty * n_stock


def penalised(inst: Instance, tasks: list[int], times: EvalTimes, penalty: float) -> float:
    """W from the evaluator's raw times; the same formula as :func:`objective`."""
    if times.deadlock:
        return math.inf
    if not times.violations:  # the evaluator flags every tardiness beyond tau
        return float(times.makespan)
    deliv, limit = times.delivered, _limits(inst)
    excess = sum(max(0, deliv[m] - limit[m]) for m in tasks)
    n_stock = sum(1 for v in times.violations if "stock" in v)
    return times.makespan + penalty * excess + 100.0 * penalty * n_stock


_LIMITS: dict[int, tuple[Instance, list[int]]] = {}


def _limits(inst: Instance) -> list[int]:
    """``deadline + tau`` per task, cached per instance object (hashing one is slow)."""
    hit = _LIMITS.get(id(inst))
    if hit is None or hit[0] is not inst:
        a = inst.arrays
        if len(_LIMITS) > 16:
            _LIMITS.clear()
        hit = _LIMITS[id(inst)] = (inst, [d + t for d, t in zip(a.deadline, a.tau, strict=True)])
    return hit[1]


SMALL_TASKS = 16


def default_effort(n_tasks: int) -> tuple[int, int]:
    """``(moves per temperature level, cooling schedules)`` when :class:`SAParams` leaves
    ``steps`` / ``restarts`` unset: ``(2, 2)`` for at most ``SMALL_TASKS`` = 16 tasks, else
    ``(1, 1)``, the paper's single schedule of one move per level.

    A 12-task move costs ~0.17 ms, so the paper's 919 iterations use a fifth of a 1 s budget;
    two moves per level and a second schedule reheated from the best plan (3676 iterations,
    ~0.7 s) measurably close the gap to the optimum (docs/results/sa.md), while 240-task
    instances and the online re-plans (60+ open tasks at a batch release) are unchanged.
    """
    return (2, 2) if n_tasks <= SMALL_TASKS else (1, 1)


def exact_space(
    n_tasks: int, state: EvalState | None, tasks: set[int] | frozenset[int] | None
) -> bool:
    """Default plan space (``station_orders`` / ``early_resupply`` left ``None``): the exact
    models' (explicit station orders and resupply visits) for an offline solve of a whole
    instance of at most ``SMALL_TASKS`` tasks, else the heuristic FCFS space.

    Offline small results are compared with the exact optimum, so they search the same
    space; the online re-plans (a state) and large instances keep FCFS stations and
    resupply by need, which is what the simulator executes (DESIGN sections 3-4).
    """
    return state is None and tasks is None and n_tasks <= SMALL_TASKS


def initial_state(inst: Instance) -> EvalState:
    """The instance's own start (time 0, start cells and stocks) as an :class:`EvalState`."""
    return EvalState(
        agent_time=(0,) * inst.n_agents,
        agent_cell=tuple(a.start for a in inst.agents),
        agent_stock=tuple(a.stock for a in inst.agents),
        input_time={},
        station_free=(0,) * inst.n_stations,
    )


class _Moves:
    """One move: a station reorder (with ``order_share``, if orders are searched) or else a
    destroy (critical AGV with ``critical_share``, else anywhere) followed by the repair."""

    def __init__(
        self,
        params: SAParams,
        destroy: tuple[Operator, Operator] | None,
        repair: Operator | None,
        evaluate: FastEvaluator,
    ) -> None:
        self.evaluate = evaluate
        self.share = params.critical_share
        self.order_share = params.order_share if params.station_orders else 0.0
        self.resupply_share = params.resupply_share if params.early_resupply else 0.0
        self.destroy = destroy or (DESTROY["mu"], DESTROY["critical"])
        self.repair = repair or REPAIR["best"]
        self.small_share = params.small_share
        self.small = [SMALL[n] for n in params.small_moves]

    def __call__(self, cur: LNSState, rng: np.random.Generator) -> LNSState:
        cand = cur.copy()
        if self.small_share > 0 and rng.random() < self.small_share:
            self.small[int(rng.integers(len(self.small)))](cand, rng)
            return cand
        if self.order_share > 0 and rng.random() < self.order_share:
            REORDER["station_best"](cand, rng)
            return cand
        if self.resupply_share > 0 and rng.random() < self.resupply_share:
            REORDER["resupply"](cand, rng)
            return cand
        op = self.destroy[1] if self.share > 0 and rng.random() < self.share else self.destroy[0]
        op(cand, rng)
        self.repair(cand, rng)
        return cand


def fit_t0(
    inst: Instance,
    todo: list[int],
    cur: LNSState,
    w0: float,
    moves: _Moves,
    params: SAParams,
    rng: np.random.Generator,
    deadline: float,
) -> float:
    """T0 from a random walk of ``params.probes`` moves (rule in :class:`SAParams`)."""
    worse: list[float] = []
    walk, w = cur, w0
    for _ in range(params.probes):
        if time.perf_counter() >= deadline:
            break
        cand = moves(walk, rng)
        times = moves.evaluate(cand.plan())
        w_new = penalised(inst, todo, times, params.penalty)
        if math.isinf(w_new):
            continue
        if w_new > w:
            worse.append(w_new - w)
        cand.refresh(cand.plan().sequences, times)
        walk, w = cand, w_new
    delta = float(np.median(worse)) if worse else 1.0
    return delta / math.log(2.0)


def solve_sa(
    inst: Instance,
    params: SAParams,
    rng: np.random.Generator,
    state: EvalState | None = None,
    tasks: set[int] | frozenset[int] | None = None,
    *,
    acceptance: Acceptance | None = None,
    stop: StopRule | None = None,
    destroy: tuple[Operator, Operator] | None = None,
    repair: Operator | None = None,
) -> Result:
    """Run Algorithm 1 on ``tasks`` (all by default) from ``state`` (the start by default).

    With a ``state`` (online re-planning) only ``tasks`` are planned: tasks already picked up
    are not in the plan and their AGV's availability is in the state. ``acceptance`` and
    ``stop`` replace the Metropolis rule and the temperature/iteration/time stop; ``destroy``
    (a pair: anywhere, critical AGV) and ``repair`` replace the LNS operators. Deterministic
    for a given ``rng`` unless the time limit cuts the search.
    """
    t_start = time.perf_counter()
    deadline = t_start + (params.time_limit if params.time_limit is not None else math.inf)
    exact = exact_space(inst.n_tasks if tasks is None else len(tasks), state, tasks)
    params = replace(
        params,
        station_orders=exact if params.station_orders is None else params.station_orders,
        early_resupply=exact if params.early_resupply is None else params.early_resupply,
    )
    if tasks is not None and state is None:
        state = initial_state(inst)
    todo = sorted(range(inst.n_tasks) if tasks is None else tasks)
    plan0 = greedy_plan(inst, tasks=todo, state=state)
    fast = FastEvaluator(inst, state)
    times0 = fast(plan0)
    w0 = penalised(inst, todo, times0, params.penalty)
    stats: dict[str, Any] = {
        "penalty": params.penalty,
        "greedy_makespan": times0.makespan,
        "iterations": 0,
        "accepted": 0,
        "improved": 0,
        "history_current": [],
        "history_best": [],
        "station_orders": bool(params.station_orders),
        "early_resupply": bool(params.early_resupply),
    }
    if not todo or math.isinf(w0):
        return _result(inst, plan0, stats, t_start, state)
    cur = LNSState.start(
        inst,
        plan0.sequences,
        times0,
        todo,
        state,
        penalty=params.penalty,
        destroy_size=params.destroy_size,
        removal_bias=params.removal_bias,
        station_orders=bool(params.station_orders),
        early_resupply=bool(params.early_resupply),
    )
    moves = _Moves(params, destroy, repair, fast)
    score = cur.score = lambda plan: penalised(inst, todo, fast(plan), params.penalty)
    cur.optimistic_share = params.optimistic_share
    if params.confirm_top > 1:
        partial = FastEvaluator(inst, state if state is not None else initial_state(inst))
        cur.confirm_top = params.confirm_top
        cur.timed = lambda plan, inputs: penalised(
            inst, [m for q in plan.sequences for m in q], partial(plan, inputs), params.penalty
        )
    if params.t0 is not None:
        t0 = params.t0
    else:
        t0 = fit_t0(inst, todo, cur, w0, moves, params, rng, deadline)
    t_end = params.t_end if params.t_end is not None else t0 / END_RATIO
    if t_end >= t0:
        raise InputError(f"t_end {t_end} must be below the fitted t0 {t0:.4g}", field="t_end")
    auto_steps, auto_schedules = default_effort(len(todo))
    steps = params.steps if params.steps is not None else auto_steps
    n_schedules = params.restarts if params.restarts is not None else auto_schedules
    cooled = TemperatureStop(t_end)
    rules: list[StopRule] = [TimeStop(deadline - t_start)]
    if params.iterations is not None:
        rules.append(IterationStop(params.iterations))
    limits = AnyStop(tuple(rules))
    accept = acceptance or Metropolis()
    best_plan, best_rank, best_state = plan0, (not times0.feasible, w0), cur
    w, temp, it, schedules = w0, t0, 0, 1
    hist_cur: list[float] = stats["history_current"]
    hist_best: list[float] = stats["history_best"]
    while True:
        progress = Progress(it, temp, time.perf_counter() - t_start)
        if stop is not None:
            if stop.should_stop(progress):
                break
        elif limits.should_stop(progress):
            break
        elif cooled.should_stop(progress):
            if schedules >= n_schedules:
                break
            # reheat: the next cooling schedule starts from the best plan so far
            cur, w, temp, schedules = best_state, best_rank[1], t0, schedules + 1
        cand = moves(cur, rng)
        plan = cand.plan()
        times = fast(plan)
        w_new = penalised(inst, todo, times, params.penalty)
        if accept.accept(w_new - w, temp, rng):
            cand.refresh(plan.sequences, times)
            cur, w = cand, w_new
            stats["accepted"] += 1
            rank = (not times.feasible, w_new)
            if rank < best_rank:
                best_rank, best_plan, best_state = rank, plan, cand
                stats["improved"] += 1
        hist_cur.append(w)
        hist_best.append(best_rank[1])
        it += 1
        if it % steps == 0:
            temp *= params.alpha
    stats["schedules"] = schedules
    stats["steps"] = steps
    if params.polish and time.perf_counter() < deadline:
        polished, w_pol = polish(best_plan, best_rank[1], score, inst.arrays.pickup, deadline)
        gain = best_rank[1] - w_pol if w_pol < best_rank[1] else 0.0
        if gain > 0 and (fast(polished).feasible or best_rank[0]):
            best_plan, best_rank = polished, (not fast(polished).feasible, w_pol)
        stats["polish_gain"] = gain
    stats.update(
        iterations=it, t0=t0, t_end=t_end, temperature_final=temp, best_objective=best_rank[1]
    )
    return _result(inst, best_plan, stats, t_start, state)


def _result(
    inst: Instance,
    plan: Plan,
    stats: dict[str, Any],
    t_start: float,
    state: EvalState | None,
) -> Result:
    final = evaluate(inst, plan, state)  # the reported makespan is always the evaluator's
    best = stats.get("best_objective")
    # the search's own figure must agree; a mismatch would mean the fast pass drifted
    stats["search_agrees"] = best is None or objective(final, inst, stats["penalty"]) == best
    return Result.of_schedule("sa", final, time.perf_counter() - t_start, stats)
