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
from dataclasses import dataclass, field
from typing import Any

from instances.evaluate import evaluate
from instances.greedy import greedy_plan
from instances.model import Instance
from instances.plan import Plan, Schedule
from instances.result import Result, Status

EPS = 1e-6


class BuildTimeout(Exception):
    """The model could not be built within the time limit."""


@dataclass(frozen=True)
class Deadline:
    """A wall-clock budget that starts when the call starts."""

    t0: float
    limit: float

    @classmethod
    def start(cls, limit: float) -> Deadline:
        return cls(time.perf_counter(), limit)

    def elapsed(self) -> float:
        return time.perf_counter() - self.t0

    def remaining(self) -> float:
        return self.limit - self.elapsed()

    def check(self) -> None:
        if self.remaining() <= 0:
            raise BuildTimeout


@dataclass(frozen=True)
class Incumbent:
    plan: Plan
    schedule: Schedule
    source: str  # "warm_start" or "greedy"


@dataclass
class Prep:
    """Instance data and derived windows, bounds and allowed arcs for the exact models."""

    inst: Instance
    n: int
    k: int
    cap: int  # the largest capacity (the only one when the fleet is uniform)
    caps: list[int]
    stock: list[int]
    dd: list[int]
    cost: list[list[int]]
    via: list[list[int]]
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
    start_arcs: list[tuple[int, int]]
    groups: list[list[int]]
    can_resupply: bool
    min_extra: list[int]
    incumbent: Incumbent | None
    infeasible: str | None = None
    notes: list[str] = field(default_factory=list)

    @property
    def uniform_cap(self) -> bool:
        return len(set(self.caps)) == 1


def _ancestors(inst: Instance) -> list[set[int]]:
    up = inst.arrays.upstream
    out: list[set[int]] = []
    for m in range(inst.n_tasks):
        anc: set[int] = set()
        u = up[m]
        while u >= 0:
            anc.add(u)
            u = up[u]
        out.append(anc)
    return out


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


def polish_budget(time_limit: float) -> float:
    """Seconds of incumbent polishing: 5% of the limit, at most one second."""
    return min(0.05 * time_limit, 1.0)


def polish(inst: Instance, inc: Incumbent, budget_s: float) -> Incumbent:
    """First-improvement relocation of single tasks (evaluator-timed) on the incumbent.

    A cheap primal step only: a better incumbent gives a smaller horizon ``H``, hence tighter
    windows, fewer arcs and smaller big-Ms. Key: (makespan, sum of delivery times).
    """
    stop = time.perf_counter() + budget_s
    seqs = [list(s) for s in inc.plan.sequences]
    sched = inc.schedule

    def key(sc: Schedule) -> tuple[int, int]:
        return sc.makespan, sum(t.delivered for t in sc.times)

    best = key(sched)
    improved = True
    while improved and time.perf_counter() < stop:
        improved = False
        moves = [(k, i, m) for k, seq in enumerate(seqs) for i, m in enumerate(seq)]
        for k, i, m in moves:
            if time.perf_counter() >= stop:
                break
            found = _best_insertion(inst, seqs, k, i, m, best)
            if found is not None:  # restart from the new plan
                seqs, sched = found
                best, improved = key(sched), True
                break
    if sched is inc.schedule:
        return inc
    return Incumbent(sched.plan, sched, inc.source + "+polish")


def _best_insertion(
    inst: Instance, seqs: list[list[int]], k: int, i: int, m: int, best: tuple[int, int]
) -> tuple[list[list[int]], Schedule] | None:
    """The first relocation of task ``m`` (position i of AGV k) that beats ``best``."""
    base = [list(s) for s in seqs]
    del base[k][i]
    for k2 in range(len(base)):
        for pos in range(len(base[k2]) + 1):
            if k2 == k and pos == i:
                continue
            trial = [list(s) for s in base]
            trial[k2].insert(pos, m)
            sc = evaluate(inst, Plan.of(trial), check=False)
            if sc.feasible and (sc.makespan, sum(t.delivered for t in sc.times)) < best:
                return trial, sc
    return None


def prepare(inst: Instance, warm: Plan | None, polish_s: float = 0.0) -> Prep:
    """Windows, bounds, allowed arcs and the incumbent of ``inst`` (see the module docstring)."""
    a = inst.arrays
    n, k_n = inst.n_tasks, inst.n_agents
    caps = [ag.capacity for ag in inst.agents]
    cap = max(caps)
    incumbent, notes = _incumbent(inst, warm)
    if incumbent is not None and polish_s > 0:
        incumbent = polish(inst, incumbent, polish_s)
    dist, vc = a.dist, a.via_cost
    dd = [dist[a.pickup[m]][a.delivery[m]] for m in range(n)]
    cost = [[dist[a.delivery[i]][a.pickup[j]] for j in range(n)] for i in range(n)]
    via = [[vc[a.delivery[i]][a.pickup[j]] for j in range(n)] for i in range(n)]
    starts = [inst.start_node(k) for k in range(k_n)]
    s_cost = [[dist[s][a.pickup[j]] for j in range(n)] for s in starts]
    s_via = [[vc[s][a.pickup[j]] for j in range(n)] for s in starts]
    anc = _ancestors(inst)
    by_mu = sorted(range(n), key=lambda m: (a.mu[m], m))

    # chain bounds (release and upstream only), then the arrival bound over all predecessors
    chain = [0] * n
    for m in by_mu:
        u = a.upstream[m]
        chain[m] = max(a.release[m], chain[u] if u >= 0 else 0) + a.t_p[m] + dd[m]
    arr = []
    for j in range(n):
        best = min(s_cost[k][j] for k in range(k_n))
        for i in range(n):
            if i != j and j not in anc[i]:
                best = min(best, chain[i] + cost[i][j])
        arr.append(best)
    est_s, est_t = [0] * n, [0] * n
    for m in by_mu:
        u = a.upstream[m]
        est_s[m] = max(a.release[m], est_t[u] if u >= 0 else 0)
        est_t[m] = max(est_s[m] + a.t_p[m], arr[m]) + dd[m]

    dead = max((a.deadline[m] + a.tau[m] for m in range(n)), default=0)
    horizon = dead if incumbent is None else min(dead, incumbent.schedule.makespan)
    lst_t = [min(a.deadline[m] + a.tau[m], horizon) for m in range(n)]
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

    stations: dict[int, list[int]] = {}
    for m in range(n):
        stations.setdefault(a.pickup[m], []).append(m)

    can_resupply = inst.n_resupply > 0
    stock = [ag.stock for ag in inst.agents]
    arcs = [
        (i, j)
        for i in range(n)
        for j in range(n)
        if i != j and j not in anc[i] and est_t[i] + cost[i][j] + dd[j] <= lst_t[j]
    ]
    start_arcs = []
    for k in range(k_n):
        for j in range(n):
            ok_stock = a.d_minus[j] <= stock[k] <= caps[k] - a.d_plus[j]
            c = s_cost[k][j] if ok_stock else (s_via[k][j] if can_resupply else None)
            if c is not None and c + dd[j] <= lst_t[j]:
                start_arcs.append((k, j))
    has_pred = {j for _, j in arcs} | {j for _, j in start_arcs}
    if infeasible is None and len(has_pred) < n:
        j = min(set(range(n)) - has_pred)
        infeasible = f"task {j} cannot be reached by any AGV before its deadline + tau"
    min_extra = []
    for j in range(n):
        ext = [s_via[k][j] - s_cost[k][j] for k in range(k_n)]
        ext += [via[i][j] - cost[i][j] for i in range(n) if i != j]
        min_extra.append(max(0, min(ext)))

    lb, parts = _lower_bound(inst, est_s, est_t, dd, cost, s_cost, stations, arr)
    if lb > horizon:
        if incumbent is None:
            infeasible = infeasible or (
                f"makespan lower bound {lb} exceeds the latest allowed "
                f"delivery (deadline + tau) {horizon}"
            )
        else:  # cannot happen with valid bounds; never hide it
            notes.append(f"model bug: lower bound {lb} above a feasible makespan {horizon}")
        lb = horizon
    groups = _identical_groups(inst)
    return Prep(
        inst=inst,
        n=n,
        k=k_n,
        cap=cap,
        caps=caps,
        stock=stock,
        dd=dd,
        cost=cost,
        via=via,
        s_cost=s_cost,
        s_via=s_via,
        est_s=est_s,
        lst_s=lst_s,
        est_t=est_t,
        lst_t=lst_t,
        horizon=horizon,
        lb=lb,
        lb_parts=parts,
        stations=stations,
        arcs=arcs,
        start_arcs=start_arcs,
        groups=groups,
        can_resupply=can_resupply,
        min_extra=min_extra,
        incumbent=incumbent,
        infeasible=infeasible,
        notes=notes,
    )


def _lower_bound(
    inst: Instance,
    est_s: list[int],
    est_t: list[int],
    dd: list[int],
    cost: list[list[int]],
    s_cost: list[list[int]],
    stations: dict[int, list[int]],
    arr: list[int],
) -> tuple[int, dict[str, int]]:
    """Makespan lower bounds.

    * chain:   ``max_m est_t[m]`` (release, upstream chain, first leg);
    * station: for every subset ``J`` of a station's tasks with ``est_s >= r`` and
      ``tail >= q``: ``r + sum_{m in J} t_p[m] + q``, with
      ``tail[m] = dd[m] + sum_{u downstream of m} (t_p[u] + dd[u])``: the last job of J
      ends no earlier than ``r + load``, and its product still has to go down its line;
    * work:    ``ceil(sum_m (dd[m] + in[m]) / K)`` with ``in[m]`` the shortest leg into
      ``pickup_m`` from any start or delivery: the AGVs' routes together are that long.
    """
    a = inst.arrays
    n, k_n = inst.n_tasks, inst.n_agents
    if n == 0:
        return 0, {"chain": 0, "station": 0, "work": 0}
    tail = [0] * n
    for m in sorted(range(n), key=lambda m: -a.mu[m]):
        d = a.downstream[m]
        tail[m] = dd[m] + (a.t_p[d] + tail[d] if d >= 0 else 0)
    chain = max(est_t)
    station = max(_one_machine(ms, est_s, a.t_p, tail) for ms in stations.values())
    work_sum = 0
    for j in range(n):
        legs = [s_cost[k][j] for k in range(k_n)] + [cost[i][j] for i in range(n) if i != j]
        work_sum += dd[j] + min(legs)
    work = math.ceil(work_sum / k_n)
    parts = {"chain": chain, "station": station, "work": work}
    return max(parts.values()), parts


def _one_machine(ms: list[int], head: list[int], t_p: list[int], tail: list[int]) -> int:
    """One-machine bound with heads and tails over every threshold pair:
    ``max_{r, q} r + sum_{j: head_j >= r, tail_j >= q} t_p[j] + q``."""
    best = 0
    for r in {head[j] for j in ms}:
        for q in {tail[j] for j in ms}:
            load = sum(t_p[j] for j in ms if head[j] >= r and tail[j] >= q)
            if load:
                best = max(best, r + load + q)
    return best


def _identical_groups(inst: Instance) -> list[list[int]]:
    """AGVs with the same start cell, stock and capacity (interchangeable), groups of >= 2."""
    by_key: dict[tuple[object, ...], list[int]] = {}
    for ag in inst.agents:
        by_key.setdefault((ag.start, ag.stock, ag.capacity), []).append(ag.id)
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
    orders = sched.station_orders(inst.n_stations, inst.arrays.pickup)
    return {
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
        stats={"n_tasks": 0},
    )


def infeasible_result(method: str, message: str, dl: Deadline, stats: dict[str, Any]) -> Result:
    return Result(
        method=method,
        status="infeasible",
        makespan=None,
        bound=None,
        runtime_s=dl.elapsed(),
        stats=stats,
        message=f"infeasible: {message}",
    )


def build_timeout_result(
    method: str,
    prep: Prep,
    dl: Deadline,
    message: str = "time limit reached while building the model",
    **stats: Any,
) -> Result:
    """The time limit ran out before the solver could search: the start plan and bound."""
    return build_result(
        method, prep, dl, None, False, None, None, {"build": "timeout", **stats}, message
    )


def build_result(
    method: str,
    prep: Prep,
    dl: Deadline,
    plan: Plan | None,
    proven_optimal: bool,
    objective: float | None,
    bound: float | None,
    stats: dict[str, Any],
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
            stats=stats,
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
        stats=stats,
        message=msg,
    )
