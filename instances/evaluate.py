"""The evaluator: the one definition of a plan's *estimated* times (DESIGN section 5).

Every AGV follows shortest paths and ignores the others. The pass is discrete-event: input
arrivals at stations are processed in time order (ties by task id), which fixes the
first-come-first-served processing order; stations with an explicit order in the plan
follow it instead. An AGV advances through its sequence whenever the product of its next
task is ready:

    PT_m  = max(PT_prev_at_station, IN_m) + t_p_m           (paper eq. 2)
    dep_m = max(AT_pickup_m, PT_m)                           (eq. 1: wait at the pickup)
    AT_m  = dep_m + dist(pickup_m, delivery_m)

where ``IN_m`` is the upstream task's delivery time, or the batch release for stage 1.
A task with a final operation (``t_final > 0``) is then a job at its delivery station with
input ``AT_m``: ``FS_m = max(free, AT_m)``, ``FE_m = FS_m + t_final``; it needs no AGV, and
the makespan is the latest of every ``AT_m`` and ``FE_m``. In the event heap a final
operation's key is ``n + m`` (so at equal times it comes after every transport's job).
A plan whose waits form a cycle is reported infeasible with the cycle named.
"""

from __future__ import annotations

import heapq
from dataclasses import dataclass

import numpy as np

from instances.errors import InputError
from instances.model import UNREACHABLE, Instance
from instances.plan import Plan, Schedule, TaskTimes


@dataclass(frozen=True)
class EvalState:
    """A mid-episode starting point for the evaluator (used by online re-planning).

    ``agent_time[k]``/``agent_cell[k]``/``agent_stock[k]`` say when, where and with what
    stock AGV k becomes free. ``input_time`` gives the known input arrival of tasks whose
    upstream is no longer in the plan; ``station_free[s]`` when station s ends its current job.
    """

    agent_time: tuple[int, ...]
    agent_cell: tuple[tuple[int, int], ...]
    agent_stock: tuple[int, ...]
    input_time: dict[int, int]
    station_free: tuple[int, ...]


@dataclass(slots=True)
class EvalTimes:
    """The evaluator's per-task times as plain lists (-1 for tasks not in the plan): what
    search loops read, without the cost of building a :class:`Schedule`."""

    arrive: list[int]
    start: list[int]
    ready: list[int]
    depart: list[int]
    delivered: list[int]
    resupply: list[int]
    stock_before: list[int]
    stock_after: list[int]
    violations: list[str]
    deadlock: list[str]
    makespan: int
    final_start: list[int]
    final_end: list[int]

    @property
    def feasible(self) -> bool:
        return not self.violations and not self.deadlock


def initial_state(inst: Instance) -> EvalState:
    """The instance's own start (time 0, start cells and stocks) as an :class:`EvalState`."""
    return EvalState(
        agent_time=(0,) * inst.n_agents,
        agent_cell=tuple(a.start for a in inst.agents),
        agent_stock=tuple(a.stock for a in inst.agents),
        input_time={},
        station_free=(0,) * inst.n_stations,
    )


def check_plan(inst: Instance, plan: Plan, tasks: set[int] | None = None) -> None:
    """Raise :class:`InputError` if the plan names unknown AGVs/tasks or misses/repeats tasks."""
    if len(plan.sequences) != inst.n_agents:
        raise InputError(
            f"plan has {len(plan.sequences)} sequences for {inst.n_agents} AGVs", field="sequences"
        )
    expected = set(range(inst.n_tasks)) if tasks is None else tasks
    seen: set[int] = set()
    for k, seq in enumerate(plan.sequences):
        for t in seq:
            if t not in expected:
                raise InputError(f"unknown task {t}", field=f"sequences[{k}]")
            if t in seen:
                raise InputError(f"task {t} appears twice", field=f"sequences[{k}]")
            seen.add(t)
    if seen != expected:
        missing = sorted(expected - seen)[:5]
        raise InputError(f"tasks {missing} are not assigned", field="sequences")
    for t, r in (plan.resupply or {}).items():
        if t not in expected or not 0 <= r < inst.n_resupply:
            raise InputError(
                f"resupply entry {t} -> {r} names an unknown task or point", field="resupply"
            )
    for s, order in (plan.station_orders or {}).items():
        if not 0 <= s < inst.n_stations:
            raise InputError(f"unknown station {s}", field="station_orders")
        want = sorted(t for t in inst.station_jobs[s] if t in expected)
        if sorted(order) != want:
            raise InputError(
                f"station {s} order must list exactly its tasks {want}",
                field=f"station_orders[{s}]",
            )


def evaluate(
    inst: Instance, plan: Plan, state: EvalState | None = None, check: bool = True
) -> Schedule:
    """Estimated schedule of ``plan``; see the module docstring for the semantics."""
    tasks = {t for seq in plan.sequences for t in seq}
    if check:
        check_plan(inst, plan, tasks if state is not None else None)
    raw = evaluate_times(inst, plan, state)
    a = inst.arrays
    times = tuple(
        TaskTimes(
            task=m,
            agent=k,
            arrive_pickup=raw.arrive[m],
            start_processing=raw.start[m],
            ready=raw.ready[m],
            depart_pickup=raw.depart[m],
            delivered=raw.delivered[m],
            resupply=raw.resupply[m],
            stock_before=raw.stock_before[m],
            stock_after=raw.stock_after[m],
            tardiness=max(0, raw.delivered[m] - a.deadline[m]) if raw.delivered[m] >= 0 else -1,
            final_start=raw.final_start[m],
            final_end=raw.final_end[m],
        )
        for k, seq in enumerate(plan.sequences)
        for m in seq
    )
    times = tuple(sorted(times, key=lambda t: t.task))
    ok = not raw.violations and not raw.deadlock
    return Schedule(
        plan=plan,
        times=times,
        makespan=raw.makespan,
        feasible=ok,
        violations=tuple(raw.violations),
        deadlock=tuple(raw.deadlock),
    )


def estimated_makespan(
    inst: Instance, plan: Plan, state: EvalState | None = None
) -> tuple[int, bool]:
    """``(makespan, feasible)`` without building a :class:`Schedule` (for search loops)."""
    raw = evaluate_times(inst, plan, state)
    return raw.makespan, not raw.violations and not raw.deadlock


Rows = list[list[int]]
_ORIGIN_MEMO: list[tuple[Instance, EvalState | None, tuple[Rows, Rows, Rows]]] = []
_ORIGIN_MEMO_SIZE = 8


def cut_schedule(inst: Instance, schedule: Schedule, cut: int) -> tuple[EvalState, list[int]]:
    """The state at time ``cut`` of a (deadlock-free) schedule, and the tasks left to plan.

    Tasks picked up by ``cut`` (``depart_pickup <= cut``) are done; each AGV is then free at
    the later of ``cut`` and its last done delivery, at the first access cell of that
    delivery station (its start cell if it did nothing). Stations are busy until the last
    done task's ready time; left tasks whose upstream is done get its delivery as input.
    """
    times = {t.task: t for t in schedule.times}
    done = {m for m, t in times.items() if t.depart_pickup <= cut}
    cells, when, stock = [], [], []
    for k, seq in enumerate(schedule.plan.sequences):
        mine = [m for m in seq if m in done]
        if mine:
            last = times[mine[-1]]
            cells.append(inst.access_cells[inst.tasks[last.task].delivery][0])
            when.append(max(cut, last.delivered))
            stock.append(last.stock_after)
        else:
            cells.append(inst.agents[k].start)
            when.append(cut)
            stock.append(inst.agents[k].stock)
    free = [0] * inst.n_stations
    for m in done:
        s = inst.tasks[m].pickup
        free[s] = max(free[s], times[m].ready)
    left = sorted(set(times) - done)
    inputs = {
        m: times[up].delivered
        for m in left
        if (up := inst.tasks[m].upstream) is not None and up in done
    }
    state = EvalState(
        agent_time=tuple(when),
        agent_cell=tuple(cells),
        agent_stock=tuple(stock),
        input_time=inputs,
        station_free=tuple(free),
    )
    return state, left


def origin_rows(inst: Instance, state: EvalState | None) -> tuple[Rows, Rows, Rows]:
    """Per AGV: distance row, resupply-detour cost row and point row from where it starts.

    From a state cell c: ``d[n] = min over cells x of node n of cell_dist[c, x]`` for the
    targets n (stations, resupply points); columns of AGV start nodes are UNREACHABLE (nothing
    travels to a start, and filling them would cost one BFS per AGV),
    ``via[n] = min_u d[u] + refill + dist[u, n]`` over resupply nodes u (first argmin is the
    point). Without a state the rows are the start nodes'. Results for the last few (inst,
    state) objects are memoised (the instance's start included), since a search evaluates
    thousands of plans from one state; callers get fresh outer lists.
    """
    for m_inst, m_state, rows in _ORIGIN_MEMO:
        if m_inst is inst and m_state is state:
            return list(rows[0]), list(rows[1]), list(rows[2])
    rows = _start_rows(inst) if state is None else _state_rows(inst, state)
    _ORIGIN_MEMO.append((inst, state, rows))
    if len(_ORIGIN_MEMO) > _ORIGIN_MEMO_SIZE:
        del _ORIGIN_MEMO[0]
    return list(rows[0]), list(rows[1]), list(rows[2])


def _start_rows(inst: Instance) -> tuple[Rows, Rows, Rows]:
    a = inst.arrays
    nodes = [inst.start_node(k) for k in range(inst.n_agents)]
    return (
        [a.dist[n] for n in nodes],
        [a.via_cost[n] for n in nodes],
        [a.via_point[n] for n in nodes],
    )


def _state_rows(inst: Instance, state: EvalState) -> tuple[Rows, Rows, Rows]:
    src = np.array([inst.flat(c) for c in state.agent_cell], dtype=np.int64)
    d = np.full((len(src), len(inst.node_cells)), UNREACHABLE, dtype=np.int64)
    for n in range(inst.n_targets):  # targets only: an AGV never heads for another's start
        d[:, n] = inst.node_field(n)[src]
    r0, n_r = inst.n_stations, inst.n_resupply
    if n_r == 0:
        via = np.full_like(d, UNREACHABLE)
        point = np.full_like(d, -1)
    else:
        legs = d[:, r0 : r0 + n_r][:, :, None] + inst.dist[r0 : r0 + n_r, :][None, :, :]
        via = legs.min(axis=1) + inst.refill_time
        point = legs.argmin(axis=1)
    return d.tolist(), via.tolist(), point.tolist()


def evaluate_times(inst: Instance, plan: Plan, state: EvalState | None = None) -> EvalTimes:
    """The event pass behind :func:`evaluate`; the plan is not checked."""
    a = inst.arrays
    n = inst.n_tasks
    pickup, delivery, t_p, leg = a.pickup, a.delivery, a.t_p, a.leg
    d_plus, d_minus, dist = a.d_plus, a.d_minus, a.dist
    via_cost, via_point, downstream = a.via_cost, a.via_point, a.downstream
    r0 = inst.n_stations
    refill = inst.refill_time
    explicit_resupply = plan.resupply
    orders = _order_keys(inst, plan.station_orders or {})
    t_final = a.t_final

    arrive, start, ready = [-1] * n, [-1] * n, [-1] * n
    depart, delivered, resupply = [-1] * n, [-1] * n, [-1] * n
    q_before, q_after = [-1] * n, [-1] * n
    violations: list[str] = []

    seqs = plan.sequences
    n_agents = len(seqs)
    caps = [ag.capacity for ag in inst.agents]
    if state is None:
        t_agent = [0] * n_agents
        stock = [ag.stock for ag in inst.agents]
        free = [0] * inst.n_stations
    else:
        t_agent = list(state.agent_time)
        stock = list(state.agent_stock)
        free = list(state.station_free)
    rows, vrows, prows = origin_rows(inst, state)
    idx = [0] * n_agents
    waiting: dict[int, int] = {}
    input_time = [-1] * (2 * n)  # key m: m's input at its pickup; n + m: its final operation's
    fin_start, fin_end = [-1] * n, [-1] * n
    order_next = dict.fromkeys(orders, 0)
    in_plan = [False] * n
    for seq in seqs:
        for m in seq:
            in_plan[m] = True
    events = _first_events(inst, seqs, in_plan, state)
    push, pop = heapq.heappush, heapq.heappop

    def advance(k: int) -> None:
        seq = seqs[k]
        i, n_seq = idx[k], len(seq)
        t, q, cap = t_agent[k], stock[k], caps[k]
        row, vrow, prow = rows[k], vrows[k], prows[k]
        while i < n_seq:
            m = seq[i]
            dp, dm = d_plus[m], d_minus[m]
            if arrive[m] < 0:
                p = pickup[m]
                if explicit_resupply is not None:
                    r = explicit_resupply.get(m, -1)
                    travel = row[r0 + r] + refill + dist[r0 + r][p] if r >= 0 else row[p]
                elif q + dp > cap or q < dm:
                    r = prow[p]
                    travel = vrow[p]
                else:
                    r, travel = -1, row[p]
                if r >= 0:
                    q = cap - dp
                resupply[m] = r
                arrive[m] = t + travel
                q_before[m] = q
                if q + dp > cap or q < dm:
                    violations.append(
                        f"AGV {k} task {m}: stock {q} cannot serve it "
                        f"(d_plus {dp}, d_minus {dm}, cap {cap})"
                    )
            at, rd = arrive[m], ready[m]
            if rd < 0:
                waiting[m] = k
                break
            dep = at if at > rd else rd
            depart[m] = dep
            t = dep + leg[m]
            delivered[m] = t
            q -= dm
            q_after[m] = q
            nxt = downstream[m]
            if nxt >= 0 and in_plan[nxt]:
                push(events, (t, nxt))
            if t_final[m]:
                push(events, (t, n + m))
            dl = delivery[m]
            row, vrow, prow = dist[dl], via_cost[dl], via_point[dl]
            i += 1
        idx[k], t_agent[k], stock[k] = i, t, q
        rows[k], vrows[k], prows[k] = row, vrow, prow

    def process(key: int) -> None:
        if key >= n:  # a final operation: no AGV waits for it
            m = key - n
            s = delivery[m]
            f, inp = free[s], input_time[key]
            fin_start[m] = st = f if f > inp else inp
            fin_end[m] = free[s] = st + t_final[m]
            return
        m = key
        s = pickup[m]
        f, inp = free[s], input_time[m]
        st = f if f > inp else inp
        start[m] = st
        ready[m] = free[s] = st + t_p[m]
        k = waiting.pop(m, -1)
        if k >= 0:
            advance(k)

    for k in range(n_agents):
        advance(k)
    while events:
        t, m = pop(events)
        input_time[m] = t
        s = pickup[m] if m < n else delivery[m - n]
        order = orders.get(s)
        if order is None:
            process(m)
            continue
        nxt_i, n_order = order_next[s], len(order)
        while nxt_i < n_order and input_time[order[nxt_i]] >= 0:
            order_next[s] = nxt_i + 1
            process(order[nxt_i])
            nxt_i += 1

    if any(i < len(seq) for i, seq in zip(idx, seqs, strict=True)):
        deadlock = _describe_deadlock(inst, plan, idx, waiting, input_time, orders, order_next)
    else:
        deadlock = []
    makespan = -1  # the latest delivery of the plan's tasks (-1: none delivered)
    deadline, tau = a.deadline, a.tau
    for seq in seqs:
        for m in seq:
            dm = delivered[m]
            if dm > makespan:
                makespan = dm
            if dm >= 0 and dm - deadline[m] > tau[m]:
                violations.append(f"task {m}: tardiness {dm - deadline[m]} > tau {tau[m]}")
            if fin_end[m] > makespan:
                makespan = fin_end[m]
            elif dm >= 0 and t_final[m] and fin_end[m] < 0:  # an order that leaves it out
                violations.append(f"task {m}: final operation never processed")
    if not any(seqs):
        makespan = 0
    return EvalTimes(
        arrive,
        start,
        ready,
        depart,
        delivered,
        resupply,
        q_before,
        q_after,
        violations,
        deadlock,
        makespan,
        fin_start,
        fin_end,
    )


def _order_keys(inst: Instance, orders: dict[int, tuple[int, ...]]) -> dict[int, tuple[int, ...]]:
    """Station orders as event keys: a task picked up at the station is its id, a final
    operation there ``n + id`` (a task's pickup and delivery differ, so the id is enough)."""
    if not inst.has_final:
        return orders
    n, pickup = inst.n_tasks, inst.arrays.pickup
    return {s: tuple(m if pickup[m] == s else n + m for m in o) for s, o in orders.items()}


def _first_events(
    inst: Instance, seqs: tuple[tuple[int, ...], ...], in_plan: list[bool], state: EvalState | None
) -> list[tuple[int, int]]:
    """The heap of the input arrivals known before the pass: ``(time, task)``."""
    a = inst.arrays
    events: list[tuple[int, int]] = []
    if state is None:
        for m in range(inst.n_tasks):
            if a.upstream[m] < 0:
                events.append((a.release[m], m))
    else:
        for seq in seqs:
            for m in seq:
                up = a.upstream[m]
                if m in state.input_time:
                    if up >= 0 and in_plan[up]:
                        raise InputError(
                            f"task {m}: input time given but upstream {up} is in the plan too",
                            field="state.input_time",
                        )
                    events.append((state.input_time[m], m))
                elif up < 0:
                    events.append((a.release[m], m))
                elif not in_plan[up]:
                    raise InputError(
                        f"task {m}: upstream {up} is not in the plan and its "
                        "delivery time is not given",
                        field="state.input_time",
                    )
    heapq.heapify(events)
    return events


def _describe_deadlock(
    inst: Instance,
    plan: Plan,
    idx: list[int],
    waiting: dict[int, int],
    input_time: list[int],
    orders: dict[int, tuple[int, ...]],
    order_next: dict[int, int],
) -> list[str]:
    """Name a cycle of waits among AGVs that could not finish, or [] if all finished."""
    blocked = {
        k: plan.sequences[k][idx[k]]
        for k in range(len(plan.sequences))
        if idx[k] < len(plan.sequences[k])
    }
    if not blocked:
        return []
    agent_of = plan.agent_of()
    up = inst.arrays.upstream

    n = inst.n_tasks

    def blocker(m: int) -> tuple[int, str]:
        """The AGV holding what task m waits for, and why."""
        s = inst.arrays.pickup[m]
        if input_time[m] < 0:
            u = up[m]
            return agent_of.get(u, -1), f"task {m} needs task {u} delivered"
        j = orders[s][order_next[s]]
        if j >= n:  # a final operation, waiting for its own task's delivery
            j -= n
            return (
                agent_of.get(j, -1),
                f"task {m} queued at station {s} behind the final operation of task {j}, "
                f"which needs task {j} delivered",
            )
        return (
            agent_of.get(up[j], -1),
            f"task {m} queued at station {s} behind task {j}, which needs task {up[j]}",
        )

    k = next(iter(blocked))
    path: list[int] = []
    reasons: list[str] = []
    while k in blocked and k not in path:
        path.append(k)
        k2, why = blocker(blocked[k])
        reasons.append(f"AGV {path[-1]} waits: {why} (held by AGV {k2})")
        k = k2
    if k in path:
        cycle = reasons[path.index(k) :]
        return ["deadlock: " + "; ".join(cycle)]
    return ["deadlock: " + "; ".join(reasons)]
