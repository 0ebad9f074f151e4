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
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from heuristics import kernels as kn
from heuristics.acceptance import Acceptance, Metropolis
from heuristics.arraystate import ArrayEngine, Scored
from heuristics.incremental import FastEvaluator
from heuristics.kernel_cache import compile_lock
from heuristics.lns import DESTROY, REORDER, REPAIR, SMALL, LNSState, Operator, insert_best
from heuristics.sa_params import END_RATIO, SAParams
from instances.errors import InputError
from instances.evaluate import EvalState, EvalTimes, cut_schedule, evaluate, initial_state
from instances.generate import config_for, generate
from instances.greedy import greedy_plan
from instances.model import Instance
from instances.plan import Plan, Schedule
from instances.result import Result
from instances.statistics import SearchStatistics, Statistics


@dataclass
class SAStatistics:
    """What one search did, counted while it runs; ``Result.stats`` holds it frozen
    (:meth:`frozen`: the common fields and a :class:`SearchStatistics`)."""

    penalty: float
    greedy_makespan: int
    station_orders: bool
    early_resupply: bool
    engine: str
    iterations: int = 0
    accepted: int = 0
    improved: int = 0
    history_current: list[float] = field(default_factory=list)
    history_best: list[float] = field(default_factory=list)
    schedules: int = 0
    steps: int = 0
    t0: float | None = None
    t_end: float | None = None
    temperature_final: float | None = None
    best_objective: float | None = None
    polish_iterations: int = 0
    polish_improved: bool = False
    stopped_by: str = "budget"  # or "wall_clock": the time limit cut the search

    def frozen(self, search_agrees: bool) -> Statistics:
        """The typed, frozen statistics of the search."""
        search = SearchStatistics(
            penalty=self.penalty,
            greedy_makespan=self.greedy_makespan,
            station_orders=self.station_orders,
            early_resupply=self.early_resupply,
            engine=self.engine,
            accepted=self.accepted,
            improved=self.improved,
            schedules=self.schedules,
            steps=self.steps,
            t0=self.t0,
            t_end=self.t_end,
            temperature_final=self.temperature_final,
            best_objective=self.best_objective,
            polish_iterations=self.polish_iterations,
            polish_improved=self.polish_improved,
            search_agrees=search_agrees,
            history_current=tuple(self.history_current),
            history_best=tuple(self.history_best),
        )
        return Statistics(stopped_by=self.stopped_by, iterations=self.iterations, search=search)


def objective(schedule: Schedule, inst: Instance, penalty: float) -> float:
    """W of a schedule (module docstring): makespan plus penalties; inf when deadlocked."""
    if schedule.deadlock:
        return math.inf
    tau = inst.arrays.tau
    excess = sum(max(0, t.tardiness - tau[t.task]) for t in schedule.times)
    n_stock = sum(1 for v in schedule.violations if "stock" in v)
    return schedule.makespan + penalty * excess + 100.0 * penalty * n_stock


def penalised(limit: list[int], tasks: list[int], times: EvalTimes, penalty: float) -> float:
    """W from the evaluator's raw times (``limit[m] = deadline + tau``); as :func:`objective`."""
    if times.deadlock:
        return math.inf
    if not times.violations:  # the evaluator flags every tardiness beyond tau
        return float(times.makespan)
    deliv = times.delivered
    excess = sum(max(0, deliv[m] - limit[m]) for m in tasks)
    n_stock = sum(1 for v in times.violations if "stock" in v)
    return times.makespan + penalty * excess + 100.0 * penalty * n_stock


def task_limits(inst: Instance) -> list[int]:
    """``deadline + tau`` per task: the latest delivery W does not penalise."""
    a = inst.arrays
    return [d + t for d, t in zip(a.deadline, a.tau, strict=True)]


SMALL_TASKS = 16
MEDIUM_TASKS = 60


def default_effort(n_tasks: int, offline: bool = False, exact: bool = False) -> tuple[int, int]:
    """``(moves per temperature level, cooling schedules)`` when :class:`SAParams` leaves
    ``steps`` / ``restarts`` unset: for a :func:`tiny_solve` (offline, at most
    ``SMALL_TASKS`` = 16 tasks, ``exact`` space) ``TINY_EFFORTS`` by size, ``(6, 2)`` up to
    12 tasks, ``TINY_EFFORT`` = ``(6, 8)`` up to 16; ``(2, 2)`` for other
    searches of at most 16 tasks; ``(4, 4)`` for an ``offline`` solve of a whole instance of
    at most ``MEDIUM_TASKS`` = 60 tasks; else ``(1, 1)``, the paper's single schedule.

    A 12-task move costs ~0.17 ms, so the paper's 919 iterations use a fifth of a 1 s budget.
    A tiny solve cools over the makespan's own scale (``TINY_T0``), 322 levels a schedule,
    and its landscape is needle-like (a tightly packed optimum whose every neighbour is 1-5
    slots worse), so it takes more moves per level and more reheats from the best plan,
    3,864 / 15,456 iterations (docs/results/budgets.md, issue 24). At 17-60 tasks the
    compiled FCFS search makes 14,704 moves in 0.1-0.6 s, which closes most of the gap the
    single schedule leaves on the K = 2 medium instances. 240-task instances and the online
    re-plans (60+ open tasks at a batch release) keep the paper's schedule
    (docs/results/sa.md).
    """
    if tiny_solve(n_tasks, offline, exact):
        return next(e for n, e in TINY_EFFORTS if n_tasks <= n)
    if n_tasks <= SMALL_TASKS:
        return (2, 2)
    return (4, 4) if polish_phase(n_tasks, offline) else (1, 1)


TINY_EFFORT = (6, 8)  # moves per level, cooling schedules of a tiny_solve of 13-16 tasks
# ... and of smaller ones, by task count (issue 24): the small set's instances (4-12 tasks)
# reach the same quality over seeds 0-9 with 2 schedules (median 0%, max 3.2% as with 8)
# within a second of CPU; the 16-task medium instances need all 8 (medium-s1-k2-m16: 53
# against 50-51 with 3)
TINY_EFFORTS = ((12, (6, 2)), (SMALL_TASKS, TINY_EFFORT))
TINY_T0 = 1.5  # a tiny solve, in slots: a one-slot worsening accepted with p = 0.51
TINY_END_RATIO = 5.0  # ... and with p = 0.036 at the end (T_end = T0 / 5 = 0.3)


def tiny_solve(n_tasks: int, offline: bool, exact: bool) -> bool:
    """An offline solve of a whole instance of at most ``SMALL_TASKS`` tasks in the exact
    space (the small set, compared with exact optima). It anneals at fixed temperatures on
    the makespan's scale, ``TINY_T0`` down to ``TINY_T0 / TINY_END_RATIO``, instead of the
    fitted T0: the random walk from the greedy plan that fits T0 crosses tardiness penalties
    (10 per slot) and gave T0 = 8-60 where good plans differ by 1-3 slots, so most of each
    schedule was a random walk and it froze in whichever basin it was in. Its critical
    destroy removes tasks of the critical path (``critical_destroy="path"``), and it has
    no separate polish (it is in the exact space already; ``TINY_EFFORT`` has the reheats).
    """
    return exact and offline and n_tasks <= SMALL_TASKS


def polish_phase(n_tasks: int, offline: bool) -> bool:
    """Default of ``exact_polish``: an offline solve of a whole instance of at most
    ``MEDIUM_TASKS`` tasks. Above 16 tasks the search runs in the FCFS space (station orders
    first-come-first-served, resupply by need), which cannot express every exact plan, so
    ``POLISH_EFFORT`` schedules in the exact space start from its best plan; at most 16 tasks
    they are two more reheats there. Above 60 tasks (the paper preset) and online the
    Python exact space is too slow for the budget, so the search is the paper's alone.
    """
    return offline and n_tasks <= MEDIUM_TASKS


_WARMED = [False]


def warm_kernels() -> None:
    """Compile the array engine's kernels once per process, before any SA clock starts.

    Numba compiles on the first call (seconds, tens of seconds on a cold on-disk cache under
    load). Counted inside a ``time_limit`` it cut the first search of a fresh process, so a
    cold process did not repeat a warm one with the same seed. A 20-task FCFS solve with
    its own generator, offline and as a re-plan, reaches every kernel and leaves the
    caller's state alone."""
    if _WARMED[0]:
        return
    _WARMED[0] = True
    from importlib.metadata import version

    inst = generate(config_for("small", agents=2, lines=5, seed=0))
    # no clock: a cold compile of the first kernels outlasted the default 10 s, and then the
    # loop kernel (anneal) was never reached and compiled later, inside a caller's limit
    params = SAParams(iterations=200, time_limit=None, exact_polish=False)
    with compile_lock(kn.__file__, version("numba")):  # other cold processes wait, then load
        solve_sa(inst, params, np.random.default_rng(0))  # offline
        sched = evaluate(inst, greedy_plan(inst))
        state, left = cut_schedule(inst, sched, sched.makespan // 3)
        solve_sa(inst, params, np.random.default_rng(0), state=state, tasks=set(left))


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
        critical = "critical_path" if params.critical_destroy == "path" else "critical"
        self.destroy = destroy or (DESTROY["mu"], DESTROY[critical])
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


class SearchEngine(Protocol):
    """The annealing loop's view of a search state: one move at a time, best plan kept."""

    def propose(self, rng: np.random.Generator) -> Scored:
        """Build a candidate from the current plan with one move and score it."""
        ...

    def accept(self) -> None:
        """The last candidate becomes the current plan."""
        ...

    def keep_best(self) -> None:
        """Remember the current plan as the best."""
        ...

    def restart_from_best(self) -> None: ...

    def best_plan(self) -> Plan: ...


class ReferenceEngine:
    """The reference path: :class:`LNSState` on Python lists, every candidate timed by
    :func:`instances.evaluate.evaluate_times`; any plan space and any operators."""

    def __init__(
        self,
        cur: LNSState,
        plan0: Plan,
        moves: _Moves,
        limit: list[int],
        todo: list[int],
        penalty: float,
    ) -> None:
        self.cur, self.best_state, self._best = cur, cur, plan0
        self.moves, self.limit, self.todo, self.penalty = moves, limit, todo, penalty
        self.cand, self.plan = cur, plan0
        self.times: EvalTimes | None = None

    def propose(self, rng: np.random.Generator) -> Scored:
        self.cand = self.moves(self.cur, rng)
        self.plan = self.cand.plan()
        times = self.times = self.moves.evaluate(self.plan)
        w = penalised(self.limit, self.todo, times, self.penalty)
        return Scored(w, times.feasible, times.makespan)

    def accept(self) -> None:
        assert self.times is not None
        self.cand.refresh(self.plan.sequences, self.times)
        self.cur = self.cand

    def keep_best(self) -> None:
        self.best_state, self._best = self.cur, self.plan

    def restart_from_best(self) -> None:
        self.cur = self.best_state

    def best_plan(self) -> Plan:
        return self._best


def fit_t0(
    engine: SearchEngine, w0: float, probes: int, rng: np.random.Generator, deadline: float
) -> float:
    """T0 from a random walk of ``probes`` moves (rule in :class:`SAParams`)."""
    worse: list[float] = []
    w = w0
    for _ in range(probes):
        if time.perf_counter() >= deadline:
            break
        w_new = engine.propose(rng).w
        if math.isinf(w_new):
            continue
        if w_new > w:
            worse.append(w_new - w)
        engine.accept()
        w = w_new
    delta = float(np.median(worse)) if worse else 1.0
    return delta / math.log(2.0)


def uses_array_engine(params: SAParams, custom: bool) -> bool:
    """The array engine runs the default moves in the heuristic plan space (FCFS stations,
    resupply by need); anything else runs on the reference path."""
    return (
        params.engine == "array"
        and not custom
        and not params.station_orders
        and not params.early_resupply
        and params.small_share == 0
        and params.confirm_top == 1
        and params.critical_destroy != "path"
    )


def solve_sa(
    inst: Instance,
    params: SAParams,
    rng: np.random.Generator,
    state: EvalState | None = None,
    tasks: set[int] | frozenset[int] | None = None,
    *,
    acceptance: Acceptance | None = None,
    destroy: tuple[Operator, Operator] | None = None,
    repair: Operator | None = None,
    keep: tuple[tuple[int, ...], ...] | None = None,
) -> Result:
    """Run Algorithm 1 on ``tasks`` (all by default) from ``state`` (the start by default).

    With a ``state`` (online re-planning) only ``tasks`` are planned: tasks already picked up
    are not in the plan and their AGV's availability is in the state. ``acceptance``
    replaces the Metropolis rule (the stops are ``params``'s, whatever the loop); ``destroy``
    (a pair: anywhere, critical AGV) and ``repair`` replace the LNS operators (reference
    path). Deterministic for a given ``rng`` unless the time limit cuts the search.

    ``keep`` (online re-planning) is a partial plan to start from: its sequences restricted
    to ``tasks``, the other tasks inserted by the repair (:func:`warm_plan`). The search
    starts from it when its W is below the greedy plan's, else from the greedy plan.
    """
    n_todo = inst.n_tasks if tasks is None else len(tasks)
    exact = exact_space(n_todo, state, tasks)
    offline = state is None and tasks is None
    orders = exact if params.station_orders is None else params.station_orders
    tiny = tiny_solve(n_todo, offline, orders)
    params = params.with_(
        station_orders=orders,
        early_resupply=exact if params.early_resupply is None else params.early_resupply,
        critical_destroy=params.critical_destroy or ("path" if tiny else "agv"),
    )
    # the compiled kernels time no final operations: such instances take the reference path
    array = uses_array_engine(params, destroy is not None or repair is not None)
    array = array and not inst.has_final
    if kn.COMPILED and array:  # the reference path (tiny solves) never loads the kernels
        warm_kernels()  # before the clock: a time limit must not count numba's first compile
    t_start = time.perf_counter()
    deadline = t_start + (params.time_limit if params.time_limit is not None else math.inf)
    if tasks is not None and state is None:
        state = initial_state(inst)
    todo = sorted(range(inst.n_tasks) if tasks is None else tasks)
    plan0 = greedy_plan(inst, tasks=todo, state=state)
    fast = FastEvaluator(inst, state)
    times0 = fast(plan0)
    limit = task_limits(inst)
    w0 = penalised(limit, todo, times0, params.penalty)
    greedy_makespan = times0.makespan
    if keep is not None and todo and not math.isinf(w0):
        warm = warm_plan(inst, state, todo, keep, params, array)
        times_w = fast(warm)
        w_w = penalised(limit, todo, times_w, params.penalty)
        if (not times_w.feasible, w_w) < (not times0.feasible, w0):
            plan0, times0, w0 = warm, times_w, w_w
    stats = SAStatistics(
        penalty=params.penalty,
        greedy_makespan=greedy_makespan,
        station_orders=bool(params.station_orders),
        early_resupply=bool(params.early_resupply),
        engine="array" if array else "reference",
    )
    if not todo or math.isinf(w0):
        return _result(inst, plan0, stats, t_start, state)
    engine: SearchEngine
    if array:
        engine = ArrayEngine(
            inst,
            state,
            todo,
            plan0.sequences,
            penalty=params.penalty,
            destroy_size=params.destroy_size,
            removal_bias=params.removal_bias,
            critical_share=params.critical_share,
        )
    else:
        engine = _reference_engine(
            inst, params, state, todo, plan0, times0, fast, limit, destroy, repair
        )
    if params.t0 is not None:
        t0 = params.t0
    elif tiny:
        t0 = TINY_T0
    else:
        t0 = fit_t0(engine, w0, params.probes, rng, deadline)
        engine.restart_from_best()  # the walk only measures; the search starts at greedy
        if time.perf_counter() >= deadline:
            stats.stopped_by = "wall_clock"
    ratio = TINY_END_RATIO if tiny else END_RATIO
    t_end = params.t_end if params.t_end is not None else t0 / ratio
    if t_end >= t0:
        raise InputError(f"t_end {t_end} must be below the fitted t0 {t0:.4g}", field="t_end")
    auto_steps, auto_schedules = default_effort(len(todo), offline, tiny)
    steps = params.steps if params.steps is not None else auto_steps
    n_schedules = params.restarts if params.restarts is not None else auto_schedules
    run = _Run(t0, t_end, steps, n_schedules, (not times0.feasible, w0), t_start, deadline)
    if isinstance(engine, ArrayEngine) and acceptance is None:
        _anneal_compiled(engine, run, params, rng, stats)
    else:
        _anneal(engine, run, params, rng, stats, acceptance or Metropolis())
    stats.schedules, stats.steps, stats.iterations = run.schedules, steps, run.it
    stats.t0, stats.t_end, stats.temperature_final = t0, t_end, run.temp
    stats.best_objective = run.best_rank[1]
    best = engine.best_plan()
    polish = params.exact_polish
    if polish is None:
        custom = acceptance, destroy, repair
        polish = polish_phase(len(todo), offline) and custom == (None,) * 3 and not tiny
    if polish and not math.isinf(run.best_rank[1]):
        best = _exact_polish(inst, params, rng, best, run, fast, limit, todo, stats)
    return _result(inst, best, stats, t_start, state)


POLISH_EFFORT = (2, 2)  # moves per level, schedules: the small instances' effort


def _exact_polish(
    inst: Instance,
    params: SAParams,
    rng: np.random.Generator,
    plan: Plan,
    main: _Run,
    fast: FastEvaluator,
    limit: list[int],
    todo: list[int],
    stats: SAStatistics,
) -> Plan:
    """``POLISH_EFFORT`` cooling schedules from ``plan`` in the exact space (explicit station
    orders and resupply visits, starting from the ones ``plan`` executes; T0 fitted again
    from there), on the reference path after either engine, so both engines still give the
    same plans. Returns ``plan`` unless the polish found a better one (feasible first, W)."""
    left = None if params.iterations is None else params.iterations - main.it
    if left == 0:
        return plan  # the iteration cap counts both phases
    exact = params.with_(station_orders=True, early_resupply=True, iterations=left)
    engine = _reference_engine(inst, exact, None, todo, plan, fast(plan), fast, limit, None, None)
    if plan.resupply is not None and engine.cur.forced is not None:  # keep its early visits
        engine.cur.forced = [m in plan.resupply for m in range(inst.n_tasks)]
    if params.t0 is not None:
        t0 = params.t0
    else:
        t0 = fit_t0(engine, main.best_rank[1], params.probes, rng, main.deadline)
        engine.restart_from_best()
    t_end = params.t_end if params.t_end is not None else t0 / END_RATIO
    if t_end >= t0:
        return plan
    steps, schedules = POLISH_EFFORT
    run = _Run(t0, t_end, steps, schedules, main.best_rank, main.t_start, main.deadline)
    _anneal(engine, run, exact, rng, stats, Metropolis())
    stats.polish_iterations = run.it
    stats.iterations += run.it
    if run.best_rank >= main.best_rank:
        return plan
    stats.best_objective = run.best_rank[1]
    stats.polish_improved = True
    return engine.best_plan()


@dataclass
class _Run:
    """The annealing loop's settings and where it is."""

    t0: float
    t_end: float
    steps: int
    n_schedules: int
    best_rank: tuple[bool, float]
    t_start: float
    deadline: float
    it: int = 0
    schedules: int = 1
    temp: float = 0.0

    def __post_init__(self) -> None:
        self.temp = self.t0


def _anneal(
    engine: SearchEngine,
    run: _Run,
    params: SAParams,
    rng: np.random.Generator,
    stats: SAStatistics,
    accept: Acceptance,
) -> None:
    """The annealing loop in Python (any engine and acceptance), with the compiled loop's
    stops: the wall-clock cap, ``params.iterations``, and ``t_end`` after the last of the
    cooling schedules."""
    w = run.best_rank[1]
    hist_cur, hist_best = stats.history_current, stats.history_best
    while True:
        if time.perf_counter() >= run.deadline:
            stats.stopped_by = "wall_clock"
            break
        if params.iterations is not None and run.it >= params.iterations:
            break
        if run.temp <= run.t_end:
            if run.schedules >= run.n_schedules:
                break
            # reheat: the next cooling schedule starts from the best plan so far
            engine.restart_from_best()
            w, run.temp, run.schedules = run.best_rank[1], run.t0, run.schedules + 1
        cand = engine.propose(rng)
        if accept.accept(cand.w - w, run.temp, rng):
            engine.accept()
            w = cand.w
            stats.accepted += 1
            rank = (not cand.feasible, cand.w)
            if rank < run.best_rank:
                run.best_rank = rank
                engine.keep_best()
                stats.improved += 1
        hist_cur.append(w)
        hist_best.append(run.best_rank[1])
        run.it += 1
        if run.it % run.steps == 0:
            run.temp *= params.alpha


CHUNK = 32  # iterations per compiled call; the time limit is checked between calls


def _anneal_compiled(
    engine: ArrayEngine, run: _Run, params: SAParams, rng: np.random.Generator, stats: SAStatistics
) -> None:
    """The same loop as :func:`_anneal` with Metropolis and the default stops, compiled
    (:func:`heuristics.kernels.anneal`); the time limit is checked every ``CHUNK`` iterations."""
    loop = np.zeros(kn.N_L)
    loop[kn.L_W], loop[kn.L_TEMP], loop[kn.L_IT], loop[kn.L_SCHED] = (
        run.best_rank[1], run.temp, run.it, run.schedules,
    )  # fmt: skip
    loop[kn.L_BEST_BAD], loop[kn.L_BEST_W] = float(run.best_rank[0]), run.best_rank[1]
    cfg = np.zeros(kn.N_S)
    cfg[kn.S_ALPHA], cfg[kn.S_T0], cfg[kn.S_TEND] = params.alpha, run.t0, run.t_end
    cfg[kn.S_STEPS], cfg[kn.S_SCHEDULES] = run.steps, run.n_schedules
    cfg[kn.S_MAXIT] = -1 if params.iterations is None else params.iterations
    cfg[kn.S_SHARE], cfg[kn.S_DSIZE] = params.critical_share, params.destroy_size
    cfg[kn.S_PENALTY] = params.penalty
    finished = False
    while time.perf_counter() - run.t_start < run.deadline - run.t_start:
        hist_cur, hist_best, finished = engine.anneal(rng, loop, cfg, CHUNK)
        stats.history_current.extend(hist_cur)
        stats.history_best.extend(hist_best)
        if finished:
            break
    if not finished:
        stats.stopped_by = "wall_clock"
    run.it, run.temp, run.schedules = (
        int(loop[kn.L_IT]),
        float(loop[kn.L_TEMP]),
        int(loop[kn.L_SCHED]),
    )
    run.best_rank = (bool(loop[kn.L_BEST_BAD]), float(loop[kn.L_BEST_W]))
    stats.accepted, stats.improved = int(loop[kn.L_ACC]), int(loop[kn.L_IMP])


def warm_plan(
    inst: Instance,
    state: EvalState | None,
    todo: list[int],
    keep: tuple[tuple[int, ...], ...],
    params: SAParams,
    array: bool,
) -> Plan:
    """``keep`` restricted to ``todo``, then each other task of ``todo`` (by mu, then id)
    at its best deadlock-safe position by the repair's estimate (FCFS stations)."""
    if state is None:
        state = initial_state(inst)  # a partial plan is timed from an explicit state
    wanted = set(todo)
    kept = tuple(tuple(m for m in seq if m in wanted) for seq in keep)
    placed = {m for seq in kept for m in seq}
    mu = inst.arrays.mu
    new = sorted(wanted - placed, key=lambda m: (mu[m], m))
    if array:
        eng = ArrayEngine(
            inst, state, todo, kept, penalty=params.penalty, destroy_size=params.destroy_size,
            removal_bias=params.removal_bias, critical_share=params.critical_share,
        )  # fmt: skip
        return Plan(eng.complete(new))
    lns = LNSState.start(
        inst,
        kept,
        FastEvaluator(inst, state)(Plan(kept)),
        todo,
        state,
        penalty=params.penalty,
        destroy_size=params.destroy_size,
        removal_bias=params.removal_bias,
    )
    for m in new:
        insert_best(lns, m)
    return Plan(tuple(tuple(q) for q in lns.seqs))


def _reference_engine(
    inst: Instance,
    params: SAParams,
    state: EvalState | None,
    todo: list[int],
    plan0: Plan,
    times0: EvalTimes,
    fast: FastEvaluator,
    limit: list[int],
    destroy: tuple[Operator, Operator] | None,
    repair: Operator | None,
) -> ReferenceEngine:
    timed = None
    if params.confirm_top > 1:
        partial = FastEvaluator(inst, state if state is not None else initial_state(inst))

        def timed(plan: Plan, inputs: dict[int, int]) -> float:
            tasks = [m for q in plan.sequences for m in q]
            return penalised(limit, tasks, partial(plan, inputs), params.penalty)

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
        score=lambda plan: penalised(limit, todo, fast(plan), params.penalty),
        timed=timed,
        confirm_top=params.confirm_top,
        optimistic_share=params.optimistic_share,
    )
    moves = _Moves(params, destroy, repair, fast)
    return ReferenceEngine(cur, plan0, moves, limit, todo, params.penalty)


def _result(
    inst: Instance, plan: Plan, stats: SAStatistics, t_start: float, state: EvalState | None
) -> Result:
    final = evaluate(inst, plan, state)  # the reported makespan is always the evaluator's
    best = stats.best_objective
    # the search's own figure must agree; a mismatch would mean the fast pass drifted
    agrees = best is None or objective(final, inst, stats.penalty) == best
    return Result.of_schedule("sa", final, time.perf_counter() - t_start, stats.frozen(agrees))
