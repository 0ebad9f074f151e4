"""A constructive baseline: earliest-completion append, tasks taken in (release, mu, id) order.

Each task goes to the AGV that would deliver it earliest if appended to its sequence. Taking
tasks by (release, mu) keeps every sequence consistent with the line precedences, so the
plan can never deadlock (a wait cycle would need a strictly decreasing key around it).
"""

from __future__ import annotations

import time

from instances.evaluate import EvalState, evaluate, origin_rows
from instances.model import Instance
from instances.plan import Plan
from instances.result import Result


def greedy_plan(
    inst: Instance, tasks: list[int] | None = None, state: EvalState | None = None
) -> Plan:
    """Greedy plan over ``tasks`` (all by default), optionally from a mid-episode ``state``."""
    a = inst.arrays
    todo = sorted(
        range(inst.n_tasks) if tasks is None else tasks, key=lambda m: (a.release[m], a.mu[m], m)
    )
    dist, pickup, delivery = a.dist, a.pickup, a.delivery
    k_n = inst.n_agents
    rows, vrows, _ = origin_rows(inst, state)
    if state is None:
        t_free, stock = [0] * k_n, [ag.stock for ag in inst.agents]
        station_free, known = [0] * inst.n_stations, {}
    else:
        t_free, stock = list(state.agent_time), list(state.agent_stock)
        station_free, known = list(state.station_free), dict(state.input_time)
    done_at = [-1] * inst.n_tasks
    seqs: list[list[int]] = [[] for _ in range(k_n)]
    for m in todo:
        up = a.upstream[m]
        if m in known:
            inp = known[m]
        elif up < 0:
            inp = a.release[m]
        else:
            inp = max(done_at[up], a.release[m])
        p = pickup[m]
        ready = max(station_free[p], inp) + a.t_p[m]
        best: tuple[int, int, int] | None = None
        for k in range(k_n):
            cap, q = inst.agents[k].capacity, stock[k]
            if q + a.d_plus[m] > cap or q < a.d_minus[m]:
                travel, q = vrows[k][p], cap - a.d_plus[m]
            else:
                travel = rows[k][p]
            t = max(t_free[k] + travel, ready) + dist[p][delivery[m]]
            if best is None or t < best[0]:
                best = (t, k, q)
        assert best is not None
        t, k, q = best
        seqs[k].append(m)
        station_free[p] = ready
        done_at[m] = t
        t_free[k], stock[k] = t, q - a.d_minus[m]
        rows[k], vrows[k] = dist[delivery[m]], a.via_cost[delivery[m]]
    return Plan.of(seqs)


def solve_greedy(inst: Instance) -> Result:
    t0 = time.perf_counter()
    sched = evaluate(inst, greedy_plan(inst))
    return Result.of_schedule("greedy", sched, time.perf_counter() - t0)
