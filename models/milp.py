"""MILP model (Pyomo, solved by HiGHS through ``appsi_highs``); see docs/model.md (section 10).

Arc variables: ``xs[k,j]`` (j is AGV k's first task) and ``x[i,j]`` (j right after i on the
same AGV); each task has one predecessor and at most one successor, each AGV at most one
first task. Big-M timing uses per-constraint constants from the time windows of
:func:`models.common.prepare`, never one large constant. ``appsi_highs`` is used because it
is the Pyomo HiGHS interface that passes a MIP start (``config.warmstart``) to HiGHS.
"""

from __future__ import annotations

import itertools
import math
from typing import Any

import pyomo.environ as pyo
from pyomo.contrib.appsi.base import TerminationCondition
from pyomo.contrib.appsi.solvers import Highs

from instances.model import Instance
from instances.result import Result
from instances.statistics import Scalar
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
from models.highs_threads import use_threads
from models.params import ExactParams

METHOD = "milp"
# appsi's set_instance (Pyomo -> HiGHS) takes about twice as long as building the Pyomo model
TRANSFER_FACTOR = 2.5
# measured Pyomo build cost per arc on the 2-core reference machine (about 1e-4 s), padded
SECONDS_PER_ARC = 1.5e-4
# HiGHS' deterministic budget per work unit of the call: simplex iterations (over all nodes)
# and branch-and-bound nodes, about a second's worth each on the 2-core reference machine
# (small-s1-k2-m12: 140k iterations, 7.3k nodes in 19 s under load 6)
ITERATIONS_PER_WORK = 20_000
NODES_PER_WORK = 1_000


def _bigm(value: float) -> float:
    return max(0.0, float(value))


def _variables(m: pyo.ConcreteModel, p: Prep) -> None:
    a = p.inst.arrays
    n = p.n
    m.N = pyo.RangeSet(0, n - 1)
    m.T = pyo.Var(m.N, bounds=lambda _, j: (p.est_t[j], p.lst_t[j]))
    m.S = pyo.Var(m.N, bounds=lambda _, j: (p.est_s[j], p.lst_s[j]))
    m.q = pyo.Var(m.N, bounds=lambda _, j: (a.d_minus[j], p.cap - a.d_plus[j]))
    m.r = pyo.Var(m.N, domain=pyo.Binary)
    if not p.can_resupply:
        for j in range(n):
            m.r[j].fix(0)
    m.C = pyo.Var(bounds=(p.lb, p.horizon))
    m.A = pyo.Set(initialize=p.arcs, dimen=2)
    m.AS = pyo.Set(initialize=p.start_arcs, dimen=2)
    m.x = pyo.Var(m.A, domain=pyo.Binary)
    m.xs = pyo.Var(m.AS, domain=pyo.Binary)
    m.NF = pyo.Set(initialize=sorted(m_ for ms in p.finals.values() for m_ in ms))
    m.F = pyo.Var(m.NF, bounds=lambda _, j: (p.est_t[j], p.horizon - a.t_final[j]))
    pairs = [(i, j) for ks in _jobs(p).values() for i, j in itertools.combinations(sorted(ks), 2)]
    m.P = pyo.Set(initialize=pairs, dimen=2)
    m.o = pyo.Var(m.P, domain=pyo.Binary)  # o[i,j] = 1: job i before job j at their station
    zero = [(i, j) for i, j in p.arcs if p.cost[i][j] + p.dd[j] == 0]
    m.Z = pyo.Set(initialize=zero, dimen=2)
    m.u = pyo.Var(m.N, bounds=(0, max(0, n - 1)))  # positions, only against zero-length cycles


def _jobs(p: Prep) -> dict[int, list[int]]:
    """Job keys per station: task m's processing at its pickup is m, its final operation at
    the delivery station ``n + m``."""
    jobs = {s: list(ms) for s, ms in p.stations.items()}
    for s, ms in p.finals.items():
        jobs.setdefault(s, []).extend(p.n + j for j in ms)
    return jobs


def _job(m: pyo.ConcreteModel, p: Prep, key: int) -> tuple[Any, int, int, int]:
    """``(start variable, length, earliest start, latest start)`` of job ``key``."""
    a = p.inst.arrays
    if key < p.n:
        return m.S[key], a.t_p[key], p.est_s[key], p.lst_s[key]
    j = key - p.n
    return m.F[j], a.t_final[j], p.est_t[j], p.horizon - a.t_final[j]


def _routing(m: pyo.ConcreteModel, p: Prep) -> None:
    n = p.n
    into: dict[int, list[Any]] = {j: [] for j in range(n)}
    out: dict[int, list[Any]] = {i: [] for i in range(n)}
    first: dict[int, list[Any]] = {k: [] for k in range(p.k)}
    for i, j in p.arcs:
        into[j].append(m.x[i, j])
        out[i].append(m.x[i, j])
    for k, j in p.start_arcs:
        into[j].append(m.xs[k, j])
        first[k].append(m.xs[k, j])
    m.c_in = pyo.Constraint(m.N, rule=lambda _, j: sum(into[j]) == 1)
    m.c_out = pyo.Constraint(
        m.N, rule=lambda _, i: sum(out[i]) <= 1 if out[i] else pyo.Constraint.Skip
    )
    m.K = pyo.RangeSet(0, p.k - 1)
    m.c_first = pyo.Constraint(
        m.K, rule=lambda _, k: sum(first[k]) <= 1 if first[k] else pyo.Constraint.Skip
    )
    m.c_mtz = pyo.Constraint(m.Z, rule=lambda _, i, j: m.u[j] >= m.u[i] + 1 - n * (1 - m.x[i, j]))
    # identical AGVs: idle ones last, else first tasks increase along the group
    rows = []
    for group in p.groups:
        for k1, k2 in itertools.pairwise(group):
            u1, u2 = sum(first[k1]), sum(first[k2])
            f1 = sum((j + 1) * m.xs[k, j] for k, j in p.start_arcs if k == k1)
            f2 = sum((j + 1) * m.xs[k, j] for k, j in p.start_arcs if k == k2)
            rows.append(u2 <= u1)
            rows.append(f1 <= f2 - u2 + (n + 1) * (1 - u2))
    m.c_sym = pyo.ConstraintList()
    for row in rows:
        if not isinstance(row, bool):
            m.c_sym.add(row)


def _timing(m: pyo.ConcreteModel, p: Prep, dl: Deadline) -> None:
    """``T_j >= T_i + c + dd_j + (v - c) r_j - M (1 - x_ij)``, ``M = lst_t[i] + v + dd_j -
    est_t[j]``; from a start: ``T_j >= (s + dd_j + (sv - s) r_j) - M (1 - xs_kj)``."""
    a = p.inst.arrays
    m.c_proc = pyo.Constraint(m.N, rule=lambda _, j: m.T[j] >= m.S[j] + a.t_p[j] + p.dd[j])
    m.c_up = pyo.Constraint(
        m.N,
        rule=lambda _, j: (
            m.S[j] >= m.T[a.upstream[j]] if a.upstream[j] >= 0 else pyo.Constraint.Skip
        ),
    )
    m.c_mk = pyo.Constraint(m.N, rule=lambda _, j: m.T[j] <= m.C)
    m.c_fin = pyo.ConstraintList()  # a final operation: after the delivery, before C
    for j in m.NF:
        m.c_fin.add(m.F[j] >= m.T[j])
        m.c_fin.add(m.F[j] + a.t_final[j] <= m.C)
    m.c_arc = pyo.ConstraintList()
    for idx, (i, j) in enumerate(p.arcs):
        if idx % 256 == 0:
            dl.check()
        c, v = p.cost[i][j], p.via[i][j]
        big = _bigm(p.lst_t[i] + v + p.dd[j] - p.est_t[j])
        if big > 0:
            m.c_arc.add(m.T[j] >= m.T[i] + c + p.dd[j] + (v - c) * m.r[j] - big * (1 - m.x[i, j]))
    for k, j in p.start_arcs:
        c, v = p.s_cost[k][j], p.s_via[k][j]
        big = _bigm(v + p.dd[j] - p.est_t[j])
        if big > 0:
            m.c_arc.add(m.T[j] >= c + p.dd[j] + (v - c) * m.r[j] - big * (1 - m.xs[k, j]))
    m.c_st = pyo.ConstraintList()
    for i, j in m.P:
        (s_i, t_i, e_i, l_i), (s_j, t_j, e_j, l_j) = _job(m, p, i), _job(m, p, j)
        m_ij = _bigm(l_i + t_i - e_j)  # i before j
        m_ji = _bigm(l_j + t_j - e_i)
        m.c_st.add(s_j >= s_i + t_i - m_ij * (1 - m.o[i, j]))
        m.c_st.add(s_i >= s_j + t_j - m_ji * m.o[i, j])


def _stock(m: pyo.ConcreteModel, p: Prep, dl: Deadline) -> None:
    """Resupply sets ``q_j = cap - d_plus_j``; otherwise ``q_j = q_i - d_minus_i`` along an arc,
    ``q_j = stock_k`` after a start; big-Ms from the stock ranges."""
    a = p.inst.arrays
    hi = [p.cap - a.d_plus[j] for j in range(p.n)]
    lo = a.d_minus
    if p.uniform_cap:
        m.c_res = pyo.Constraint(
            m.N, rule=lambda _, j: m.q[j] >= hi[j] - (hi[j] - lo[j]) * (1 - m.r[j])
        )
    else:
        _agent_capacity(m, p)
    m.c_q = pyo.ConstraintList()
    for idx, (i, j) in enumerate(p.arcs):
        if idx % 256 == 0:
            dl.check()
        off = 1 - m.x[i, j] + m.r[j]
        up, down = _bigm(hi[j]), _bigm(hi[i] - lo[i] - lo[j])
        m.c_q.add(m.q[j] <= m.q[i] - lo[i] + up * off)
        if down > 0:
            m.c_q.add(m.q[j] >= m.q[i] - lo[i] - down * off)
    for k, j in p.start_arcs:
        s = p.stock[k]
        if lo[j] <= s <= hi[j]:
            off = 1 - m.xs[k, j] + m.r[j]
            m.c_q.add(m.q[j] <= s + _bigm(hi[j] - s) * off)
            m.c_q.add(m.q[j] >= s - _bigm(s - lo[j]) * off)
        else:
            m.c_q.add(m.xs[k, j] <= m.r[j])


def _agent_capacity(m: pyo.ConcreteModel, p: Prep) -> None:
    """Mixed capacities: ``z[j,k] = 1`` iff AGV k serves j, propagated along the arcs;
    ``q_j <= sum_k cap_k z_jk - d_plus_j``, and a resupply sets ``q_j`` to that value."""
    a = p.inst.arrays
    m.z = pyo.Var(m.N, m.K, domain=pyo.Binary)
    m.c_z = pyo.ConstraintList()
    for j in range(p.n):
        m.c_z.add(sum(m.z[j, k] for k in range(p.k)) == 1)
        cap_j = sum(p.caps[k] * m.z[j, k] for k in range(p.k))
        m.c_z.add(m.q[j] <= cap_j - a.d_plus[j])
        m.c_z.add(
            m.q[j] >= cap_j - a.d_plus[j] - (p.cap - a.d_plus[j] - a.d_minus[j]) * (1 - m.r[j])
        )
    for k, j in p.start_arcs:
        m.c_z.add(m.xs[k, j] <= m.z[j, k])
    for i, j in p.arcs:
        for k in range(p.k):
            m.c_z.add(m.z[j, k] - m.z[i, k] <= 1 - m.x[i, j])
            m.c_z.add(m.z[i, k] - m.z[j, k] <= 1 - m.x[i, j])


def _bounds(m: pyo.ConcreteModel, p: Prep) -> None:
    """Valid inequalities that tighten the LP relaxation:

    * ``T_j >= sum_i (est_t[i] + c_ij + dd_j) x_ij + sum_k (s_kj + dd_j) xs_kj`` (j has exactly
      one predecessor, which ends no earlier than its window opens);
    * total route length ``<= K C`` (the work bound, with the arcs chosen).

    (``C >= T_i + sum_j (c_ij + dd_j) x_ij`` and ``x_ij + x_ji <= 1`` were tried and did not
    pay off on the small set.)
    """
    into: dict[int, list[Any]] = {j: [] for j in range(p.n)}
    for i, j in p.arcs:
        into[j].append((p.est_t[i] + p.cost[i][j] + p.dd[j]) * m.x[i, j])
    for k, j in p.start_arcs:
        into[j].append((p.s_cost[k][j] + p.dd[j]) * m.xs[k, j])
    m.c_pred = pyo.Constraint(m.N, rule=lambda _, j: m.T[j] >= sum(into[j]))
    work = sum(p.s_cost[k][j] * m.xs[k, j] for k, j in p.start_arcs)
    work += sum(p.cost[i][j] * m.x[i, j] for i, j in p.arcs)
    work += sum(p.min_extra[j] * m.r[j] for j in range(p.n) if p.min_extra[j])
    m.c_work = pyo.Constraint(expr=p.k * m.C >= work + sum(p.dd))


def build(p: Prep, dl: Deadline) -> pyo.ConcreteModel:
    m = pyo.ConcreteModel(name=p.inst.name)
    _variables(m, p)
    _routing(m, p)
    _timing(m, p, dl)
    _stock(m, p, dl)
    dl.check()
    _bounds(m, p)
    dl.check()
    m.obj = pyo.Objective(expr=m.C, sense=pyo.minimize)
    return m


def _warm(m: pyo.ConcreteModel, p: Prep) -> bool:
    """Load the incumbent's schedule into the variables (HiGHS MIP start)."""
    if p.incumbent is None:
        return False
    h = schedule_values(p, p.incumbent.schedule)
    for j in range(p.n):
        m.T[j].set_value(h["T"][j])
        m.S[j].set_value(h["S"][j])
        m.q[j].set_value(h["q"][j])
        if not m.r[j].fixed:
            m.r[j].set_value(int(h["r"][j]))
        m.u[j].set_value(h["pos"][j])
    m.C.set_value(h["C"])
    for k, j in p.start_arcs:
        m.xs[k, j].set_value(int(h["first"].get(k) == j))
    for i, j in p.arcs:
        m.x[i, j].set_value(int(h["succ"].get(i) == j))
    if hasattr(m, "z"):
        owner = p.incumbent.plan.agent_of()
        for j in range(p.n):
            for k in range(p.k):
                m.z[j, k].set_value(int(owner[j] == k))
    for j in m.NF:
        m.F[j].set_value(h["F"][j])
    pick = p.inst.arrays.pickup
    rank = {
        (t if pick[t] == s else p.n + t): i for s, o in h["orders"].items() for i, t in enumerate(o)
    }
    for i, j in m.P:
        m.o[i, j].set_value(int(rank[i] < rank[j]))
    return True


def _extract(m: pyo.ConcreteModel, p: Prep) -> Any:
    on = lambda var: var.value is not None and var.value > 0.5  # noqa: E731
    succ = {i: j for i, j in p.arcs if on(m.x[i, j])}
    seqs = []
    for k in range(p.k):
        first = [j for kk, j in p.start_arcs if kk == k and on(m.xs[k, j])]
        seq: list[int] = []
        cur = first[0] if first else None
        while cur is not None and len(seq) <= p.n:
            seq.append(cur)
            cur = succ.get(cur)
        seqs.append(seq)
    resupplied = {j for j in range(p.n) if on(m.r[j])}
    orders = {}
    for s, ms in _jobs(p).items():
        before = {(i, j): on(m.o[i, j]) for i, j in itertools.combinations(sorted(ms), 2)}
        # rank by how many station mates go after each job (a total order by the o variables)
        key = {
            t: -sum(before.get((t, u), False) or not before.get((u, t), True) for u in ms if u != t)
            for t in ms
        }
        orders[s] = [t % p.n for t in sorted(ms, key=lambda t: (key[t], t))]
    return plan_from_decisions(p.inst, seqs, resupplied, orders)


def _solver(params: ExactParams, warm: bool) -> Highs:
    opt = Highs()
    for flag in (
        "check_for_new_or_removed_constraints",
        "check_for_new_or_removed_vars",
        "check_for_new_or_removed_params",
        "check_for_new_objective",
        "update_constraints",
        "update_vars",
        "update_params",
        "update_named_expressions",
    ):
        setattr(opt.update_config, flag, False)  # the model does not change after set_instance
    opt.config.stream_solver = params.log
    opt.config.load_solution = False
    opt.config.warmstart = warm
    # the objective is integral at every vertex with integral times: a gap below 1 proves it
    # the deterministic budget (docs/model.md, "Budgets"): simplex iterations over all nodes
    # and branch-and-bound nodes, by the call's work; the wall-clock time limit only caps
    opt.highs_options = {
        "threads": params.threads,
        "mip_abs_gap": 1 - 1e-4,
        "mip_rel_gap": 0.0,
        "random_seed": 0,
        "simplex_iteration_limit": int(ITERATIONS_PER_WORK * params.work),
        "mip_max_nodes": int(NODES_PER_WORK * params.work),
    }
    return opt


def solve_milp(inst: Instance, params: ExactParams) -> Result:
    """Minimise the makespan with the MILP within ``params.work`` deterministic units (HiGHS
    iteration and node limits), capped at ``params.time_limit`` wall-clock seconds for the
    whole call; ``stats["stopped_by"]`` is "wall_clock" when the cap cut any phase."""
    dl = Deadline.start(params.time_limit, params.work)
    return stamp_result(_solve_milp(inst, params, dl), dl)


def _solve_milp(inst: Instance, params: ExactParams, dl: Deadline) -> Result:
    if inst.n_tasks == 0:
        return empty_result(METHOD, inst, dl)
    per_arc = SECONDS_PER_ARC * (1 + TRANSFER_FACTOR)
    p = prepare(inst, params.warm_start, polish_budget(params.work), dl, per_arc)
    if p.infeasible is not None:
        return infeasible_result(METHOD, p.infeasible, dl, {"proof": "time windows"})
    if not p.arcs_listed or (p.n_arcs + len(p.start_arcs)) * per_arc > dl.work_left():
        return too_large_result(METHOD, p, dl, per_arc, "to build and pass to HiGHS")
    try:
        m = build(p, dl)
    except BuildTimeout:
        return build_timeout_result(METHOD, p, dl)
    warm = _warm(m, p)
    build_s = dl.elapsed()
    if dl.remaining() < TRANSFER_FACTOR * build_s:  # handing the model to HiGHS would overrun
        dl.cut("transfer")
        return build_timeout_result(
            METHOD,
            p,
            dl,
            "time limit too short to pass the model to HiGHS",
            build_s=round(build_s, 4),
        )
    use_threads(params.threads)
    opt = _solver(params, warm)
    opt.set_instance(m)  # Pyomo -> HiGHS now, so that HiGHS gets only the time that is left
    if dl.remaining() <= 0.05:
        dl.cut("transfer")
        return build_timeout_result(
            METHOD,
            p,
            dl,
            "time limit reached while passing the model to HiGHS",
            build_s=round(build_s, 4),
        )
    opt.config.time_limit = dl.remaining()
    res = _solve(opt, m, dl)
    tc = res.termination_condition
    if tc == TerminationCondition.maxTimeLimit:
        dl.cut("search")
    stats: dict[str, Scalar] = {
        "solver_status": str(tc.name),
        "n_vars": m.nvariables(),
        "n_constraints": m.nconstraints(),
        "threads": params.threads,
        "interface": "appsi_highs",
        "warm_start_passed": warm,
        "build_s": round(build_s, 4),
        **_highs_info(opt),
    }
    if p.incumbent is None and tc == TerminationCondition.infeasible:
        return infeasible_result(
            METHOD,
            "HiGHS proved that no plan meets every deadline + tau and stock limit",
            dl,
            stats,
        )
    bound = res.best_objective_bound
    bound = None if bound is None or not math.isfinite(bound) else float(bound)
    objective = res.best_feasible_objective
    plan = None
    if _has_solution(res):
        plan = _extract(m, p)  # _solve loaded it
    # optimality is settled in build_result: the evaluated makespan meets ceil(bound)
    return build_result(METHOD, p, dl, plan, False, objective, bound, stats)


def _has_solution(res: Any) -> bool:
    objective = res.best_feasible_objective
    return objective is not None and math.isfinite(objective)


def _solve(opt: Highs, m: Any, dl: Deadline) -> Any:
    """Solve and load the solution; once more with presolve off where HiGHS's presolve failed.

    HiGHS 1.16's presolve can reduce a tiny model to nothing and then fail its postsolve: with
    a bound violation ("Solve error"; seen on K = 1 instances of a few tasks), or, with a MIP
    start, by returning the start's values under the optimum's objective (seen on a 4-task
    K = 2 instance: objective 26, the loaded C 27, the start's). Both solve correctly without
    presolve."""
    res = opt.solve(m)
    if res.termination_condition != TerminationCondition.error:
        _load(res, m)
        if not (_has_solution(res) and abs(m.C.value - res.best_feasible_objective) > 0.5):
            return res  # solved, and the loaded values are the solution's
    if dl.remaining() <= 0.05:
        return res
    return _load(_solve_without_presolve(opt, m, dl), m)


def _load(res: Any, m: Any) -> Any:
    if _has_solution(res):
        res.solution_loader.load_vars()
    return res


def _solve_without_presolve(opt: Highs, m: Any, dl: Deadline) -> Any:
    """Solve again with presolve off, in the time that is left (see :func:`_solve`)."""
    h = getattr(opt, "_solver_model", None)
    if h is None:
        return opt.solve(m)
    h.setOptionValue("presolve", "off")
    opt.config.time_limit = dl.remaining()
    return opt.solve(m)


def _highs_info(opt: Highs) -> dict[str, Scalar]:
    """Node count and gap from the underlying highspy object (no public accessor in appsi)."""
    h = getattr(opt, "_solver_model", None)
    if h is None:
        return {}
    info = h.getInfo()
    return {
        "nodes": int(info.mip_node_count),
        "simplex_iterations": int(info.simplex_iteration_count),
        "highs_gap": float(info.mip_gap),
        "highs_runtime_s": float(h.getRunTime()),
    }
