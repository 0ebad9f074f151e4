"""The time-indexed bound: destructive bounding with a time-expanded fleet network (a MILP).

Why: with K = 2 neither the stations alone (:mod:`models.relax`) nor the routes alone
(:mod:`models.routes`) hold the makespan down; what does is their interplay, an AGV that
waits at a pickup for a product while the other is busy elsewhere. A time-indexed model
keeps both, exactly, and HiGHS' LP of it is strong (time-indexed station constraints are
the classic strong formulation of one-machine scheduling).

**The network for a horizon H** (all times integer, ``<= H``). States of an AGV:

* ``D(v, t, q)``: it stands at node v (a delivery station or its start) at t with stock q;
* ``P(p, t, q)``: it is at the pickup station p at t with stock q, free to wait there;
* ``U(u, t)``: it leaves the resupply point u at t (refill done).

Moves: ``D(v, t, q) -> P(p, t + dist[v, p], q)``; ``D(v, t, q) -> U(u, t + dist[v, u] +
refill)``; ``U(u, t) -> P(p, t + dist[u, p], Q - d⁺)`` for each ``d⁺`` of a task picked up
at p (a refill before task m sets the stock to ``Q - d⁺_m``); a wait ``P(p, t, q) -> P(p,
t + 1, q)``; task j departing at t, ``P(p_j, t, q) -> D(d_j, t + dd_j, q - d⁻_j)`` for
``d⁻_j <= q <= Q - d⁺_j``; the end of a route ``D -> sink``. AGV k is one unit of flow
from ``D(start_k, 0, stock_k)``; every task is carried once.

Stations, time-indexed: ``z_{j,s}`` (j starts processing at s), ``sum_s z_{j,s} = 1``;
at most one job in process per station and slot; j departs by t only if it started by
``t - t_j``; j starts by s only if its upstream task u was delivered by s (departed by
``s - dd_u``); release, deadline + tau and ``H`` bound the windows.

**Validity.** Take any schedule of the exact model (docs/model.md, section 10) with makespan
``C <= H``: let j depart at ``T_j - dd_j``; its AGV reaches ``p_j`` at ``T_i + c_ij`` (or
through a resupply point) no later, and waits there; its processing starts at ``S_j``. That
is an integral point of the network with the same stock levels, so "no integral point"
proves ``C >= H + 1``. The LP is a relaxation of that, so an infeasible LP proves it too.
The integral model is not exact the other way (a refill may leave the stock of another task
at the same pickup), so a feasible point proves nothing: the search stops there.

**Destructive bounding** (:func:`time_indexed_bound`): for H = LB, LB + 1, ... while below
the incumbent, prove "no point with horizon H" (LP first, then the MILP within the time
left; the LP steps skip ahead, see the function); each proof raises the bound to H + 1. It
stops at the first H it cannot refute, or when the clock runs out. Used for small fleets
only (a network per AGV state is ``O(|V| |P| H Q)`` columns); it skips itself when the
model would be too large.

**Solvers.** Most nonzeros are in the link rows ("departed by t", "started by s"): summed
slot by slot they are ``O(W^2)`` per task for a window of W slots (80% of the 345k nonzeros
of ``medium-s0-k2-m32`` at H = 99). The LP steps use running-sum columns instead (two entries
per row, 95k nonzeros there) and HiGHS' interior point method: 3-6 s per LP at 32 tasks and
6-18 s at 40, where the per-slot rows with HiGHS' default LP took 29 s (interior point on the
per-slot rows: 6-26 s). The MILP steps keep the per-slot rows: with running sums HiGHS' branch
and bound took 5-8x longer on ``medium-s1-k2-m16`` (docs/model.md, "Tried and left off").
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np
import scipy.sparse as sp
from scipy.optimize import LinearConstraint, linprog, milp

from instances.evaluate import evaluate
from instances.plan import Plan, Schedule
from instances.statistics import Scalar
from models.common import Deadline, Prep, plan_from_decisions, prepare
from models.killable import run_capped

# above this size (predicted_columns, an overestimate: the networks built have a third to a
# quarter of it) the bound is not tried. The medium K = 2 instances with 16-40 tasks predict
# 48k-144k; their LPs (interior point, running-sum links) take 3-18 s at 32-40 tasks on the
# loaded 2-core machine. Those with 60 tasks predict 230k (1.7M nonzeros with per-slot sums)
MAX_COLUMNS = 160_000
# with K >= 3 every medium instance's optimum met the relaxation bound: the search needs the
# time for plans there, so the time-indexed bound runs for K <= 2 only
MAX_AGENTS = 2
# The deterministic budget (docs/model.md, "Budgets"), in the call's work units (about a
# second each): an interior-point iteration of a model with z nonzeros costs
# z ** 1.5 * IPM_COST (fitted on the 2-core reference machine: 0.2-0.4 s for 11-26 iterations
# at 15k nonzeros, 2-8 s for 18-32 at 60k), and an LP step may make at most as many
# iterations as the units left pay for (HiGHS' IPX converges in 10-40 here). A MILP step is
# tried only when MILP_COST times one such iteration fits the units left, and is charged
# that; it stops at MILP_NODES branch-and-bound nodes. The wall cap only caps.
IPM_COST = 1e-8
LP_ITERATIONS = 400
MILP_COST = 60.0
MILP_NODES = 500


@dataclass
class Units:
    """Work units the time-indexed bound may still spend (``math.inf``: no budget)."""

    left: float
    spent: float = 0.0

    def take(self, units: float) -> None:
        self.left -= units
        self.spent += units


def iteration_cost(nnz: int) -> float:
    """Work units of one interior-point iteration on a model with ``nnz`` nonzeros."""
    return float(nnz) ** 1.5 * IPM_COST


@dataclass(frozen=True)
class TimeBound:
    bound: int  # the least horizon not refuted (every smaller one proven infeasible)
    proofs: list[str]  # how each step was proven: "lp" or "milp"
    stopped: str  # "feasible", "budget", "wall_clock", "incumbent", "too large"
    wall_s: float
    plan: Plan | None = None  # the plan of the MILP's point where it stopped ("feasible")


@dataclass
class _Model:
    """Sparse rows ``lo <= A x <= hi`` built column by column; ``x >= 0``, upper ``ub``."""

    r: list[int] = field(default_factory=list)
    c: list[int] = field(default_factory=list)
    v: list[float] = field(default_factory=list)
    lo: list[float] = field(default_factory=list)
    hi: list[float] = field(default_factory=list)
    ub: list[float] = field(default_factory=list)
    rows: dict[tuple[object, ...], int] = field(default_factory=dict)
    arcs: dict[int, tuple[int, int, int]] = field(default_factory=dict)  # col: src, dst, task
    starts: dict[int, tuple[int, int]] = field(default_factory=dict)  # col of z: task, time
    refills: set[int] = field(default_factory=set)  # rows of the U states

    def row(self, key: tuple[object, ...], lo: float = 0.0, hi: float = 0.0) -> int:
        if key not in self.rows:
            self.rows[key] = len(self.lo)
            self.lo.append(lo)
            self.hi.append(hi)
        return self.rows[key]

    def new_row(self, lo: float, hi: float) -> int:
        self.lo.append(lo)
        self.hi.append(hi)
        return len(self.lo) - 1

    def entries(self, row: int, cols: list[int], val: float) -> None:
        self.r.extend([row] * len(cols))
        self.c.extend(cols)
        self.v.extend([val] * len(cols))

    def col(self, ub: float, entries: list[tuple[int, float]]) -> int:
        j = len(self.ub)
        self.ub.append(ub)
        for row, val in entries:
            self.r.append(row)
            self.c.append(j)
            self.v.append(val)
        return j

    def arc(self, ub: float, src: int, dst: int, task: int = -1, more: int | None = None) -> int:
        """A flow column ``src -> dst`` (serving ``task``; ``more``: one more row at +1)."""
        extra = [] if more is None else [(more, 1.0)]
        col = self.col(ub, [(src, -1.0), (dst, 1.0), *extra])
        self.arcs[col] = (src, dst, task)
        return col

    def matrix(self) -> sp.csr_matrix:
        shape = (len(self.lo), len(self.ub))
        return sp.csr_matrix((self.v, (self.r, self.c)), shape=shape)


@dataclass(frozen=True)
class _Windows:
    """Per task, for horizon H: processing starts ``[s0, s1]`` and departures ``[d0, d1]``."""

    s0: list[int]
    s1: list[int]
    d0: list[int]
    d1: list[int]


def _windows(p: Prep, horizon: int) -> _Windows | None:
    """The preparation's windows cut at ``horizon`` (None: some window is empty)."""
    a = p.inst.arrays
    n = p.n
    lt = [min(a.deadline[m] + a.tau[m], horizon) for m in range(n)]
    ls = [0] * n
    for m in sorted(range(n), key=lambda m: (-a.mu[m], m)):  # downstream first
        ls[m] = lt[m] - p.dd[m] - a.t_p[m]
        if a.upstream[m] >= 0:
            lt[a.upstream[m]] = min(lt[a.upstream[m]], ls[m])
    s0 = list(p.est_s)
    d0 = [p.est_t[m] - p.dd[m] for m in range(n)]
    d1 = [lt[m] - p.dd[m] for m in range(n)]
    if any(s0[m] > ls[m] or d0[m] > d1[m] for m in range(n)):
        return None
    return _Windows(s0, ls, d0, d1)


def _stations(md: _Model, p: Prep, w: _Windows) -> dict[int, list[int]]:
    """``z_{j,s}`` columns with the assignment and station-capacity rows; column ids by task."""
    a = p.inst.arrays
    z: dict[int, list[int]] = {}
    for st, ms in p.stations.items():
        for m in ms:
            one = md.new_row(1.0, 1.0)
            z[m] = []
            for s in range(w.s0[m], w.s1[m] + 1):
                busy = [(md.row(("cap", st, t), -np.inf, 1.0), 1.0) for t in range(s, s + a.t_p[m])]
                z[m].append(md.col(1.0, [(one, 1.0), *busy]))
                md.starts[z[m][-1]] = (m, s)
    return z


def _network(md: _Model, p: Prep, w: _Windows, horizon: int) -> dict[int, list[int]]:
    """The fleet's flow (module docstring); returns the departure columns of each task (one per
    departure time, linked to the task arcs of that time by an equality row)."""
    inst, a, dist = p.inst, p.inst.arrays, p.inst.dist
    cap, k_n = p.cap, p.k
    flow = lambda *key: md.row(key)  # noqa: E731  (conservation: in - out = -supply)
    by_pick: dict[int, list[int]] = {}
    for m in range(p.n):
        by_pick.setdefault(a.pickup[m], []).append(m)
    # the wait chain of each (pickup, stock) over the departures its tasks allow
    span: dict[tuple[int, int], tuple[int, int]] = {}
    for pk, ms in by_pick.items():
        for q in range(cap + 1):
            ok = [m for m in ms if a.d_minus[m] <= q <= cap - a.d_plus[m]]
            if ok:
                span[pk, q] = (min(w.d0[m] for m in ok), max(w.d1[m] for m in ok))
    for (pk, q), (t0, t1) in span.items():
        for t in range(t0, t1):
            md.arc(k_n, flow("P", pk, t, q), flow("P", pk, t + 1, q))

    def to_pickup(src: int, pk: int, t: int, q: int) -> None:
        t0, t1 = span.get((pk, q), (0, -1))
        if t <= t1:
            md.arc(k_n, src, flow("P", pk, max(t, t0), q))

    dep: dict[int, list[int]] = {}
    d_states: set[tuple[int, int, int]] = set()
    for m in range(p.n):
        dep[m] = []
        once = md.new_row(1.0, 1.0)
        for t in range(w.d0[m], w.d1[m] + 1):
            link = md.new_row(0.0, 0.0)
            dep[m].append(md.col(1.0, [(link, -1.0), (once, 1.0)]))
            for q in range(a.d_minus[m], cap - a.d_plus[m] + 1):
                end = (a.delivery[m], t + p.dd[m], q - a.d_minus[m])
                d_states.add(end)
                md.arc(1.0, flow("P", a.pickup[m], t, q), flow("D", *end), m, link)
    for k in range(k_n):
        d_states.add((inst.start_node(k), 0, p.stock[k]))
        s = flow("D", inst.start_node(k), 0, p.stock[k])
        md.lo[s] -= 1.0
        md.hi[s] -= 1.0
    sink = flow("sink")
    md.lo[sink] = md.hi[sink] = float(k_n)
    refill = inst.refill_time
    u_states: set[tuple[int, int]] = set()
    for v, t, q in d_states:
        src = flow("D", v, t, q)
        md.arc(k_n, src, sink)
        for pk in by_pick:
            to_pickup(src, pk, t + int(dist[v, pk]), q)
        for u in range(inst.n_resupply):
            tu = t + int(dist[v, inst.resupply_node(u)]) + refill
            if tu <= horizon:
                md.arc(k_n, src, flow("U", u, tu))
                u_states.add((u, tu))
                md.refills.add(flow("U", u, tu))
    for u, tu in u_states:
        src = flow("U", u, tu)
        for pk, ms in by_pick.items():
            for q in sorted({cap - a.d_plus[m] for m in ms}):
                to_pickup(src, pk, tu + int(dist[inst.resupply_node(u), pk]), q)
    return dep


def _links(
    md: _Model,
    p: Prep,
    w: _Windows,
    z: dict[int, list[int]],
    dep: dict[int, list[int]],
    cumulative: bool,
) -> None:
    """Departure by t needs processing started by ``t - t_j``; processing started by s needs
    the upstream task delivered by s (departed by ``s - dd_u``). Either each row sums the
    columns of the times up to t (``O(W^2)`` entries per task for a window of W slots), or
    (``cumulative``) each "by t" sum is a column of its own, chained ``c_t = c_{t-1} + x_t``,
    and each row has two entries. The two are the same polytope projected on the original
    columns; which is faster depends on the solver (module docstring, "Solvers")."""
    a = p.inst.arrays
    by_t: Callable[[int, int], list[int]]  # the columns whose sum is "departed by slot i"
    if cumulative:
        zc = {m: _running_sums(md, z[m]) for m in range(p.n)}
        dc = {m: _running_sums(md, dep[m]) for m in range(p.n)}
        pick = lambda cols, i: [] if i < 0 else [cols[min(i, len(cols) - 1)]]  # noqa: E731
        by_t = lambda m, i: pick(dc[m], i)  # noqa: E731
        started = lambda m, i: pick(zc[m], i)  # noqa: E731
    else:
        by_t = lambda m, i: dep[m][: max(0, i + 1)]  # noqa: E731
        started = lambda m, i: z[m][: max(0, i + 1)]  # noqa: E731
    for m in range(p.n):
        for i, t in enumerate(range(w.d0[m], w.d1[m] + 1)):
            _at_most(md, by_t(m, i), started(m, t - a.t_p[m] - w.s0[m]))
        u = a.upstream[m]
        if u < 0:
            continue
        for i, s in enumerate(range(w.s0[m], w.s1[m] + 1)):
            _at_most(md, started(m, i), by_t(u, s - p.dd[u] - w.d0[u]))


def _running_sums(md: _Model, cols: list[int]) -> list[int]:
    """Columns ``c_i = x_0 + ... + x_i`` of the columns ``x`` (one equality row each)."""
    out: list[int] = []
    for col in cols:
        row = md.new_row(0.0, 0.0)
        md.entries(row, [col, *out[-1:]], -1.0)
        out.append(md.col(1.0, [(row, 1.0)]))
    return out


def _at_most(md: _Model, lhs: list[int], rhs: list[int]) -> None:
    """The row ``sum of the lhs columns <= sum of the rhs columns``."""
    row = md.new_row(-np.inf, 0.0)
    md.entries(row, lhs, 1.0)
    md.entries(row, rhs, -1.0)


def build(p: Prep, horizon: int, cumulative: bool = False) -> _Model | None:
    """The model for ``horizon`` (None: a window is empty, so no schedule fits);
    ``cumulative``: the link rows of :func:`_links` through running-sum columns."""
    w = _windows(p, horizon)
    if w is None:
        return None
    md = _Model()
    z = _stations(md, p, w)
    dep = _network(md, p, w, horizon)
    _links(md, p, w, z, dep, cumulative)
    return md


def predicted_columns(p: Prep, horizon: int) -> int:
    """About how many columns :func:`build` makes (to skip it before building)."""
    a = p.inst.arrays
    n_v = len(set(a.delivery)) + p.k
    n_p = len(set(a.pickup))
    return (horizon + 1) * (p.cap + 1) * (
        n_v * (n_p + p.inst.n_resupply + 1) + n_p
    ) + p.n * horizon * 8


@dataclass
class _Verdict:
    """A step's answer (True: no point, proven; False: a point exists; None: not settled) and
    whether the wall clock (not the deterministic budget) left it unsettled."""

    refuted: bool | None
    x: np.ndarray | None = None
    wall: bool = False


def solve(
    md: _Model, time_s: float, integral: bool, units: Units | None = None
) -> tuple[bool | None, np.ndarray | None]:
    """(True: no point, proven; False: a point exists; None: not settled within the step's
    deterministic budget (``units``; ``None``: only :data:`LP_ITERATIONS` or
    :data:`MILP_NODES`) or ``time_s`` wall seconds) and the point found (integral only)."""
    v = _solve(md, time_s, integral, units or Units(math.inf))
    return v.refuted, v.x


def _solve(md: _Model, time_s: float, integral: bool, units: Units) -> _Verdict:
    """:func:`solve` saying whether the wall clock stopped it. The LP goes to HiGHS' interior
    point method, the MILP to its branch and bound (module docstring, "Solvers"), each in a
    child process killed at the wall cap (:mod:`models.killable`)."""
    if time_s <= 0:
        return _Verdict(None, wall=True)
    a = md.matrix()
    per_it = iteration_cost(a.nnz)
    lo, hi, ub = np.array(md.lo), np.array(md.hi), np.array(md.ub)
    if integral:
        cost = MILP_COST * per_it
        if cost > units.left:
            return _Verdict(None)
        units.take(cost)
        done, v = run_capped(lambda: _milp(a, lo, hi, ub, time_s), time_s)
    else:
        its = LP_ITERATIONS if math.isinf(units.left) else int(units.left / per_it)
        its = min(its, LP_ITERATIONS)
        if its < 1:
            return _Verdict(None)
        done, out = run_capped(lambda: _lp(a, lo, hi, ub, time_s, its), time_s)
        v = None if out is None else out[0]
        units.take(per_it * (its if out is None else out[1]))
    return v if done and v is not None else _Verdict(None, wall=True)


def _milp(
    a: sp.csr_matrix, lo: np.ndarray, hi: np.ndarray, ub: np.ndarray, time_s: float
) -> _Verdict:
    zero = np.zeros(a.shape[1])
    res = milp(
        zero,
        constraints=LinearConstraint(a, lo, hi),
        integrality=np.ones(a.shape[1]),
        bounds=(zero, ub),
        options={
            "time_limit": time_s,
            "presolve": True,
            "disp": False,
            "node_limit": MILP_NODES,
        },
    )
    verdict = {0: False, 2: True}.get(res.status)
    wall = res.status == 1 and "time limit" in str(res.message).lower()
    return _Verdict(verdict, res.x if verdict is False else None, wall)


def _lp(
    a: sp.csr_matrix, lo: np.ndarray, hi: np.ndarray, ub: np.ndarray, time_s: float, its: int
) -> tuple[_Verdict, int]:
    """Whether the LP has no point (None: not settled) within ``its`` iterations, and the
    iterations made: HiGHS' interior point method, and its dual simplex if that fails (a
    solve error, seen once on a tiny infeasible model)."""
    t0 = time.perf_counter()
    eq = lo == hi
    assert np.all(np.isneginf(lo[~eq]))  # every other row is "<= hi"
    zero = np.zeros(a.shape[1])
    made = 0
    for method in ("highs-ipm", "highs-ds"):
        left = time_s - (time.perf_counter() - t0)
        if left <= 0:
            return _Verdict(None, wall=True), made
        res = linprog(
            zero,
            A_ub=a[~eq],
            b_ub=hi[~eq],
            A_eq=a[eq],
            b_eq=hi[eq],
            bounds=np.c_[zero, ub],
            method=method,
            options={
                "time_limit": left,
                "presolve": True,
                "disp": False,
                "maxiter": its if method == "highs-ipm" else 50 * its,
            },
        )
        made = max(made, min(int(res.nit), its))
        if res.status in (0, 2):
            return _Verdict(bool(res.status == 2)), made
        if res.status == 1:  # the iteration budget, or the wall clock
            return _Verdict(None, wall="time limit" in str(res.message).lower()), made
    return _Verdict(None), made


def refute(md: _Model, time_s: float, integral: bool) -> bool | None:
    """True: no point (proven); False: a point exists; None: not settled (the step's budget or
    ``time_s`` wall seconds)."""
    return solve(md, time_s, integral)[0]


def plan_of(p: Prep, md: _Model, x: np.ndarray) -> Plan | None:
    """The plan of an integral point: each AGV's path from its start (tasks in order, a refill
    before a task reached through a U state) and the stations' orders by start time; None if
    the paths do not cover every task."""
    out: dict[int, list[int]] = {}
    left: dict[int, int] = {}
    for col, (src, _, _) in md.arcs.items():
        if x[col] > 0.5:
            out.setdefault(src, []).append(col)
            left[col] = round(x[col])
    seqs: list[list[int]] = []
    resupplied: set[int] = set()
    for k in range(p.k):
        row = md.rows["D", p.inst.start_node(k), 0, p.stock[k]]
        seq: list[int] = []
        refill = False
        for _ in range(len(left) + 1):  # every step uses up one unit of an arc
            nxt = next((c for c in out.get(row, []) if left[c] > 0), None)
            if nxt is None:
                break
            left[nxt] -= 1
            _, row, task = md.arcs[nxt]
            refill = refill or row in md.refills
            if task >= 0:
                seq.append(task)
                if refill:
                    resupplied.add(task)
                refill = False
        seqs.append(seq)
    if sorted(m for seq in seqs for m in seq) != list(range(p.n)):
        return None
    start = {m: t for col, (m, t) in md.starts.items() if x[col] > 0.5}
    orders = {  # stations with final operations (not in this model) stay first-come-first-served
        st: sorted(ms, key=lambda m: (start.get(m, 0), m))
        for st, ms in p.stations.items()
        if st not in p.finals
    }
    return plan_from_decisions(p.inst, seqs, resupplied, orders)


def time_indexed_bound(
    p: Prep, time_s: float, start: int | None = None, units: Units | None = None
) -> TimeBound:
    """Destructive bounding from ``start`` (default ``p.lb``) within the deterministic budget
    ``units`` (``None``: none, only the per-step caps), capped at ``time_s`` wall-clock
    seconds (``stopped`` is then "wall_clock").

    The LP's feasibility is monotone in the horizon (a larger one only widens the windows),
    so an exponential search finds the least horizon the LP cannot refute: ``lo``, ``lo + 2``,
    ``lo + 6``, ``lo + 14``... while refuted, then bisection below the first point. It climbs
    from below because a refutation is kept even when the search stops, and refuted
    LPs are the cheap ones (on ``medium-s0-k2-m40`` 6 s at 113, 14 s for the point at 116;
    bisecting 112..125 from the middle proved nothing in 35 s). From there the MILP refutes one
    horizon after another. The first one it cannot refute may hold a plan."""
    t0 = time.perf_counter()
    left = lambda: time_s - (time.perf_counter() - t0)  # noqa: E731
    wall = lambda: time.perf_counter() - t0  # noqa: E731
    budget = units or Units(math.inf)
    lo = p.lb if start is None else start
    top = p.horizon if p.incumbent is not None else max(p.lst_t, default=0) + 1
    proofs: list[str] = []
    if predicted_columns(p, top) > MAX_COLUMNS:
        return TimeBound(lo, proofs, "too large", wall())
    hi = top  # the LP has a point at hi (a plan of makespan top is one)
    step = 1  # 0 once a point is found: bisection
    while lo < hi:
        mid = min(lo + step - 1, hi - 1) if step else (lo + hi) // 2
        md = build(p, mid, cumulative=True)
        v = _Verdict(True) if md is None else _solve(md, left(), False, budget)
        if v.refuted is None:
            return TimeBound(lo, proofs, "wall_clock" if v.wall else "budget", wall())
        if v.refuted:
            proofs.append("windows" if md is None else "lp")
            lo, step = mid + 1, 2 * step
        else:
            hi, step = mid, 0
    while lo < top:
        md = build(p, lo)
        if md is None:
            proofs.append("windows")
            lo += 1
            continue
        v = _solve(md, left(), True, budget)
        if v.refuted is None:
            return TimeBound(lo, proofs, "wall_clock" if v.wall else "budget", wall())
        if not v.refuted:
            plan = plan_of(p, md, v.x) if v.x is not None else None
            return TimeBound(lo, proofs, "feasible", wall(), plan)
        proofs.append("milp")
        lo += 1
    return TimeBound(lo, proofs, "incumbent", wall())


def _fleet_fits(p: Prep) -> bool:
    """A fleet :func:`tighten` runs for: at most :data:`MAX_AGENTS`, one capacity, and an
    incumbent (its makespan is the horizon)."""
    return p.k <= MAX_AGENTS and p.uniform_cap and p.incumbent is not None


def applies(p: Prep) -> bool:
    """Whether :func:`tighten` would build the model for ``p`` at all."""
    return _fleet_fits(p) and predicted_columns(p, p.horizon) <= MAX_COLUMNS


def adopt(p: Prep, sched: Schedule, dl: Deadline, seconds_per_arc: float, source: str) -> Prep:
    """``p`` with the plan of ``sched`` (its evaluated schedule) as the incumbent if it is
    feasible and better (``source`` names it); the a-priori bound parts are recomputed, the
    others kept."""
    if not sched.feasible or sched.makespan >= p.horizon:
        return p
    old = p
    p = prepare(p.inst, sched.plan, 0, dl, seconds_per_arc, route=p.lb_parts.get("route"))
    if p.incumbent is not None and p.incumbent.source == "warm_start":
        p = replace(p, incumbent=replace(p.incumbent, source=source))
    parts = {**old.lb_parts, **p.lb_parts}
    return replace(p, lb=min(max(p.lb, old.lb), p.horizon), lb_parts=parts)


def tighten(
    p: Prep, work: float, dl: Deadline, seconds_per_arc: float
) -> tuple[Prep, dict[str, Scalar]]:
    """``p`` with the time-indexed bound folded into ``lb`` (part ``time``) and the MILP's plan
    as the incumbent if it is better, for fleets of at most :data:`MAX_AGENTS` AGVs with
    uniform capacity, within ``work`` units (charged to ``dl``) and the wall cap of ``dl``."""
    if not _fleet_fits(p) or work <= 0:
        return p, {}
    units = Units(work)
    tb = time_indexed_bound(p, dl.remaining(), units=units)
    dl.charge(units.spent)
    if tb.stopped == "wall_clock":
        dl.cut("time-indexed")
    stats: dict[str, Scalar] = {
        "time_steps": len(tb.proofs),
        "time_stopped": tb.stopped,
        "time_work": round(units.spent, 3),
        "time_wall_s": round(tb.wall_s, 3),
    }
    if tb.plan is not None:
        sched = evaluate(p.inst, tb.plan)
        stats["time_plan_makespan"] = sched.makespan if sched.feasible else -1
        p = adopt(p, sched, dl, seconds_per_arc, "time-indexed")
    if tb.bound <= p.lb:
        return p, stats
    bound = min(tb.bound, p.horizon)
    return replace(p, lb=bound, lb_parts={**p.lb_parts, "time": tb.bound}), stats
