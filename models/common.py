"""What both exact models share: time windows, big-M data, lower bounds, plan extraction.

Everything here is derived from the evaluator's semantics (``instances.evaluate``), so every
window and bound is valid for every plan the evaluator can time:

* ``dd[m] = dist[pickup_m][delivery_m]``; ``cost[i][j] = dist[delivery_i][pickup_j]`` and
  ``via[i][j] = via_cost[delivery_i][pickup_j]`` (with a resupply visit); the same from the
  start node of AGV k: ``s_cost[k][j]``, ``s_via[k][j]``.
* Node distances are minima over sets of access cells, so they need not obey the triangle
  inequality; bounds therefore never chain distances, they only use single legs.
* Windows on the delivery time ``T_m`` and the processing start ``S_m``:
  ``est_s[m] = max(release_m, est_t[up])``,
  ``est_t[m] = max(est_s[m] + t_p, arr_m) + dd[m]`` where ``arr_m`` is the least arrival at
  the pickup over every possible predecessor (a start node, or a task's chain bound plus one
  leg); ``lst_t[m] = min(deadline_m + tau_m, H)`` and upstream ``lst_t[up] <= lst_s[m]``,
  ``lst_s[m] = lst_t[m] - dd[m] - t_p``. ``H`` is the makespan of the best known feasible
  plan (warm start or greedy) or else the largest ``deadline + tau``.
"""

from __future__ import annotations

import itertools
import math
import time
from dataclasses import dataclass, field, replace
from functools import cached_property
from typing import Any

import numpy as np

from instances.evaluate import evaluate
from instances.greedy import greedy_plan
from instances.model import Instance
from instances.plan import Plan, Schedule
from instances.result import Result, Status
from instances.statistics import Scalar, Statistics
from models import bounds, routes

EPS = 1e-6


class BuildTimeout(Exception):
    """The model could not be built within the time limit."""


@dataclass(frozen=True)
class Deadline:
    """The budgets of one call: ``work`` deterministic units (CP-SAT deterministic seconds,
    docs/model.md "Budgets") decide the result; ``limit`` wall-clock seconds from ``t0`` are
    only a safety cap. ``cuts`` names every phase the wall clock stopped (the result then
    says ``stopped_by: "wall_clock"``: it may differ run to run)."""

    t0: float
    limit: float
    work: float = math.inf
    used: list[float] = field(default_factory=lambda: [0.0])  # deterministic units spent
    cuts: list[str] = field(default_factory=list)

    @classmethod
    def start(cls, limit: float, work: float = math.inf) -> Deadline:
        return cls(time.perf_counter(), limit, work)

    def elapsed(self) -> float:
        return time.perf_counter() - self.t0

    def remaining(self) -> float:
        return self.limit - self.elapsed()

    def work_left(self) -> float:
        return max(0.0, self.work - self.used[0])

    def charge(self, units: float) -> None:
        self.used[0] += max(0.0, units)

    def cut(self, phase: str) -> None:
        """The wall clock stopped ``phase`` before its deterministic budget did."""
        if phase not in self.cuts:
            self.cuts.append(phase)

    def stopped_by(self) -> str:
        return "wall_clock" if self.cuts else "budget"

    def check(self, phase: str = "build") -> None:
        if self.remaining() <= 0:
            self.cut(phase)
            raise BuildTimeout


@dataclass(frozen=True)
class Incumbent:
    plan: Plan
    schedule: Schedule
    source: str  # "warm_start" or "greedy"


@dataclass
class Prep:
    """Instance data and derived windows, bounds and allowed arcs for the exact models.

    ``cost``/``via`` (task x task legs) are built on first use only: the models need them, the
    bounds do not, so an instance too large to model never pays for an ``n x n`` matrix.
    ``arcs_listed`` is false (and ``arcs`` empty) when the limit ran out, or the model would
    not fit in it, before every allowed arc was listed; ``n_arcs`` is then the count so far
    (or the full count).
    """

    inst: Instance
    n: int
    k: int
    cap: int  # the largest capacity (the only one when the fleet is uniform)
    caps: list[int]
    stock: list[int]
    dd: list[int]
    s_cost: list[list[int]]
    s_via: list[list[int]]
    est_s: list[int]
    lst_s: list[int]
    est_t: list[int]
    lst_t: list[int]
    horizon: int
    lb: int
    lb_parts: dict[str, int]
    stations: dict[int, list[int]]
    arcs: list[tuple[int, int]]
    arcs_listed: bool
    n_arcs: int
    start_arcs: list[tuple[int, int]]
    groups: list[list[int]]
    can_resupply: bool
    min_extra: list[int]
    incumbent: Incumbent | None
    infeasible: str | None = None
    notes: list[str] = field(default_factory=list)
    #: station -> the tasks with a final operation there (``t_final > 0``, at the delivery)
    finals: dict[int, list[int]] = field(default_factory=dict)

    @property
    def uniform_cap(self) -> bool:
        return len(set(self.caps)) == 1

    @cached_property
    def cost(self) -> list[list[int]]:
        a = self.inst.arrays
        out: list[list[int]] = self.inst.dist[np.ix_(a.delivery, a.pickup)].tolist()
        return out

    @cached_property
    def via(self) -> list[list[int]]:
        a = self.inst.arrays
        vc = self.inst.via_resupply[0]
        out: list[list[int]] = vc[np.ix_(a.delivery, a.pickup)].tolist()
        return out


def _lineage(inst: Instance) -> tuple[list[set[int]], list[set[int]]]:
    """Upstream (ancestors) and downstream (descendants) tasks of every task's line."""
    a = inst.arrays
    anc: list[set[int]] = []
    desc: list[set[int]] = [set() for _ in range(inst.n_tasks)]
    for m in range(inst.n_tasks):
        up: set[int] = set()
        u = a.upstream[m]
        while u >= 0:
            up.add(u)
            desc[u].add(m)
            u = a.upstream[u]
        anc.append(up)
    return anc, desc


def _incumbent(inst: Instance, warm: Plan | None) -> tuple[Incumbent | None, list[str]]:
    """The better feasible one of the warm start and the greedy plan."""
    notes: list[str] = []
    cands: list[Incumbent] = []
    if warm is not None:
        sched = evaluate(inst, warm)  # raises InputError on a malformed plan
        if sched.feasible:
            cands.append(Incumbent(warm, sched, "warm_start"))
        else:
            why = "; ".join((*sched.violations, *sched.deadlock)[:2])
            notes.append(f"warm start ignored: infeasible ({why})")
    g = greedy_plan(inst)
    gs = evaluate(inst, g, check=False)
    if gs.feasible:
        cands.append(Incumbent(g, gs, "greedy"))
    if not cands:
        return None, notes
    return min(cands, key=lambda c: c.schedule.makespan), notes


# task-evaluations of the incumbent polish per deterministic unit of the call's work, and at
# most POLISH_MAX of them: about 5% of the work, at most a second of this machine's evaluator
# (~20 us per task and evaluation on the 2-core reference machine)
POLISH_PER_WORK = 2_500
POLISH_MAX = 50_000


def polish_budget(work: float) -> int:
    """Task-evaluations of incumbent polishing for a call of ``work`` deterministic units:
    each evaluation of an n-task plan costs n (a count, never the clock)."""
    if not math.isfinite(work):
        return POLISH_MAX
    return int(min(POLISH_PER_WORK * work, POLISH_MAX))


@dataclass
class _Evals:
    """What a polish may still evaluate: ``left`` task-evaluations, and the wall cap."""

    left: int
    cost: int
    dl: Deadline | None

    def take(self) -> bool:
        """One more evaluation if the budget has it (False: stop; the wall clock is noted)."""
        if self.left < self.cost:
            return False
        if self.dl is not None and self.dl.remaining() <= 0:
            self.dl.cut("polish")
            return False
        self.left -= self.cost
        return True


def polish(inst: Instance, inc: Incumbent, evals: int, dl: Deadline | None = None) -> Incumbent:
    """First-improvement relocation of single tasks (evaluator-timed) on the incumbent.

    A cheap primal step only: a better incumbent gives a smaller horizon ``H``, hence tighter
    windows, fewer arcs and smaller big-Ms. Key: (makespan, sum of delivery times). It stops
    at a local optimum or when ``evals`` task-evaluations are spent (an n-task evaluation
    costs n), so the result does not depend on the clock; the wall cap ``dl`` is checked
    before every evaluation, so it holds at any size."""
    budget = _Evals(evals, max(1, inst.n_tasks), dl)
    seqs = [list(s) for s in inc.plan.sequences]
    sched = inc.schedule

    def key(sc: Schedule) -> tuple[int, int]:
        return sc.makespan, sum(t.delivered for t in sc.times)

    best = key(sched)
    improved = True
    while improved and budget.left >= budget.cost:
        improved = False
        moves = [(k, i, m) for k, seq in enumerate(seqs) for i, m in enumerate(seq)]
        for k, i, m in moves:
            found = _best_insertion(inst, seqs, k, i, m, best, budget)
            if found is None and budget.left < budget.cost:
                break
            if found is not None:  # restart from the new plan
                seqs, sched = found
                best, improved = key(sched), True
                break
    if sched is inc.schedule:
        return inc
    return Incumbent(sched.plan, sched, inc.source + "+polish")


def _best_insertion(
    inst: Instance,
    seqs: list[list[int]],
    k: int,
    i: int,
    m: int,
    best: tuple[int, int],
    budget: _Evals,
) -> tuple[list[list[int]], Schedule] | None:
    """The first relocation of task ``m`` (position i of AGV k) that beats ``best``."""
    base = [list(s) for s in seqs]
    del base[k][i]
    for k2 in range(len(base)):
        for pos in range(len(base[k2]) + 1):
            if k2 == k and pos == i:
                continue
            if not budget.take():
                budget.left = 0  # a cut by the wall clock ends the polish too
                return None
            trial = [list(s) for s in base]
            trial[k2].insert(pos, m)
            sc = evaluate(inst, Plan.of(trial), check=False)
            if sc.feasible and (sc.makespan, sum(t.delivered for t in sc.times)) < best:
                return trial, sc
    return None


@dataclass(frozen=True)
class _Windows:
    est_s: list[int]
    est_t: list[int]
    lst_s: list[int]
    lst_t: list[int]
    horizon: int
    infeasible: str | None


def _windows(
    inst: Instance, incumbent: Incumbent | None, arr: list[int], dd: list[int]
) -> _Windows:
    a = inst.arrays
    n = inst.n_tasks
    by_mu = sorted(range(n), key=lambda m: (a.mu[m], m))
    est_s, est_t = [0] * n, [0] * n
    for m in by_mu:
        u = a.upstream[m]
        est_s[m] = max(a.release[m], est_t[u] if u >= 0 else 0)
        est_t[m] = max(est_s[m] + a.t_p[m], arr[m]) + dd[m]
    dead = max((a.deadline[m] + a.tau[m] for m in range(n)), default=0)
    horizon = dead if incumbent is None else min(dead, incumbent.schedule.makespan)
    # a final operation ends by the horizon: its task is delivered t_final before it
    lst_t = [min(a.deadline[m] + a.tau[m], horizon - a.t_final[m]) for m in range(n)]
    lst_s = [0] * n
    for m in reversed(by_mu):
        lst_s[m] = lst_t[m] - dd[m] - a.t_p[m]
        u = a.upstream[m]
        if u >= 0:
            lst_t[u] = min(lst_t[u], lst_s[m])
    infeasible = None
    for m in range(n):
        if est_t[m] > lst_t[m] or est_s[m] > lst_s[m]:
            own = a.deadline[m] + a.tau[m]
            why = (
                f"deadline + tau is {own}"
                if est_t[m] > own
                else f"its line's later deadlines need it delivered by {lst_t[m]}"
            )
            infeasible = f"task {m} cannot be on time: earliest delivery {est_t[m]}, but {why}"
            break
    return _Windows(est_s, est_t, lst_s, lst_t, horizon, infeasible)


ARC_BLOCK = 256  # rows of the task x task arc test per numpy step (and per deadline check)


def _task_arcs(
    inst: Instance,
    w: _Windows,
    dd: list[int],
    anc: list[set[int]],
    dl: Deadline | None,
    seconds_per_arc: float,
) -> tuple[list[tuple[int, int]] | None, int]:
    """Allowed arcs ``i -> j``: j not upstream of i and ``est_t_i + c_ij + dd_j <= lst_t_j``.

    Tested in row blocks with numpy. Listing stops (``None``) when the wall cap runs out or
    the arcs so far would cost more than the work left to turn into a model
    (``seconds_per_arc`` deterministic units each, so the cut does not depend on the clock);
    the count is still returned."""
    a = inst.arrays
    n = inst.n_tasks
    pick = np.asarray(a.pickup)
    deliv = np.asarray(a.delivery)
    need = np.asarray(w.lst_t, dtype=np.int64) - np.asarray(dd, dtype=np.int64)
    est_t = np.asarray(w.est_t, dtype=np.int64)
    dist = inst.dist
    rows_i: list[np.ndarray] = []
    rows_j: list[np.ndarray] = []
    count, listing = 0, True
    for lo in range(0, n, ARC_BLOCK):
        if dl is not None and dl.remaining() <= 0:
            dl.cut("arcs")
            return None, count
        hi = min(n, lo + ARC_BLOCK)
        ok = est_t[lo:hi, None] + dist[np.ix_(deliv[lo:hi], pick)] <= need[None, :]
        for r, i in enumerate(range(lo, hi)):
            ok[r, i] = False
            for u in anc[i]:
                ok[r, u] = False
        ii, jj = np.nonzero(ok)
        count += len(ii)
        if dl is not None and count * seconds_per_arc > dl.work_left():
            listing = False
        if listing:
            rows_i.append(ii + lo)
            rows_j.append(jj)
    if not listing:
        return None, count
    if not rows_i:
        return [], 0
    ai, aj = np.concatenate(rows_i).tolist(), np.concatenate(rows_j).tolist()
    return list(zip(ai, aj, strict=True)), count


def _start_arcs(
    inst: Instance, w: _Windows, dd: list[int], s_cost: list[list[int]], s_via: list[list[int]]
) -> list[tuple[int, int]]:
    """``start_k -> j`` if the first leg fits j's window and the initial stock can serve j
    (otherwise only with a resupply point to go to)."""
    a = inst.arrays
    out = []
    for k, ag in enumerate(inst.agents):
        for j in range(inst.n_tasks):
            ok_stock = a.d_minus[j] <= ag.stock <= ag.capacity - a.d_plus[j]
            c = s_cost[k][j] if ok_stock else (s_via[k][j] if inst.n_resupply > 0 else None)
            if c is not None and c + dd[j] <= w.lst_t[j]:
                out.append((k, j))
    return out


def prepare(
    inst: Instance,
    warm: Plan | None,
    polish_evals: int = 0,
    dl: Deadline | None = None,
    seconds_per_arc: float = 0.0,
    route: int | None = None,
) -> Prep:
    """Windows, bounds, allowed arcs and the incumbent of ``inst`` (see the module docstring).
    ``route``: the route-length bound of an earlier preparation of ``inst`` (it depends on
    the instance only), so a re-preparation does not solve its LP again.

    Nothing here builds an ``n x n`` Python structure unless the arcs are listed, and the
    listing reads the clock ``dl`` every :data:`ARC_BLOCK` rows, so preparation stays within
    the limit at any size (about 1 s at 4000 tasks on the 2-core machine)."""
    a = inst.arrays
    n, k_n = inst.n_tasks, inst.n_agents
    caps = [ag.capacity for ag in inst.agents]
    incumbent, notes = _incumbent(inst, warm)
    if incumbent is not None and polish_evals > 0:
        incumbent = polish(inst, incumbent, polish_evals, dl)
    dist = inst.dist
    vc = inst.via_resupply[0]
    pick, deliv = np.asarray(a.pickup), np.asarray(a.delivery)
    starts = [inst.start_node(k) for k in range(k_n)]
    dd = dist[pick, deliv].tolist()
    s_cost_np = dist[np.ix_(np.asarray(starts), pick)]
    s_via_np = vc[np.ix_(np.asarray(starts), pick)]
    anc, desc = _lineage(inst)
    by_mu = sorted(range(n), key=lambda m: (a.mu[m], m))
    chain = [0] * n  # release and upstream only
    for m in by_mu:
        u = a.upstream[m]
        chain[m] = max(a.release[m], chain[u] if u >= 0 else 0) + a.t_p[m] + dd[m]
    arr = bounds.least_arrival(chain, anc, desc, deliv, pick, dist, s_cost_np)
    w = _windows(inst, incumbent, arr, dd)
    stations: dict[int, list[int]] = {}
    for m in range(n):
        stations.setdefault(a.pickup[m], []).append(m)
    finals = _finals(inst)
    s_cost, s_via = s_cost_np.tolist(), s_via_np.tolist()
    start_arcs = _start_arcs(inst, w, dd, s_cost, s_via)
    arcs, n_arcs = _task_arcs(inst, w, dd, anc, dl, seconds_per_arc)
    infeasible = w.infeasible
    has_pred = {j for _, j in start_arcs} | ({j for _, j in arcs} if arcs is not None else set())
    if infeasible is None and arcs is not None and len(has_pred) < n:
        j = min(set(range(n)) - has_pred)
        infeasible = f"task {j} cannot be reached by any AGV before its deadline + tau"
    extra = (vc - dist) if inst.n_resupply > 0 else np.zeros_like(dist)
    min_extra = np.maximum(0, bounds.least_in_leg(extra, deliv, pick, s_via_np - s_cost_np))
    in_leg = bounds.least_in_leg(dist, deliv, pick, s_cost_np)
    detour = None
    if inst.n_resupply > 0:
        detour = bounds.least_in_leg(vc, deliv, pick, s_via_np) - in_leg
    route_s = ROUTE_MAX_S if dl is None else min(ROUTE_MAX_S, dl.remaining())
    travel = None if incumbent is None else routes.travel(inst, incumbent.schedule)
    lb, parts = _lower_bound(inst, w, dd, stations, in_leg, detour, route_s, travel, route, dl)
    horizon = w.horizon
    if lb > horizon:
        if incumbent is None:
            infeasible = infeasible or (
                f"makespan lower bound {lb} exceeds the latest allowed "
                f"delivery (deadline + tau) {horizon}"
            )
        else:  # cannot happen with valid bounds; never hide it
            notes.append(f"model bug: lower bound {lb} above a feasible makespan {horizon}")
        lb = horizon
    return Prep(
        inst=inst,
        n=n,
        k=k_n,
        cap=max(caps),
        caps=caps,
        stock=[ag.stock for ag in inst.agents],
        dd=dd,
        s_cost=s_cost,
        s_via=s_via,
        est_s=w.est_s,
        lst_s=w.lst_s,
        est_t=w.est_t,
        lst_t=w.lst_t,
        horizon=horizon,
        lb=lb,
        lb_parts=parts,
        stations=stations,
        arcs=arcs or [],
        arcs_listed=arcs is not None,
        n_arcs=n_arcs,
        start_arcs=start_arcs,
        groups=_identical_groups(inst),
        can_resupply=inst.n_resupply > 0,
        min_extra=[int(v) for v in min_extra],
        incumbent=incumbent,
        infeasible=infeasible,
        notes=notes,
        finals=finals,
    )


# the route-length LP (models.routes) stops at its simplex iteration limit
# (models.routes.ROUTE_ITERATIONS), a deterministic budget; the wall cap is the time left, at
# most ROUTE_MAX_S: about 0.2 s on the paper preset, 1.4 s at 4000 tasks
ROUTE_MAX_S = 20.0


def _lower_bound(
    inst: Instance,
    w: _Windows,
    dd: list[int],
    stations: dict[int, list[int]],
    in_leg: np.ndarray,
    detour: np.ndarray | None,
    route_s: float = ROUTE_MAX_S,
    travel: int | None = None,
    route: int | None = None,
    dl: Deadline | None = None,
) -> tuple[int, dict[str, int]]:
    """``max(chain, station, work, route)`` of :mod:`models.bounds` and :mod:`models.routes`
    (``route`` only when its LP is solved within its iteration limit and the wall cap
    ``route_s`` (a cut is noted in ``dl``), and only if it could
    matter: it is at most ``ceil(travel / K)``, ``travel`` that of a feasible plan; or taken
    as given in ``route``)."""
    a = inst.arrays
    if inst.n_tasks == 0:
        return 0, {"chain": 0, "station": 0, "work": 0}
    tail = bounds.tails(a.mu, a.downstream, a.t_p, dd, a.t_final)
    visits = routes.least_visits(inst)
    jobs, head, proc, tails = bounds.station_jobs(
        stations, w.est_s, a.t_p, tail, _finals(inst), w.est_t, a.t_final
    )
    parts = {
        "chain": max(e + f for e, f in zip(w.est_t, a.t_final, strict=True)),
        "station": bounds.station_bound(jobs, head, proc, tails),
        "work": bounds.work_bound(dd, in_leg, inst.n_agents, detour, visits),
    }
    if route is not None:
        parts["route"] = route
    elif travel is None or math.ceil(travel / inst.n_agents) > max(parts.values()):
        rb = routes.route_bound(inst, visits, route_s, None if dl is None else dl.cut)
        if rb is not None:
            parts["route"] = rb.bound
    return max(parts.values()), parts


def _finals(inst: Instance) -> dict[int, list[int]]:
    """Station -> the tasks with a final operation there."""
    out: dict[int, list[int]] = {}
    for t in inst.tasks:
        if t.t_final:
            out.setdefault(t.delivery, []).append(t.id)
    return out


def _identical_groups(inst: Instance) -> list[list[int]]:
    """AGVs with the same start cell, stock and capacity (interchangeable), groups of >= 2."""
    by_key: dict[tuple[object, ...], list[int]] = {}
    for ag in inst.agents:
        by_key.setdefault((ag.start, ag.start_station, ag.stock, ag.capacity), []).append(ag.id)
    return [g for g in by_key.values() if len(g) > 1]


# ----------------------------------------------------------------------------- extraction
def plan_from_decisions(
    inst: Instance,
    sequences: list[list[int]],
    resupplied: set[int],
    station_orders: dict[int, list[int]],
) -> Plan:
    """A fully explicit plan: sequences, the least-detour resupply point before each task in
    ``resupplied`` and the processing order of every station."""
    a = inst.arrays
    resupply: dict[int, int] = {}
    for k, seq in enumerate(sequences):
        prev = inst.start_node(k)
        for m in seq:
            if m in resupplied:
                resupply[m] = int(a.via_point[prev][a.pickup[m]])
            prev = a.delivery[m]
    orders = {s: tuple(o) for s, o in station_orders.items() if o}
    return Plan.of(sequences, resupply=resupply, station_orders=orders)


def schedule_values(prep: Prep, sched: Schedule) -> dict[str, Any]:
    """Model-variable values of an evaluated feasible schedule (for hints and MIP starts)."""
    inst = prep.inst
    plan = sched.plan
    times = sched.times
    succ: dict[int, int] = {}
    first: dict[int, int] = {}
    for k, seq in enumerate(plan.sequences):
        if seq:
            first[k] = seq[0]
        for i, j in itertools.pairwise(seq):
            succ[i] = j
    orders = sched.station_orders(inst.n_stations, inst.arrays.pickup, inst.arrays.delivery)
    return {
        "F": [t.final_start for t in times],
        "first": first,
        "succ": succ,
        "T": [t.delivered for t in times],
        "S": [t.start_processing for t in times],
        "q": [t.stock_before for t in times],
        "r": [t.resupply >= 0 for t in times],
        "C": sched.makespan,
        "orders": orders,
        "pos": {m: i for seq in plan.sequences for i, m in enumerate(seq)},
    }


def stamp_result(res: Result, dl: Deadline) -> Result:
    """``res`` with what stopped it (``stopped_by``: "budget" or "wall_clock", then the cut
    phases in ``wall_cuts``) and the deterministic work it spent."""
    cuts = tuple(dl.cuts) or res.stats.wall_cuts
    work = round(dl.used[0], 3)
    stats = replace(res.stats, stopped_by=dl.stopped_by(), work_used=work, wall_cuts=cuts)
    return replace(res, stats=stats)


def empty_result(method: str, inst: Instance, dl: Deadline) -> Result:
    plan = Plan.of([[] for _ in range(inst.n_agents)], resupply={}, station_orders={})
    sched = evaluate(inst, plan)
    return Result(
        method=method,
        status="optimal",
        makespan=0,
        bound=0.0,
        runtime_s=dl.elapsed(),
        plan=plan,
        schedule=sched,
        stats=Statistics(extra={"n_tasks": 0}),
    )


def infeasible_result(method: str, message: str, dl: Deadline, stats: dict[str, Scalar]) -> Result:
    return Result(
        method=method,
        status="infeasible",
        makespan=None,
        bound=None,
        runtime_s=dl.elapsed(),
        stats=Statistics.of(stats),
        message=f"infeasible: {message}",
    )


def build_timeout_result(
    method: str,
    prep: Prep,
    dl: Deadline,
    message: str = "time limit reached while building the model",
    **stats: Scalar,
) -> Result:
    """The time limit ran out before the solver could search: the start plan and bound."""
    return build_result(
        method, prep, dl, None, False, None, None, {"build": "timeout", **stats}, message
    )


def too_large_result(
    method: str, p: Prep, dl: Deadline, seconds_per_arc: float, what: str = "to build"
) -> Result:
    """The model would not fit in the time left: the start plan and the a-priori bound."""
    predicted = (p.n_arcs + len(p.start_arcs)) * seconds_per_arc
    return build_result(
        method,
        p,
        dl,
        None,
        False,
        None,
        None,
        {"build": "skipped", "n_arcs": p.n_arcs, "predicted_build_s": round(predicted, 2)},
        f"model too large for the time limit ({p.n_arcs} arcs or more"
        + (f", about {predicted:.0f} s {what})" if p.arcs_listed else ")"),
    )


def build_result(
    method: str,
    prep: Prep,
    dl: Deadline,
    plan: Plan | None,
    proven_optimal: bool,
    objective: float | None,
    bound: float | None,
    stats: dict[str, Scalar],
    message: str = "",
) -> Result:
    """Evaluate the solver's plan (or fall back to the incumbent) and settle status and bound.

    The reported makespan is always the evaluator's. The bound is the best of the solver's and
    :func:`_lower_bound`'s; a plan whose makespan meets the (integral) bound is optimal.
    """
    inst = prep.inst
    notes = list(prep.notes)
    sched: Schedule | None = None
    source = "solver"
    if plan is not None:
        sched = evaluate(inst, plan)
        if not sched.feasible:
            why = "; ".join((*sched.violations, *sched.deadlock)[:2])
            stats["extraction_error"] = why
            notes.append(f"solver plan rejected by the evaluator ({why})")
            sched, plan = None, None
    if sched is not None and objective is not None:
        stats["model_objective"] = objective
        if proven_optimal and sched.makespan != round(objective):
            stats["objective_mismatch"] = True
            notes.append(f"model objective {objective:g} != evaluated makespan {sched.makespan}")
    inc = prep.incumbent
    if inc is not None and stats.get("solver_status") in ("INFEASIBLE", "infeasible"):
        notes.append("model bug: the solver reports infeasible but the incumbent is feasible")
    if inc is not None and (sched is None or inc.schedule.makespan < sched.makespan):
        plan, sched, source = inc.plan, inc.schedule, inc.source
    lb = float(prep.lb)
    if proven_optimal and objective is not None:
        lb = max(lb, math.ceil(objective - EPS))
    elif bound is not None and math.isfinite(bound):
        lb = max(lb, math.ceil(bound - EPS))
    stats.update(
        incumbent_source=source if sched is not None else "none",
        lower_bound=prep.lb,
        **{f"lb_{k}": v for k, v in prep.lb_parts.items()},
        horizon=prep.horizon,
    )
    msg = "; ".join(x for x in (message, *notes) if x)
    if sched is None or plan is None:
        return Result(
            method=method,
            status="timeout",
            makespan=None,
            bound=lb,
            runtime_s=dl.elapsed(),
            stats=Statistics.of(stats),
            message=msg or "time limit reached without a feasible plan",
        )
    if lb > sched.makespan + EPS:  # an invalid bound would be a model bug: say so, never hide it
        stats["bound_above_makespan"] = True
    status: Status = "optimal" if sched.makespan <= lb + EPS else "feasible"
    return Result(
        method=method,
        status=status,
        makespan=sched.makespan,
        bound=lb,
        runtime_s=dl.elapsed(),
        plan=plan,
        schedule=sched,
        stats=Statistics.of(stats),
        message=msg,
    )
