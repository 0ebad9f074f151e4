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

from dataclasses import replace
from typing import NamedTuple

from instances.evaluate import EvalState, EvalTimes, evaluate_times, origin_rows
from instances.model import Instance
from instances.plan import Plan

NEG = float("-inf")
POS = float("inf")


PlanKey = tuple[object, ...]
MEMO_SIZE = 256  # plans; a tiny solve re-times the same plan 35-70% of the time, mostly recent


class FastEvaluator:
    """Times plans from one starting point with the one evaluator pass (no ``Schedule``).

    ``inputs`` adds known input times (as ``state.input_time`` does) for tasks whose upstream
    is not in the plan, so that a partial plan can be timed; it needs a state. The same
    state object is passed on every call, so the evaluator's memo of the AGVs' origin rows
    (keyed on the state object) is hit.

    The pass is a pure function of the plan, so the times of the last ``memo_size`` plans
    are kept (default ``MEMO_SIZE``; 0: none): a search proposes a plan it has timed before
    (a repair that puts the tasks back where they were, a station order tried again) 35-70%
    of the time in a tiny solve. The times returned are then the kept object itself:
    callers read them, never write.
    """

    def __init__(
        self, inst: Instance, state: EvalState | None, memo_size: int | None = None
    ) -> None:
        self.inst, self.state = inst, state
        self.memo_size = MEMO_SIZE if memo_size is None else memo_size
        self._memo: dict[PlanKey, EvalTimes] = {}

    def __call__(self, plan: Plan, inputs: dict[int, int] | None = None) -> EvalTimes:
        state = self.state
        if inputs:
            if state is None:
                raise ValueError("timing a partial plan needs a state")
            state = replace(state, input_time={**state.input_time, **inputs})
        if inputs or self.memo_size == 0:  # a one-off state, or no memo
            return evaluate_times(self.inst, plan, state)
        memo, key = self._memo, plan_key(plan)
        times = memo.pop(key, None)
        if times is None:
            times = evaluate_times(self.inst, plan, state)
            if len(memo) >= self.memo_size:
                del memo[next(iter(memo))]  # the least recently used (dicts keep order)
        memo[key] = times
        return times


def plan_key(plan: Plan) -> PlanKey:
    """What the evaluator reads of a plan, hashable. Equal keys mean equal plans; dicts
    filled in another order give another key (a memo miss, never a wrong hit)."""
    res, orders = plan.resupply, plan.station_orders
    return (
        plan.sequences,
        None if res is None else tuple(res.items()),
        None if orders is None else tuple(orders.items()),
    )


class SeqTimer:
    """Per-instance constants for timing single sequences (see the module docstring)."""

    def __init__(self, inst: Instance, state: EvalState | None) -> None:
        a = inst.arrays
        self.pickup, self.delivery = a.pickup, a.delivery
        self.d_plus, self.d_minus = a.d_plus, a.d_minus
        self.dist, self.via_cost = a.dist, a.via_cost
        self.limit = [a.deadline[m] + a.tau[m] for m in range(inst.n_tasks)]
        self.leg = a.leg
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
        dist, via_cost = self.dist, self.via_cost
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
            row, vrow = dist[dl], via_cost[dl]

    def resupply_map(self, seqs: list[list[int]], forced: list[bool]) -> dict[int, int]:
        """Explicit resupply visits: before every task that is ``forced`` or needs one, at
        the point of least detour (the evaluator's own choice when it resupplies by need)."""
        out: dict[int, int] = {}
        dp, dm, pickup, delivery, via_point = (
            self.d_plus, self.d_minus, self.pickup, self.delivery, self.via_point,
        )  # fmt: skip
        for k, seq in enumerate(seqs):
            q, cap, prow = self.q0[k], self.caps[k], self.prows[k]
            for j in seq:
                if forced[j] or q + dp[j] > cap or q < dm[j]:
                    out[j] = prow[pickup[j]]
                    q = cap - dp[j]
                q -= dm[j]
                prow = via_point[delivery[j]]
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
        ready, deliv, qafter, upstream, forced = est
        force = forced if forced is not None else self.no_force
        t, q, row, vrow = self.prefix(k, seq, i, deliv, qafter)
        cap = self.caps[k]
        pickup, delivery, dp, dm = self.pickup, self.delivery, self.d_plus, self.d_minus
        leg, limit, t_p, dist, via_cost = self.leg, self.limit, self.t_p, self.dist, self.via_cost
        prune = bound is not None
        b0, b1 = bound if bound is not None else (0.0, 0)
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
        if prune:
            c = (t if t > floor else floor) + penalty * excess
            if c > b0 or (c == b0 and t_m >= b1):  # (c, t_m) >= bound
                return None
        dl = delivery[m]
        row, vrow = dist[dl], via_cost[dl]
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
            if prune:
                c = (t if t > floor else floor) + penalty * excess
                if c > b0 or (c == b0 and t_m + shift >= b1):
                    return None
            dl = delivery[j]
            row, vrow = dist[dl], via_cost[dl]
        return (end if end > others else others) + penalty * excess, t_m + shift, t_m


class Estimates(NamedTuple):
    """The per-task estimate lists :meth:`SeqTimer.try_insert` reads (a tuple: it is built
    for every insertion)."""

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
