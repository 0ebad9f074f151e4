"""CP-SAT model (OR-Tools) of the whole problem; see docs/model.md (section 10) for the formulation.

Routes: one ``AddMultipleCircuit`` over a depot 0, one start node per AGV (forced after the
depot) and one node per task; an arc start_k -> j makes j AGV k's first task, i -> j puts j
right after i on the same AGV, i -> depot ends a route, start_k -> depot leaves k idle.
Timing, stock and resupply are linear constraints enforced by the arc literals; stations are
NoOverlap over fixed-size intervals, so the model picks the processing order.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, replace
from functools import cmp_to_key
from typing import Any

import numpy as np
from ortools.sat.python import cp_model

from instances.model import Instance
from instances.result import Result
from instances.statistics import Scalar
from models import timeidx
from models.common import (
    BuildTimeout,
    Deadline,
    Prep,
    build_result,
    build_timeout_result,
    empty_result,
    infeasible_result,
    plan_from_decisions,
    polish_budget,
    prepare,
    schedule_values,
    stamp_result,
    too_large_result,
)
from models.params import ExactParams
from models.satlimits import cut_by_wall, set_limits
from models.strengthen import solved, strengthen

METHOD = "cpsat"
USE_OCCUPANCY = False  # AGV-occupancy cumulative (see _occupancy): slower on the small set, off
# building cost per arc on the 2-core machine (measured about 2e-5 s), padded: a model whose
# arcs would take longer than the time left is not built (the call returns start plan + bound)
SECONDS_PER_ARC = 4e-5
# full-problem workers by thread count (docs/model.md, "Search"): CP-SAT's own choice for two
# workers is default_lp plus one thread of interleaved LNS, which only look for plans, so the
# bound never leaves the a-priori one on the K = 2 medium instances. objective_lb_search
# proves "C <= lb" infeasible and raises lb one step at a time (medium-s1-k2-m16: 43 -> 45 in
# 30 s, 47 in 300 s). One thread stays with the LNS workers: with two full workers on two
# threads the LNS starved (medium-s0-k2-m24 stayed at SA's 75 instead of 72).
# For K <= 2 CP-SAT first searches alone for this share of the work left, before the
# time-indexed bound: most such instances up to about 12 tasks are proven in well under a
# second there (small-s1-k2-m12: 0.4 s), where the bound's binary search took 42 s first.
PROBE_SHARE = 0.1
MIN_WORK = 0.05  # deterministic units of a search that is left almost nothing
# a matrix floor (the Bilge-Ulusoy set): CP-SAT's own portfolio (interleaved, so still
# deterministic) proves most of the set within seconds where objective_lb_search + LNS did not,
# so it searches alone for this share first
PROBE_SHARE_MATRIX = 0.6
# _lanes and _identical_lines: None = on matrix floors only (on grids they are valid too, but
# the shipped grid results were made without them; True turns them on everywhere)
LANES: bool | None = None
# a matrix floor with metric travel and no stock (pairwise_exact): the model without routes,
# AGVs as disjunctive resources only; EX64 proven in 8.4 s where the circuit model was not
# in 60 s
PAIRWISE = True
PORTFOLIO = ("objective_lb_search", "default_lp", "max_lp", "core", "quick_restart", "no_lp")


@dataclass
class _Vars:
    T: list[cp_model.IntVar]
    S: list[cp_model.IntVar]
    q: list[cp_model.IntVar]
    r: list[cp_model.IntVar | None]
    C: cp_model.IntVar
    x_start: dict[tuple[int, int], cp_model.IntVar]
    x: dict[tuple[int, int], cp_model.IntVar]
    unused: list[cp_model.IntVar]
    F: dict[int, cp_model.IntVar]  # start of each final operation (tasks with t_final > 0)
    b: list[list[cp_model.IntVar]] | None = None  # the pairwise model's AGV literals
    before: dict[tuple[int, int], Any] | None = None  # ... and its order literals (i < j)


def _final_vars(model: cp_model.CpModel, p: Prep, T: list[Any]) -> dict[int, Any]:
    """Final operations: ``F_m >= T_m``, ``F_m + t_final <= horizon``, and an interval at
    the delivery station (the station's NoOverlap is built with them, see _task_vars)."""
    tf = p.inst.arrays.t_final
    F: dict[int, Any] = {}
    for ms in p.finals.values():
        for m in ms:
            F[m] = model.new_int_var(p.est_t[m], p.horizon - tf[m], f"F{m}")
            model.add(F[m] >= T[m])
    return F


def _task_vars(
    model: cp_model.CpModel,
    p: Prep,
    F: dict[int, Any] | None = None,
    T: list[Any] | None = None,
) -> tuple[list[Any], list[Any], list[Any], list[Any]]:
    a = p.inst.arrays
    if T is None:
        T = [model.new_int_var(p.est_t[m], p.lst_t[m], f"T{m}") for m in range(p.n)]
    S = [model.new_int_var(p.est_s[m], p.lst_s[m], f"S{m}") for m in range(p.n)]
    q = [model.new_int_var(a.d_minus[m], p.cap - a.d_plus[m], f"q{m}") for m in range(p.n)]
    r: list[Any] = [model.new_bool_var(f"r{m}") if p.can_resupply else None for m in range(p.n)]
    for m in range(p.n):
        model.add(T[m] >= S[m] + a.t_p[m] + p.dd[m])
        if a.upstream[m] >= 0:
            model.add(S[m] >= T[a.upstream[m]])
        if r[m] is not None and p.uniform_cap:  # a resupply visit refills to cap - d_plus
            model.add(q[m] == p.cap - a.d_plus[m]).only_enforce_if(r[m])
    # the pickup stations in their own order first (a grid instance's model is built exactly
    # as before final operations existed), then stations with final operations only
    for s in [*p.stations, *(s for s in p.finals if s not in p.stations)]:
        ms = p.stations.get(s, [])
        ivs = [model.new_interval_var(S[m], a.t_p[m], S[m] + a.t_p[m], f"I{s}_{m}") for m in ms]
        if F is not None:
            tf = a.t_final
            for m in p.finals.get(s, []):
                ivs.append(model.new_interval_var(F[m], tf[m], F[m] + tf[m], f"IF{s}_{m}"))
        model.add_no_overlap(ivs)
    return T, S, q, r


def _agent_capacity(model: cp_model.CpModel, p: Prep, q: list[Any], r: list[Any]) -> list[Any]:
    """Mixed capacities: agent index ``a_j`` per task and ``cap_j = caps[a_j]`` (element);
    ``q_j + d_plus_j <= cap_j`` and a resupply sets ``q_j = cap_j - d_plus_j``."""
    d_plus = p.inst.arrays.d_plus
    agent = [model.new_int_var(0, p.k - 1, f"a{m}") for m in range(p.n)]
    for m in range(p.n):
        cap_m = model.new_int_var(min(p.caps), max(p.caps), f"cap{m}")
        model.add_element(agent[m], p.caps, cap_m)
        model.add(q[m] + d_plus[m] <= cap_m)
        if r[m] is not None:
            model.add(q[m] == cap_m - d_plus[m]).only_enforce_if(r[m])
    return agent


def _leg(
    model: cp_model.CpModel, lit: Any, t_j: Any, base: Any, c: int, v: int, dd: int, r_j: Any
) -> None:
    """``T_j >= base + c + dd + (v - c) r_j`` when ``lit`` (r_j = None: no resupply possible)."""
    if r_j is None:
        model.add(t_j >= base + c + dd).only_enforce_if(lit)
    else:
        model.add(t_j >= base + c + dd + (v - c) * r_j).only_enforce_if(lit)


def _build(model: cp_model.CpModel, p: Prep, dl: Deadline) -> _Vars:
    if pairwise_exact(p):
        return _build_pairwise(model, p)
    a = p.inst.arrays
    n, k_n = p.n, p.k
    T = [model.new_int_var(p.est_t[m], p.lst_t[m], f"T{m}") for m in range(p.n)]
    F = _final_vars(model, p, T)
    T, S, q, r = _task_vars(model, p, F, T)
    agent = None if p.uniform_cap else _agent_capacity(model, p, q, r)
    C = model.new_int_var(p.lb, p.horizon, "C")
    for m in range(n):
        model.add(T[m] <= C)
    for m, f_m in F.items():
        model.add(f_m + a.t_final[m] <= C)
    arcs: list[tuple[int, int, Any]] = []
    node = lambda m: 1 + k_n + m  # noqa: E731
    unused = []
    for k in range(k_n):
        arcs.append((0, 1 + k, model.new_constant(1)))
        u = model.new_bool_var(f"idle{k}")
        unused.append(u)
        arcs.append((1 + k, 0, u))
    x_start: dict[tuple[int, int], Any] = {}
    for k, j in p.start_arcs:
        lit = model.new_bool_var(f"xs{k}_{j}")
        x_start[k, j] = lit
        arcs.append((1 + k, node(j), lit))
        if agent is not None:
            model.add(agent[j] == k).only_enforce_if(lit)
        _leg(model, lit, T[j], 0, p.s_cost[k][j], p.s_via[k][j], p.dd[j], r[j])
        if a.d_minus[j] <= p.stock[k] <= p.cap - a.d_plus[j]:
            enf = [lit] if r[j] is None else [lit, r[j].Not()]
            model.add(q[j] == p.stock[k]).only_enforce_if(enf)
        else:
            assert r[j] is not None  # prepare() keeps such an arc only with resupply points
            model.add_implication(lit, r[j])
    x: dict[tuple[int, int], Any] = {}
    for idx, (i, j) in enumerate(p.arcs):
        if idx % 256 == 0:
            dl.check()
        lit = model.new_bool_var(f"x{i}_{j}")
        x[i, j] = lit
        arcs.append((node(i), node(j), lit))
        if agent is not None:
            model.add(agent[j] == agent[i]).only_enforce_if(lit)
        _leg(model, lit, T[j], T[i], p.cost[i][j], p.via[i][j], p.dd[j], r[j])
        enf = [lit] if r[j] is None else [lit, r[j].Not()]
        model.add(q[j] == q[i] - a.d_minus[i]).only_enforce_if(enf)
    for m in range(n):
        arcs.append((node(m), 0, model.new_bool_var(f"end{m}")))
    model.add_multiple_circuit(arcs)
    _redundant(model, p, C, x_start, x, r, unused)
    if USE_OCCUPANCY:
        _occupancy(model, p, T, x_start, x)
    if LANES is True or (LANES is None and p.inst.is_matrix):
        _lanes(model, p, T, x_start, x)
        _identical_lines(model, p, T)
    return _Vars(T, S, q, r, C, x_start, x, unused, F)


def _identical_lines(model: cp_model.CpModel, p: Prep, T: list[Any]) -> None:
    """Symmetry between identical lines (same batch and the same tasks, field by field):
    swapping two of them maps every schedule onto one of the same makespan, so the earlier
    line may be the one whose first task is delivered first."""
    inst = p.inst

    def sig(li: int) -> tuple[object, ...]:
        ln = inst.lines[li]
        fields = ("pickup", "delivery", "t_p", "d_plus", "d_minus", "deadline", "tau", "t_final")
        return (ln.batch, tuple(tuple(getattr(inst.tasks[m], f) for f in fields) for m in ln.tasks))

    groups: dict[tuple[object, ...], list[int]] = {}
    for ln in inst.lines:
        groups.setdefault(sig(ln.id), []).append(ln.id)
    for ids in groups.values():
        for a, b in itertools.pairwise(ids):
            model.add(T[inst.lines[a].tasks[0]] <= T[inst.lines[b].tasks[0]])


def _closure(p: Prep) -> np.ndarray:
    """Shortest paths over the node distances (Floyd-Warshall): what any chain of legs from
    a to b costs at least. Equal to the distances on a metric floor (the BU layouts); grid
    node distances, minima over access cells, need not obey the triangle inequality."""
    d = np.array(p.inst.dist, dtype=np.int64)
    for c in range(d.shape[0]):
        d = np.minimum(d, d[:, c : c + 1] + d[c : c + 1, :])
    return d


def _pairwise(
    model: cp_model.CpModel, p: Prep, T: list[Any], cost: list[list[int]]
) -> tuple[list[list[Any]], dict[tuple[int, int], tuple[Any, Any]]]:
    """The AGVs as disjunctive resources: ``b[j][k]`` (AGV k serves j, one per task), per AGV
    a NoOverlap of the loaded legs ``[T_j - dd_j, T_j)``, and for each pair of tasks on one
    AGV (``same``) either order (``before``) with ``cost`` (task i's delivery to task j's
    pickup) in between: ``T_j - dd_j >= T_i + cost[i][j]`` or the other way round."""
    n, k_n = p.n, p.k
    b = [[model.new_bool_var(f"b{j}_{k}") for k in range(k_n)] for j in range(n)]
    for j in range(n):
        model.add_exactly_one(b[j])
    for k in range(k_n):
        model.add_no_overlap(
            [
                model.new_optional_fixed_size_interval_var(
                    T[j] - p.dd[j], p.dd[j], b[j][k], f"L{j}_{k}"
                )
                for j in range(n)
            ]
        )
    pairs: dict[tuple[int, int], tuple[Any, Any]] = {}
    for i, j in itertools.combinations(range(n), 2):
        same = model.new_bool_var(f"same{i}_{j}")
        for k in range(k_n):  # same == OR_k (b_ik and b_jk)
            model.add_bool_or([b[i][k].Not(), b[j][k].Not(), same])
            model.add_implication(same, b[j][k]).only_enforce_if(b[i][k])
        before = model.new_bool_var(f"before{i}_{j}")
        model.add(T[j] - p.dd[j] >= T[i] + cost[i][j]).only_enforce_if([same, before])
        model.add(T[i] - p.dd[i] >= T[j] + cost[j][i]).only_enforce_if([same, before.Not()])
        pairs[i, j] = (same, before)
    return b, pairs


def _lanes(
    model: cp_model.CpModel,
    p: Prep,
    T: list[Any],
    x_start: dict[tuple[int, int], Any],
    x: dict[tuple[int, int], Any],
) -> None:
    """:func:`_pairwise` on top of the circuit, linked to its arcs (AGV k for k's first
    task, the same AGV and order along an arc). Whatever an AGV does between two of its
    tasks is a chain of legs, and no chain is shorter than the shortest path, so the costs
    are :func:`_closure`'s."""
    cost = _closure(p)[np.ix_(p.inst.arrays.delivery, p.inst.arrays.pickup)].tolist()
    b, pairs = _pairwise(model, p, T, cost)
    for (k, j), lit in x_start.items():
        model.add_implication(lit, b[j][k])
    for (i, j), (same, before) in pairs.items():
        for a_, b_, want in ((i, j, True), (j, i, False)):
            lit = x.get((a_, b_))
            if lit is not None:
                model.add_implication(lit, same)
                model.add_implication(lit, before if want else before.Not())
    for (i, j), lit in x.items():
        for k in range(p.k):
            model.add(b[i][k] == b[j][k]).only_enforce_if(lit)


def pairwise_exact(p: Prep) -> bool:
    """Whether :func:`_build_pairwise` is an exact model of ``p``: a matrix floor with metric
    travel times (then an AGV's legs between consecutive tasks are the direct ones, and the
    pairwise constraints with the direct legs are exactly the evaluator's), no resupply
    points and no stock to track (every ``d_plus``, ``d_minus`` 0)."""
    a = p.inst.arrays
    return (
        PAIRWISE
        and p.inst.is_matrix
        and p.inst.n_resupply == 0
        and not any(a.d_plus)
        and not any(a.d_minus)
        and bool((_closure(p) == np.asarray(p.inst.dist)).all())
    )


def _build_pairwise(model: cp_model.CpModel, p: Prep) -> _Vars:
    """The model without routes (see :func:`pairwise_exact`): the AGVs' sequences are their
    tasks in the order of departure. First legs ``b[j][k] => T_j - dd_j >= s_kj``; identical
    AGVs: task 0 goes to the first of its group when the whole fleet is one group."""
    a = p.inst.arrays
    T = [model.new_int_var(p.est_t[m], p.lst_t[m], f"T{m}") for m in range(p.n)]
    F = _final_vars(model, p, T)
    T, S, q, r = _task_vars(model, p, F, T)
    C = model.new_int_var(p.lb, p.horizon, "C")
    for m in range(p.n):
        model.add(T[m] <= C)
    for m, f_m in F.items():
        model.add(f_m + a.t_final[m] <= C)
    cost = np.asarray(p.inst.dist)[np.ix_(a.delivery, a.pickup)].tolist()
    b, pairs = _pairwise(model, p, T, cost)
    for j in range(p.n):
        for k in range(p.k):
            model.add(T[j] - p.dd[j] >= p.s_cost[k][j]).only_enforce_if(b[j][k])
    if p.n and len(p.groups) == 1 and len(p.groups[0]) == p.k:
        model.add(b[0][p.groups[0][0]] == 1)
    _identical_lines(model, p, T)
    return _Vars(T, S, q, r, C, {}, {}, [], F, b, {ij: bf for ij, (_, bf) in pairs.items()})


def _occupancy(
    model: cp_model.CpModel,
    p: Prep,
    T: list[Any],
    x_start: dict[tuple[int, int], Any],
    x: dict[tuple[int, int], Any],
) -> None:
    """AGV occupancy: task j holds its AGV over ``[P_j, T_j)``, ``P_j`` = the predecessor's
    delivery (0 for a first task). One AGV's intervals are disjoint, so at most K overlap:
    ``Cumulative(demand 1, capacity K)``; ``T_j - P_j >= dd_j + min incoming leg``."""
    min_in = [p.horizon] * p.n
    for k, j in x_start:
        min_in[j] = min(min_in[j], p.s_cost[k][j])
    for i, j in x:
        min_in[j] = min(min_in[j], p.cost[i][j])
    ivs = []
    pred = []
    for j in range(p.n):
        lo = min(p.dd[j] + min_in[j], p.lst_t[j])
        pj = model.new_int_var(0, p.lst_t[j] - lo, f"P{j}")
        size = model.new_int_var(lo, p.lst_t[j], f"hold{j}")
        ivs.append(model.new_interval_var(pj, size, T[j], f"H{j}"))
        pred.append(pj)
    for (_, j), lit in x_start.items():
        model.add(pred[j] == 0).only_enforce_if(lit)
    for (i, j), lit in x.items():
        model.add(pred[j] == T[i]).only_enforce_if(lit)
    model.add_cumulative(ivs, [1] * p.n, p.k)


def _redundant(
    model: cp_model.CpModel,
    p: Prep,
    C: Any,
    x_start: dict[tuple[int, int], Any],
    x: dict[tuple[int, int], Any],
    r: list[Any],
    unused: list[Any],
) -> None:
    """Total route length <= K * C, and symmetry breaking between identical AGVs."""
    work = [p.s_cost[k][j] * lit for (k, j), lit in x_start.items()]
    work += [p.cost[i][j] * lit for (i, j), lit in x.items()]
    work += [p.min_extra[m] * r[m] for m in range(p.n) if r[m] is not None and p.min_extra[m]]
    model.add(p.k * C >= sum(work) + sum(p.dd))
    for group in p.groups:
        for k1, k2 in itertools.pairwise(group):
            # idle AGVs last; otherwise the first tasks increase along the group
            model.add_implication(unused[k1], unused[k2])
            f1 = sum((j + 1) * lit for (k, j), lit in x_start.items() if k == k1)
            f2 = sum((j + 1) * lit for (k, j), lit in x_start.items() if k == k2)
            model.add(f1 < f2).only_enforce_if(unused[k2].Not())


def _hint(model: cp_model.CpModel, p: Prep, v: _Vars) -> None:
    if p.incumbent is None:
        return
    h = schedule_values(p, p.incumbent.schedule)
    for m in range(p.n):
        model.add_hint(v.T[m], h["T"][m])
        model.add_hint(v.S[m], h["S"][m])
        model.add_hint(v.q[m], h["q"][m])
        r_m = v.r[m]
        if r_m is not None:
            model.add_hint(r_m, int(h["r"][m]))
    model.add_hint(v.C, h["C"])
    for m, f_m in v.F.items():
        model.add_hint(f_m, h["F"][m])
    for (k, j), lit in v.x_start.items():
        model.add_hint(lit, int(h["first"].get(k) == j))
    for (i, j), lit in v.x.items():
        model.add_hint(lit, int(h["succ"].get(i) == j))
    for k, u in enumerate(v.unused):
        model.add_hint(u, int(k not in h["first"]))
    if v.b is not None:
        owner = p.incumbent.plan.agent_of()
        for j, row in enumerate(v.b):
            for k, lit in enumerate(row):
                model.add_hint(lit, int(owner.get(j) == k))


def _sequences(solver: cp_model.CpSolver, p: Prep, v: _Vars) -> list[list[int]]:
    """Each AGV's tasks: along the circuit's arcs, or (pairwise model) by departure."""
    if v.b is not None and v.before is not None:
        dep = [solver.value(v.T[m]) - p.dd[m] for m in range(p.n)]
        before = {ij: solver.boolean_value(lit) for ij, lit in v.before.items()}

        def cmp(i: int, j: int) -> int:  # by departure; a tie (zero legs) by the model's order
            if dep[i] != dep[j]:
                return -1 if dep[i] < dep[j] else 1
            first = before[min(i, j), max(i, j)]
            return -1 if first == (i < j) else 1

        return [
            sorted((m for m in range(p.n) if solver.boolean_value(v.b[m][k])), key=cmp_to_key(cmp))
            for k in range(p.k)
        ]
    succ = {i: j for (i, j), lit in v.x.items() if solver.boolean_value(lit)}
    seqs: list[list[int]] = []
    for k in range(p.k):
        first = [j for (kk, j), lit in v.x_start.items() if kk == k and solver.boolean_value(lit)]
        seq = []
        cur = first[0] if first else None
        while cur is not None:
            seq.append(cur)
            cur = succ.get(cur)
        seqs.append(seq)
    return seqs


def _extract(solver: cp_model.CpSolver, p: Prep, v: _Vars) -> Any:
    seqs = _sequences(solver, p, v)
    resupplied = {m for m, r in enumerate(v.r) if r is not None and solver.boolean_value(r)}
    t_p, tf = p.inst.arrays.t_p, p.inst.arrays.t_final
    jobs: dict[int, list[tuple[int, int, int, int]]] = {}
    for s, ms in p.stations.items():  # sorted as Schedule.station_orders does
        jobs[s] = [(solver.value(v.S[m]), solver.value(v.S[m]) + t_p[m], 0, m) for m in ms]
    for s, ms in p.finals.items():
        f = [solver.value(v.F[m]) for m in ms]
        jobs.setdefault(s, []).extend(
            (f_m, f_m + tf[m], 1, m) for f_m, m in zip(f, ms, strict=True)
        )
    orders = {s: [j[-1] for j in sorted(js)] for s, js in jobs.items()}
    return plan_from_decisions(p.inst, seqs, resupplied, orders)


def _portfolio(prm: Any, threads: int) -> None:
    """``threads`` workers: one alone is CP-SAT's default; from two on, the first
    ``threads - 1`` of :data:`PORTFOLIO` as full-problem workers and one thread of LNS, run
    interleaved (:mod:`models.satlimits`: the only deterministic multi-worker mode)."""
    if threads < 2:
        return
    full = PORTFOLIO[: threads - 1]
    for name in full:
        prm.subsolvers.append(name)
    prm.num_full_subsolvers = len(full)


def solve_cpsat(inst: Instance, params: ExactParams) -> Result:
    """Minimise the makespan with CP-SAT within ``params.work`` deterministic units for the
    whole call, capped at ``params.time_limit`` wall-clock seconds (docs/model.md, "Budgets");
    ``stats["stopped_by"]`` is "wall_clock" when the cap cut any phase."""
    dl = Deadline.start(params.time_limit, params.work)
    return stamp_result(_solve(inst, params, dl), dl)


def _solve(inst: Instance, params: ExactParams, dl: Deadline) -> Result:
    if inst.n_tasks == 0:
        return empty_result(METHOD, inst, dl)
    p = prepare(inst, params.warm_start, polish_budget(params.work), dl, SECONDS_PER_ARC)
    if p.infeasible is not None:
        return infeasible_result(METHOD, p.infeasible, dl, {"proof": "time windows"})
    p, extra = strengthen(p, params, dl, SECONDS_PER_ARC)
    # the pairwise model proves the BU instances by search (EX41: 44 s of a 60 s limit), so
    # it gets all the time; the time-indexed bound would take 70% of it
    if (
        not solved(p)
        and p.arcs_listed
        and params.time_share > 0
        and not pairwise_exact(p)
        and timeidx.applies(p)
    ):
        share = PROBE_SHARE_MATRIX if p.inst.is_matrix else PROBE_SHARE
        probe = _search(p, params, dl, share * dl.work_left(), dict(extra))
        if probe.status in ("optimal", "infeasible"):
            return probe
        if probe.schedule is not None:  # the evaluator's schedule of the probe's plan
            p = timeidx.adopt(p, probe.schedule, dl, SECONDS_PER_ARC, "probe")
        if probe.bound is not None and probe.bound > p.lb:
            p = replace(p, lb=min(int(probe.bound), p.horizon))
        p, ti = timeidx.tighten(p, params.time_share * dl.work_left(), dl, SECONDS_PER_ARC)
        extra.update(ti, probe_wall_s=round(probe.runtime_s, 3))
    if solved(p):
        return build_result(
            METHOD, p, dl, None, False, None, None, {"build": "not needed", **extra}
        )
    if not p.arcs_listed:
        return too_large_result(METHOD, p, dl, SECONDS_PER_ARC)
    return _search(p, params, dl, dl.work_left(), extra)


def _search(
    p: Prep, params: ExactParams, dl: Deadline, work: float, extra: dict[str, Scalar]
) -> Result:
    """Build the model, search it for ``work`` deterministic units from the incumbent (the
    wall cap of ``dl`` only caps it), and settle the result."""
    model = cp_model.CpModel()
    try:
        v = _build(model, p, dl)
    except BuildTimeout:
        return build_timeout_result(METHOD, p, dl)
    _hint(model, p, v)
    model.minimize(v.C)
    solver = cp_model.CpSolver()
    prm = solver.parameters
    set_limits(prm, params.threads, max(MIN_WORK, work), dl.remaining())
    if not p.inst.is_matrix:  # matrix floors: CP-SAT's own portfolio (PROBE_SHARE_MATRIX)
        _portfolio(prm, params.threads)
    prm.log_search_progress = params.log
    prm.log_to_stdout = params.log
    status = solver.solve(model)
    dl.charge(solver.deterministic_time)
    if cut_by_wall(solver, status, prm.max_deterministic_time):
        dl.cut("search")
    stats: dict[str, Scalar] = {
        "solver_status": solver.status_name(status),
        "branches": solver.num_branches,
        "conflicts": solver.num_conflicts,
        "solver_wall_s": solver.wall_time,
        "n_arcs": len(v.x) + len(v.x_start),
        "threads": params.threads,
        **extra,
    }
    if p.incumbent is None and status == cp_model.INFEASIBLE:
        return infeasible_result(
            METHOD,
            "CP-SAT proved that no plan meets every deadline + tau and stock limit",
            dl,
            stats,
        )
    if status in (cp_model.OPTIMAL, cp_model.FEASIBLE):
        plan = _extract(solver, p, v)
        return build_result(
            METHOD,
            p,
            dl,
            plan,
            status == cp_model.OPTIMAL,
            solver.objective_value,
            solver.best_objective_bound,
            stats,
        )
    if status == cp_model.MODEL_INVALID:
        raise RuntimeError(f"CP-SAT model invalid: {model.validate()}")
    return build_result(METHOD, p, dl, None, False, None, solver.best_objective_bound, stats)
