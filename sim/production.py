"""Production on the floor: stations (FCFS, eqs. 1-2), AGV task queues, payload and resupply.

Each slot ``t`` (AGV positions at slot t known) :meth:`Production.begin_slot` runs, in order:

1. batch releases at t: stage-1 inputs arrive; the task assigner is called on every task
   released and not yet picked up (tasks already picked up stay with their AGV);
2. AGV events at t: arrival at a resupply point sets ``q = cap - d_plus`` (then ``refill``
   slots there); at the pickup the AGV waits until ``PT_m`` and picks up (eq. 1); at the
   delivery the task completes, ``q -= d_minus``, and the downstream input arrives;
3. stations free at t start their next job: FCFS by input arrival, ties by task id, or the
   plan's explicit order; ``PT_m = start + t_p`` with ``start = max(free, input)`` (eq. 2).

Resupply rules are the evaluator's: before heading to a pickup, an AGV whose stock cannot
serve the task (``q + d_plus > cap`` or ``q < d_minus``) visits the resupply point of least
detour from where it is (or the plan's explicit point).
"""

from __future__ import annotations

import heapq
import time
from collections import deque
from dataclasses import dataclass, field
from enum import IntEnum
from typing import Any

import numpy as np

from instances.errors import InputError
from instances.evaluate import EvalState, check_plan
from instances.greedy import greedy_plan
from instances.model import Instance
from instances.plan import Plan
from sim.floor import Grid
from sim.protocols import AssignmentRequest, Goal, TaskAssigner

NO_GOAL: frozenset[int] = frozenset()


class Status(IntEnum):
    UNRELEASED = 0
    RELEASED = 1
    PICKED = 2
    DELIVERED = 3


@dataclass(frozen=True, slots=True)
class Leg:
    kind: str  # "resupply" | "pickup" | "delivery"
    task: int
    goals: frozenset[int]
    point: int
    key: int


@dataclass
class TaskRecord:
    """Per-task times as they happened (-1: not yet)."""

    agent: list[int]
    input_time: list[int]
    start: list[int]
    ready: list[int]
    picked: list[int]
    delivered: list[int]
    arrived_pickup: list[int]


@dataclass
class ProductionStats:
    assign_calls: int = 0
    assign_cpu_s: float = 0.0
    resupplies: int = 0
    pickup_wait_slots: int = 0
    stock_violations: int = 0
    events: list[dict[str, Any]] = field(default_factory=list)


class FixedPlanAssigner:
    """Replays a given plan: at each release, the plan restricted to the requested tasks.

    Each AGV keeps the plan's order. The plan must cover every task of the instance.
    """

    def __init__(self, inst: Instance, plan: Plan) -> None:
        check_plan(inst, plan)
        self.plan = plan

    def assign(self, inst: Instance, request: AssignmentRequest, rng: np.random.Generator) -> Plan:
        want = request.tasks
        seqs = [[m for m in seq if m in want] for seq in self.plan.sequences]
        res = self.plan.resupply
        sub = None if res is None else {m: r for m, r in res.items() if m in want}
        return Plan.of(seqs, resupply=sub)


class GreedyAssigner:
    """Earliest-completion append (:func:`instances.greedy.greedy_plan`) from the request's
    state; ignores ``rng``. The default task assigner of :mod:`sim.marl`."""

    def assign(self, inst: Instance, request: AssignmentRequest, rng: np.random.Generator) -> Plan:
        return greedy_plan(inst, tasks=sorted(request.tasks), state=request.state)


class Production:
    """Task, station and AGV-queue state of one episode."""

    def __init__(
        self,
        inst: Instance,
        grid: Grid,
        assigner: TaskAssigner,
        rng: np.random.Generator,
        station_orders: dict[int, tuple[int, ...]] | None = None,
        record: bool = False,
    ) -> None:
        self.inst, self.grid, self.assigner, self.rng = inst, grid, assigner, rng
        self.a = inst.arrays
        n, k_n, s_n = inst.n_tasks, inst.n_agents, inst.n_stations
        self.status = [Status.UNRELEASED] * n
        self.rec = TaskRecord(*([-1] * n for _ in range(7)))
        self.queue: list[deque[int]] = [deque() for _ in range(k_n)]
        self.carrying = [-1] * k_n
        self.stock = [ag.stock for ag in inst.agents]
        self.cap = [ag.capacity for ag in inst.agents]
        self.leg: list[Leg | None] = [None] * k_n
        self.busy_until = [0] * k_n
        self.resupplied_for = [-1] * k_n
        self.hint: dict[int, int] = {}
        self.st_queue: list[list[tuple[int, int]]] = [[] for _ in range(s_n)]
        self.st_free = [0] * s_n
        self.st_last = [-1] * s_n  # task last started at the station
        self.orders = station_orders or {}
        self.order_next = dict.fromkeys(self.orders, 0)
        self.access = [frozenset(inst.flat(c) for c in cells) for cells in inst.access_cells]
        self.res_cells = [inst.flat(c) for c in inst.resupply]
        self.releases = sorted((b.release, b.id) for b in inst.batches)
        self.batch_tasks = {
            b.id: [m for ln in b.lines for m in inst.lines[ln].tasks] for b in inst.batches
        }
        self._next_release = 0
        self.delivered_count = 0
        self.picked_count = 0
        self.stats = ProductionStats()
        self.record = record
        self._keys = 0

    # ------------------------------------------------------------------ slot driver
    def begin_slot(self, t: int, pos: list[int], frozen: list[int]) -> None:
        while self._next_release < len(self.releases) and self.releases[self._next_release][0] <= t:
            _, b = self.releases[self._next_release]
            self._next_release += 1
            self._release(t, b)
            self._assign(t, pos, frozen)
        for k in range(len(pos)):
            self._agv_events(k, t, pos[k])
        for s in range(self.inst.n_stations):
            self._station(s, t)

    def done(self) -> bool:
        return self.delivered_count == self.inst.n_tasks

    @property
    def releases_pending(self) -> bool:
        """Whether a batch is still to be released."""
        return self._next_release < len(self.releases)

    def products_pending(self, t: int, pos: list[int]) -> bool:
        """Whether time alone still changes a product: a station at work with a job queued
        (it starts that job later, which sets its ready time and so a goal's ``latest``), or
        an AGV at its pickup for a product in the making or queued with its input there."""
        if any(f > t and q for f, q in zip(self.st_free, self.st_queue, strict=True)):
            return True
        rec = self.rec
        for k, leg in enumerate(self.leg):
            if leg is not None and leg.kind == "pickup" and pos[k] in leg.goals:
                ready = rec.ready[leg.task]
                if ready > t or (ready < 0 and rec.input_time[leg.task] >= 0):
                    return True
        return False

    def goals(self, t: int) -> list[Goal]:
        out = []
        for k, leg in enumerate(self.leg):
            if leg is None:
                out.append(Goal(NO_GOAL, -1, None, False))
                continue
            hold = self.busy_until[k] > t
            out.append(Goal(leg.goals, leg.key, self._latest(leg), hold))
        return out

    # ------------------------------------------------------------------ releases
    def _release(self, t: int, b: int) -> None:
        for m in self.batch_tasks[b]:
            self.status[m] = Status.RELEASED
            if self.a.upstream[m] < 0:
                self._input(m, t)
        self._log(t, "release", batch=b)

    def _input(self, m: int, t: int) -> None:
        self.rec.input_time[m] = t
        s = self.a.pickup[m]
        heapq.heappush(self.st_queue[s], (t, m))

    def _assign(self, t: int, pos: list[int], frozen: list[int]) -> None:
        tasks = frozenset(m for m, st in enumerate(self.status) if st == Status.RELEASED)
        if not tasks:
            return
        locked = {m: k for k, m in enumerate(self.carrying) if m >= 0}
        state = self.eval_state(t, pos, frozen, tasks)
        req = AssignmentRequest(time=t, state=state, tasks=tasks, locked=locked)
        c0 = time.perf_counter()
        plan = self.assigner.assign(self.inst, req, self.rng)
        self.stats.assign_cpu_s += time.perf_counter() - c0
        self.stats.assign_calls += 1
        check_plan(self.inst, plan, set(tasks))
        if plan.resupply is not None:
            self.hint.update(plan.resupply)
        for k, seq in enumerate(plan.sequences):
            self.queue[k] = deque(seq)
            for m in seq:
                self.rec.agent[m] = k
            if self.carrying[k] < 0:  # a refilling AGV keeps refilling, then takes the new leg
                self._set_next_leg(k, pos[k])
        self._log(t, "assign", tasks=len(tasks))

    def eval_state(
        self, t: int, pos: list[int], frozen: list[int], tasks: frozenset[int]
    ) -> EvalState:
        """When/where/with what stock each AGV becomes free; known inputs; station free times."""
        a, inst = self.a, self.inst
        times, cells, stocks = [], [], []
        for k, p in enumerate(pos):
            m = self.carrying[k]
            if m >= 0:
                acc = sorted(self.access[a.delivery[m]])
                far = [int(self._field(v)[p]) for v in acc]
                d, c = min(zip(far, acc, strict=True))
                times.append(t + frozen[k] + d)
                cells.append(inst.unflat(c))
                stocks.append(self.stock[k] - a.d_minus[m])
            else:
                times.append(max(t + frozen[k], self.busy_until[k]))
                cells.append(inst.unflat(p))
                stocks.append(self.stock[k])
        carrier_time = {m: times[k] for k, m in enumerate(self.carrying) if m >= 0}
        inputs: dict[int, int] = {}
        free = list(self.st_free)
        started: dict[int, list[int]] = {}
        for m in tasks:
            if self.rec.start[m] >= 0:
                inputs[m] = self.rec.start[m]
                started.setdefault(a.pickup[m], []).append(self.rec.start[m])
            elif a.upstream[m] >= 0 and self.status[a.upstream[m]] == Status.PICKED:
                inputs[m] = carrier_time[a.upstream[m]]
        for s, starts in started.items():
            free[s] = min(starts)
        for s, q in enumerate(self.st_queue):
            last = self.st_last[s]
            base = self.rec.start[last] + 1 if last >= 0 else -1
            for rank, (inp, m) in enumerate(sorted(q)):
                if m in tasks:
                    inputs[m] = max(inp, base + rank)
        return EvalState(
            agent_time=tuple(times),
            agent_cell=tuple(cells),
            agent_stock=tuple(stocks),
            input_time=inputs,
            station_free=tuple(free),
        )

    # ------------------------------------------------------------------ stations
    def _station(self, s: int, t: int) -> None:
        if self.st_free[s] > t:
            return
        q = self.st_queue[s]
        if not q:
            return
        if s in self.orders:
            order, i = self.orders[s], self.order_next[s]
            if i >= len(order):
                return
            m = order[i]
            if self.rec.input_time[m] < 0:
                return
            self.order_next[s] = i + 1
            q.remove((self.rec.input_time[m], m))
            heapq.heapify(q)
        else:
            _, m = heapq.heappop(q)
        self.rec.start[m] = t
        self.rec.ready[m] = self.st_free[s] = t + self.a.t_p[m]
        self.st_last[s] = m
        self._log(t, "process", task=m, station=s, ready=self.rec.ready[m])

    # ------------------------------------------------------------------ AGVs
    def _set_next_leg(self, k: int, p: int) -> None:
        old = self.leg[k]
        if not self.queue[k]:
            self.leg[k] = None
            return
        m = self.queue[k][0]
        a = self.a
        q, cap = self.stock[k], self.cap[k]
        explicit = self.hint.get(m, -1) if self.resupplied_for[k] != m else -1
        need = q + a.d_plus[m] > cap or q < a.d_minus[m]
        if need or explicit >= 0:
            r = explicit if explicit >= 0 else self._resupply_point(p, a.pickup[m])
            leg = ("resupply", m, frozenset((self.res_cells[r],)), r)
        else:
            leg = ("pickup", m, self.access[a.pickup[m]], -1)
        if old is not None and (old.kind, old.task, old.goals, old.point) == leg:
            return
        self._keys += 1
        self.leg[k] = Leg(leg[0], leg[1], leg[2], leg[3], self._keys)

    def _resupply_point(self, p: int, pickup: int) -> int:
        r0 = self.inst.n_stations
        dist = self.a.dist
        costs = [
            int(self._field(c)[p]) + dist[r0 + r][pickup] for r, c in enumerate(self.res_cells)
        ]
        if not costs:
            raise InputError(
                "a task needs a resupply but the instance has no resupply point", field="resupply"
            )
        return costs.index(min(costs))

    def _field(self, cell: int) -> np.ndarray:
        """Distances from one target cell (an access cell or a resupply point) to all cells."""
        return self.inst.distance_field((self.inst.unflat(cell),))

    def _agv_events(self, k: int, t: int, p: int) -> None:
        a, rec = self.a, self.rec
        for _ in range(8):  # a few legs can complete in one slot (zero-length legs)
            leg = self.leg[k]
            if leg is None:
                if self.queue[k] and self.carrying[k] < 0:
                    self._set_next_leg(k, p)
                    continue
                return
            if self.busy_until[k] > t or p not in leg.goals:
                return
            m = leg.task
            if leg.kind == "resupply":
                self.stock[k] = self.cap[k] - a.d_plus[m]
                self.resupplied_for[k] = m
                self.busy_until[k] = t + self.inst.refill_time
                self.stats.resupplies += 1
                self._log(t, "resupply", agv=k, task=m, point=leg.point, stock=self.stock[k])
                self._set_next_leg(k, p)
            elif leg.kind == "pickup":
                if rec.arrived_pickup[m] < 0:
                    rec.arrived_pickup[m] = t
                if rec.ready[m] < 0 or rec.ready[m] > t:
                    self.stats.pickup_wait_slots += 1
                    return
                self._pickup(k, m, t)
            else:
                self._deliver(k, m, t)

    def _pickup(self, k: int, m: int, t: int) -> None:
        a = self.a
        if self.stock[k] + a.d_plus[m] > self.cap[k] or self.stock[k] < a.d_minus[m]:
            self.stats.stock_violations += 1
        self.queue[k].popleft()
        self.resupplied_for[k] = -1
        self.status[m] = Status.PICKED
        self.carrying[k] = m
        self.rec.picked[m] = t
        self.picked_count += 1
        self.rec.agent[m] = k
        self._keys += 1
        self.leg[k] = Leg("delivery", m, self.access[a.delivery[m]], -1, self._keys)
        self._log(t, "pickup", agv=k, task=m, stock=self.stock[k])

    def _deliver(self, k: int, m: int, t: int) -> None:
        a = self.a
        self.stock[k] -= a.d_minus[m]
        if self.stock[k] < 0:
            self.stats.stock_violations += 1
        self.status[m] = Status.DELIVERED
        self.carrying[k] = -1
        self.rec.delivered[m] = t
        self.delivered_count += 1
        self.leg[k] = None
        nxt = a.downstream[m]
        if nxt >= 0:
            self._input(nxt, t)
        self._log(t, "deliver", agv=k, task=m, stock=self.stock[k])

    def _latest(self, leg: Leg) -> int | None:
        """Last arrival slot at this leg's goal that still meets the task's deadline + tau."""
        a, m = self.a, leg.task
        due = a.deadline[m] + a.tau[m]
        if leg.kind == "delivery":
            return due
        after_pickup = due - a.dist[a.pickup[m]][a.delivery[m]]
        ready = self.rec.ready[m]
        if ready >= 0 and ready > after_pickup:
            return -1
        if leg.kind == "pickup":
            return after_pickup
        r0 = self.inst.n_stations
        return after_pickup - a.dist[r0 + leg.point][a.pickup[m]] - self.inst.refill_time

    def _log(self, t: int, kind: str, **kw: Any) -> None:
        if self.record:
            self.stats.events.append({"t": t, "event": kind, **kw})
