"""Relaxed per-AGV timing used to rank insertion positions cheaply.

A full :func:`instances.evaluate.evaluate` costs about 1 ms for 240 tasks, far too much to try
every position of every removed task. :class:`SeqTimer` re-times *one* AGV's sequence with the
ready times of its tasks held fixed (taken from the last true evaluation): for the tasks of the
sequence, in order,

    arrive_j  = t_prev + travel(prev -> pickup_j)        (via resupply when the stock needs it)
    depart_j  = max(arrive_j, ready_j)
    t_j       = depart_j + dist(pickup_j, delivery_j)

with exactly the evaluator's resupply rule. This is the evaluator's recursion restricted to
one AGV: it is exact as long as the ready times it is given are exact (tested against
``evaluate``). It is *relaxed* in that an insertion's knock-on effects on other AGVs (delayed
downstream tasks, a busier station) are ignored; the search confirms every candidate plan with
the true evaluator, and only the true evaluator's makespan is ever reported.

The ready time of an inserted task is estimated first-come-first-served at its pickup
station: ``ready_m = max(input_m, ready of the last job whose input arrives before m) + t_p``.
"""

from __future__ import annotations

import heapq
from dataclasses import dataclass

from instances.evaluate import EvalState, origin_rows
from instances.evaluate import _run as _evaluator_pass
from instances.model import Instance
from instances.plan import Plan

NEG = float("-inf")
POS = float("inf")


@dataclass(frozen=True, slots=True)
class TrueTimes:
    """The evaluator's own times of a plan (per-task lists, -1 for tasks not in the plan)."""

    makespan: int
    start: list[int]
    ready: list[int]
    delivered: list[int]
    stock_after: list[int]
    violations: list[str]
    deadlock: list[str]

    @property
    def feasible(self) -> bool:
        return not self.violations and not self.deadlock


class FastEvaluator:
    """The evaluator's event pass (``instances.evaluate._run``) with the origin rows cached.

    ``evaluate(inst, plan, state)`` recomputes every AGV's distance rows from its state cell
    on each call (13 ms at K = 60, twenty times the pass itself). A search evaluates thousands
    of plans from one state, so this class computes them once and then runs the same
    recursion, line for line. ``tests/heuristics/test_lns.py`` checks that every time it
    produces equals ``evaluate``'s, on random plans, states, station orders and resupply maps;
    the search reports only ``evaluate``'s final makespan. A deadlock is reported as
    ``["deadlock"]`` without naming the cycle.
    """

    def __init__(self, inst: Instance, state: EvalState | None) -> None:
        self.inst, self.state = inst, state
        self.rows, self.vrows, self.prows = origin_rows(inst, state)
        self.caps = [ag.capacity for ag in inst.agents]
        a = inst.arrays
        self.roots = [m for m in range(inst.n_tasks) if a.upstream[m] < 0]

    def __call__(self, plan: Plan, inputs: dict[int, int] | None = None) -> TrueTimes:
        """Times of ``plan``. ``inputs`` adds known input times (as ``state.input_time`` does)
        for tasks whose upstream is not in the plan, so that a partial plan can be timed; it
        needs a state.
        """
        inst, state = self.inst, self.state
        a = inst.arrays
        n = inst.n_tasks
        pickup, delivery, t_p = a.pickup, a.delivery, a.t_p
        d_plus, d_minus, dist = a.d_plus, a.d_minus, a.dist
        via_cost, via_point, downstream = a.via_cost, a.via_point, a.downstream
        r0 = inst.n_stations
        refill = inst.refill_time
        explicit = plan.resupply
        orders = plan.station_orders or {}
        arrive, start, ready = [-1] * n, [-1] * n, [-1] * n
        delivered, q_after = [-1] * n, [-1] * n
        violations: list[str] = []
        seqs = plan.sequences
        caps = self.caps
        if state is None:
            t_agent = [0] * len(seqs)
            stock = [ag.stock for ag in inst.agents]
            free = [0] * inst.n_stations
        else:
            t_agent, stock = list(state.agent_time), list(state.agent_stock)
            free = list(state.station_free)
        rows, vrows, prows = list(self.rows), list(self.vrows), list(self.prows)
        idx = [0] * len(seqs)
        waiting: dict[int, int] = {}
        input_time = [-1] * n
        order_next = dict.fromkeys(orders, 0)
        in_plan = [False] * n
        for seq in seqs:
            for m in seq:
                in_plan[m] = True
        events: list[tuple[int, int]] = []
        if state is None:
            events = [(a.release[m], m) for m in self.roots]
        else:
            for seq in seqs:
                for m in seq:
                    if inputs is not None and m in inputs:
                        events.append((inputs[m], m))
                    elif m in state.input_time:
                        events.append((state.input_time[m], m))
                    elif a.upstream[m] < 0:
                        events.append((a.release[m], m))
        heapq.heapify(events)

        def advance(k: int) -> None:
            seq = seqs[k]
            i = idx[k]
            t, q = t_agent[k], stock[k]
            row, vrow, prow = rows[k], vrows[k], prows[k]
            while i < len(seq):
                m = seq[i]
                if arrive[m] < 0:
                    p = pickup[m]
                    if explicit is not None:
                        r = explicit.get(m, -1)
                        travel = row[r0 + r] + refill + dist[r0 + r][p] if r >= 0 else row[p]
                    elif q + d_plus[m] > caps[k] or q < d_minus[m]:
                        r = prow[p]
                        travel = vrow[p]
                    else:
                        r, travel = -1, row[p]
                    if r >= 0:
                        q = caps[k] - d_plus[m]
                    arrive[m] = t + travel
                    if q + d_plus[m] > caps[k] or q < d_minus[m]:
                        violations.append(f"AGV {k} task {m}: stock {q} cannot serve it")
                if ready[m] < 0:
                    waiting[m] = k
                    break
                dep = arrive[m] if arrive[m] > ready[m] else ready[m]
                t = dep + dist[pickup[m]][delivery[m]]
                delivered[m] = t
                q -= d_minus[m]
                q_after[m] = q
                nxt = downstream[m]
                if nxt >= 0 and in_plan[nxt]:
                    heapq.heappush(events, (t, nxt))
                dl = delivery[m]
                row, vrow, prow = dist[dl], via_cost[dl], via_point[dl]
                i += 1
            idx[k], t_agent[k], stock[k] = i, t, q
            rows[k], vrows[k], prows[k] = row, vrow, prow

        def process(m: int) -> None:
            s = pickup[m]
            st = free[s] if free[s] > input_time[m] else input_time[m]
            start[m] = st
            ready[m] = free[s] = st + t_p[m]
            k = waiting.pop(m, -1)
            if k >= 0:
                advance(k)

        for k in range(len(seqs)):
            advance(k)
        while events:
            t, m = heapq.heappop(events)
            input_time[m] = t
            s = pickup[m]
            if s not in orders:
                process(m)
                continue
            order = orders[s]
            while order_next[s] < len(order) and input_time[order[order_next[s]]] >= 0:
                j = order[order_next[s]]
                order_next[s] += 1
                process(j)
        stuck = any(idx[k] < len(seqs[k]) for k in range(len(seqs)))
        makespan = max((delivered[m] for seq in seqs for m in seq), default=0)
        for seq in seqs:
            for m in seq:
                if delivered[m] >= 0 and delivered[m] - a.deadline[m] > a.tau[m]:
                    violations.append(f"task {m}: tardiness beyond tau")
        return TrueTimes(
            makespan=makespan,
            start=start,
            ready=ready,
            delivered=delivered,
            stock_after=q_after,
            violations=violations,
            deadlock=["deadlock"] if stuck else [],
        )


def true_times(inst: Instance, plan: Plan, state: EvalState | None) -> TrueTimes:
    """Run the one evaluator (``instances.evaluate``) without building a ``Schedule``.

    Building the Schedule's 240 ``TaskTimes`` objects costs twice the event pass itself, and
    the search needs only these lists; ``test_incremental`` checks they equal ``evaluate``'s.
    """
    raw = _evaluator_pass(inst, plan, state)
    return TrueTimes(
        makespan=raw.makespan,
        start=raw.start,
        ready=raw.ready,
        delivered=raw.delivered,
        stock_after=raw.stock_after,
        violations=raw.violations,
        deadlock=raw.deadlock,
    )


class SeqTimer:
    """Per-instance constants for timing single sequences (see the module docstring)."""

    def __init__(self, inst: Instance, state: EvalState | None) -> None:
        a = inst.arrays
        self.pickup, self.delivery = a.pickup, a.delivery
        self.d_plus, self.d_minus = a.d_plus, a.d_minus
        self.dist, self.via_cost = a.dist, a.via_cost
        self.limit = [a.deadline[m] + a.tau[m] for m in range(inst.n_tasks)]
        self.leg = [a.dist[a.pickup[m]][a.delivery[m]] for m in range(inst.n_tasks)]
        self.t_p = a.t_p
        self.caps = [ag.capacity for ag in inst.agents]
        rows, vrows, prows = origin_rows(inst, state)
        self.rows, self.vrows, self.prows = rows, vrows, prows
        self.via_point = a.via_point
        self.no_force = [False] * inst.n_tasks
        if state is None:
            self.t0 = [0] * inst.n_agents
            self.q0 = [ag.stock for ag in inst.agents]
        else:
            self.t0, self.q0 = list(state.agent_time), list(state.agent_stock)

    def prefix(
        self, k: int, seq: list[int], i: int, deliv: list[int], qafter: list[int]
    ) -> tuple[int, int, list[int], list[int]]:
        """``(t, q, dist_row, via_row)`` of AGV k just after position ``i - 1`` of ``seq``."""
        if i == 0:
            return self.t0[k], self.q0[k], self.rows[k], self.vrows[k]
        prev = seq[i - 1]
        dl = self.delivery[prev]
        return deliv[prev], qafter[prev], self.dist[dl], self.via_cost[dl]

    def retime(
        self,
        k: int,
        seq: list[int],
        i: int,
        ready: list[int],
        deliv: list[int],
        qafter: list[int],
        forced: list[bool] | None = None,
    ) -> None:
        """Re-time ``seq[i:]`` in place (``deliv``/``qafter`` are per-task arrays).

        ``forced[j]`` makes the AGV resupply before j even when its stock would do.
        """
        force = self.no_force if forced is None else forced
        t, q, row, vrow = self.prefix(k, seq, i, deliv, qafter)
        cap = self.caps[k]
        pickup, delivery, dp, dm, leg = (
            self.pickup,
            self.delivery,
            self.d_plus,
            self.d_minus,
            self.leg,
        )
        for j in seq[i:]:
            p = pickup[j]
            if force[j] or q + dp[j] > cap or q < dm[j]:
                t += vrow[p]
                q = cap - dp[j]
            else:
                t += row[p]
            r = ready[j]
            t = (t if t > r else r) + leg[j]
            q -= dm[j]
            deliv[j], qafter[j] = t, q
            dl = delivery[j]
            row, vrow = self.dist[dl], self.via_cost[dl]

    def resupply_map(self, seqs: list[list[int]], forced: list[bool]) -> dict[int, int]:
        """Explicit resupply visits: before every task that is ``forced`` or needs one, at
        the point of least detour (the evaluator's own choice when it resupplies by need)."""
        out: dict[int, int] = {}
        dp, dm = self.d_plus, self.d_minus
        for k, seq in enumerate(seqs):
            q, cap, prow = self.q0[k], self.caps[k], self.prows[k]
            for j in seq:
                if forced[j] or q + dp[j] > cap or q < dm[j]:
                    out[j] = prow[self.pickup[j]]
                    q = cap - dp[j]
                q -= dm[j]
                prow = self.via_point[self.delivery[j]]
        return out

    def try_insert(
        self,
        k: int,
        seq: list[int],
        i: int,
        m: int,
        ready_m: int,
        est: Estimates,
        others: int,
        penalty: float,
        bound: tuple[float, int] | None,
    ) -> tuple[float, int, int] | None:
        """Estimated ``(cost, tie, t_m)`` of inserting m before position ``i`` of AGV k's ``seq``.

        ``cost = max(new end of seq, others) + penalty * (added tardiness beyond tau)`` with
        ``others`` the latest end of the other AGVs; ``tie`` = m's delivery + the delay added
        to the later tasks of ``seq``. Nothing is modified. The pass stops early once a later
        task is back on its old time with its old stock (from there on nothing changes), and
        gives up (``None``) once the partial cost reaches ``bound``; the partial cost is a
        lower bound unless an insertion makes a later task earlier, which only a changed
        resupply can do, so this pruning is part of the heuristic.
        """
        ready, deliv, qafter, upstream = est.ready, est.deliv, est.qafter, est.upstream
        force = est.forced if est.forced is not None else self.no_force
        t, q, row, vrow = self.prefix(k, seq, i, deliv, qafter)
        cap = self.caps[k]
        pickup, delivery, dp, dm = self.pickup, self.delivery, self.d_plus, self.d_minus
        leg, limit, t_p = self.leg, self.limit, self.t_p
        p = pickup[m]
        if force[m] or q + dp[m] > cap or q < dm[m]:
            t += vrow[p]
            q = cap - dp[m]
        else:
            t += row[p]
        t = (t if t > ready_m else ready_m) + leg[m]
        q -= dm[m]
        t_m = t
        excess = t - limit[m] if t > limit[m] else 0
        shift = 0
        old_end = deliv[seq[-1]] if seq else 0
        floor = others if others > old_end else old_end
        end = t
        if bound is not None and ((t if t > floor else floor) + penalty * excess, t_m) >= bound:
            return None
        dl = delivery[m]
        row, vrow = self.dist[dl], self.via_cost[dl]
        for pos in range(i, len(seq)):
            j = seq[pos]
            pj = pickup[j]
            if force[j] or q + dp[j] > cap or q < dm[j]:
                t += vrow[pj]
                q = cap - dp[j]
            else:
                t += row[pj]
            r = ready[j]
            if upstream[j] == m and t_m + t_p[j] > r:
                r = t_m + t_p[j]  # lower bound: j's input is m's delivery
            t = (t if t > r else r) + leg[j]
            q -= dm[j]
            old = deliv[j]
            shift += t - old
            lj = limit[j]
            excess += (t - lj if t > lj else 0) - (old - lj if old > lj else 0)
            if t == old and q == qafter[j]:
                end = old_end
                break
            end = t
            if (
                bound is not None
                and (
                    (t if t > floor else floor) + penalty * excess,
                    t_m + shift,
                )
                >= bound
            ):
                return None
            dl = delivery[j]
            row, vrow = self.dist[dl], self.via_cost[dl]
        return (end if end > others else others) + penalty * excess, t_m + shift, t_m


@dataclass(frozen=True, slots=True)
class Estimates:
    """The per-task estimate lists :meth:`SeqTimer.try_insert` reads."""

    ready: list[int]
    deliv: list[int]
    qafter: list[int]
    upstream: list[int]
    forced: list[bool] | None = None


def fcfs_ready(jobs: list[tuple[int, int, int]], input_m: int, m: int, t_p: int) -> int:
    """First-come-first-served ready time of m at a station with ``jobs`` (input, id, ready).

    In FCFS order ready times increase, so the station is free when the last job whose input
    comes before m's (ties by id) is ready.
    """
    free = 0
    for inp, j, r in jobs:
        if (inp < input_m or (inp == input_m and j < m)) and r > free:
            free = r
    return (free if free > input_m else input_m) + t_p
