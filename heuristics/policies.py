"""The paper's navigation schemes (Section 5.1, DESIGN section 7) as ``sim.protocols.FleetPolicy``.

- :class:`UncontrolledPolicy`: each AGV follows a shortest path to its goal and never looks
  at the others.
- :class:`LocalPolicy`: each AGV plans with congestion-aware A* on a *local* map built from
  what it senses (neighbours within r, their next cell predicted from their last action);
  on a predicted conflict without the right of way it stays, plus ``safety_stay`` slots.
- :class:`CommPolicy`: every slot each AGV plans (only when it deviates from its plan or
  its goal changes) on the merge (element-wise max) of its last received M_global and its
  local map; AGVs whose uplink gets through upload their route; the edge server rebuilds
  M_global from the routes it holds and broadcasts it (to the AGVs whose uplink got through,
  or to all); then each mover checks the received routes (and, for neighbours whose route
  is stale, their last action) for a conflict on its next move and yields by right-of-way.

A conflict on a move ``p -> q``: another AGV predicted to enter ``q`` in the same slot, or
to move ``q -> p`` (a swap). Each AGV reads only its own observation and what it received.
"""

from __future__ import annotations

import time
from collections.abc import Hashable

import numpy as np

from heuristics.astar import SpaceTimeAStar
from heuristics.quiescence import (
    active,
    astar_bound,
    planned_state,
    received_state,
    rows_ahead,
)
from heuristics.right_of_way import RightOfWay, strict_waits
from heuristics.route_matrix import RouteMatrix
from instances.model import Instance
from sim.config import SimConfig
from sim.congestion import EdgeServer, Snapshot
from sim.floor import UNREACH, Grid
from sim.observe import NeighbourIndex
from sim.protocols import FleetView, Goal
from sim.trace import IdealTrace, ReceptionTrace, UplinkGate

_EMPTY: frozenset[int] = frozenset()


class _Planned:
    """Shared route bookkeeping and planner accounting."""

    def __init__(self, grid: Grid, cfg: SimConfig, n_agents: int) -> None:
        self.grid, self.cfg = grid, cfg
        self.planner = SpaceTimeAStar(grid, cfg.p_congestion, cfg.astar_slack, cfg.astar_heuristic)
        self.rule = RightOfWay(grid)
        self.strict = cfg.physics == "strict"
        self.route: list[tuple[int, ...]] = [()] * n_agents
        self.route_t0 = [0] * n_agents
        self.route_key = [-1] * n_agents
        self.yields = 0
        self.replans = 0
        self.late_plans = 0
        self.no_path = 0
        self.planner_cpu_s = 0.0
        # per AGV: cell -> (slot seen, AGVs seen standing there), from its own sensing
        self.memory: list[dict[int, tuple[int, int]]] = [{} for _ in range(n_agents)]
        self._sensed_cells: dict[int, frozenset[int]] = {}  # cell -> cells within r (lazy)

    def _plan(self, k: int, t: int, p: int, goal: Goal, pen: frozenset[int]) -> None:
        c0 = time.perf_counter()  # process_time costs ~0.3 ms a call on this VM
        res = self.planner.plan(p, t, goal.cells, pen, goal.latest)
        self.planner_cpu_s += time.perf_counter() - c0
        if self.route_key[k] == goal.key:
            self.replans += 1
        self.late_plans += int(res.late)
        cells = res.cells
        if not res.found:
            self.no_path += 1
            cells = shortest_path(self.grid, p, goal.cells)
        self.route[k], self.route_t0[k], self.route_key[k] = cells, t, goal.key
        self._routed(k)

    def _routed(self, k: int) -> None:
        """Hook: AGV k's route changed."""

    def _on_plan(self, k: int, t: int, p: int, goal: Goal) -> bool:
        if self.route_key[k] != goal.key:
            return False
        i = t - self.route_t0[k]
        r = self.route[k]
        return 0 <= i < len(r) and r[i] == p

    def _next(self, k: int, t: int) -> int:
        r, i = self.route[k], t - self.route_t0[k]
        return r[i + 1] if i + 1 < len(r) else r[-1]

    def _remember(
        self, k: int, t: int, p: int, seen: tuple[int, ...], stand: dict[int, int], pred: list[int]
    ) -> None:
        """Record the standing AGVs (others than k) in every cell k senses now."""
        mem = self.memory[k]
        own = 1 if pred[k] == p else 0
        for c in seen:
            x = stand.get(c, 0) - (own if c == p else 0)
            if x:
                mem[c] = (t, x)
            else:
                mem.pop(c, None)

    def _recalled(self, k: int, t: int, p: int) -> frozenset[int]:
        """Penalised keys from remembered crowds out of sight of cell p: assumed there for
        ``local_memory`` slots after they were seen."""
        thr, n, span = self.cfg.congestion_threshold, self.grid.n, self.cfg.local_memory
        sensed = self._sensed_cells.get(p)
        if sensed is None:
            sensed = self._sensed_cells[p] = frozenset(self.grid.within(self.cfg.radius)[p])
        keys: list[int] = []
        for c, (seen, load) in self.memory[k].items():
            if load >= thr and c not in sensed:  # keys s * n + c, s = t + 1 .. seen + span
                keys.extend(range((t + 1) * n + c, (seen + span + 1) * n + c, n))
        return frozenset(keys)

    def _must_yield(
        self, k: int, p: int, nxt: int, near: list[int], pos: list[int], nexts: list[int]
    ) -> bool:
        """Does AGV k (moving p -> nxt) wait, given its neighbours ``near`` at ``pos`` and
        their believed next cells ``nexts`` (both indexed by AGV)?

        Paper physics: a predicted shared target or swap with an AGV that has the right of
        way. Strict physics: :func:`~heuristics.right_of_way.strict_waits` over k and the
        neighbours (entering a cell someone stays in is a conflict there too).
        """
        if self.strict:
            cells = {j: pos[j] for j in near}
            targets = {j: nexts[j] for j in near}
            cells[k], targets[k] = p, nxt
            return k in strict_waits(cells, targets, self.rule.rank)
        for j in near:
            pj, qj = pos[j], nexts[j]
            if qj == pj or not (qj == nxt or (qj == p and nxt == pj)):
                continue
            if self.rule.yields(k, p, nxt, j, pj, qj):
                return True
        return False

    def base_stats(self) -> dict[str, float | int | None]:
        return {
            "yields": self.yields,
            "replans": self.replans,
            "astar_calls": self.planner.calls,
            "astar_expanded": self.planner.expanded,
            "astar_late": self.late_plans,
            "astar_no_path": self.no_path,
            "planner_cpu_s": round(self.planner_cpu_s, 6),
        }


def standing(pos: list[int], pred: list[int]) -> dict[int, int]:
    """AGVs per cell whose last action was to stay (what sensing reports as standing)."""
    stand: dict[int, int] = {}
    for p, q in zip(pos, pred, strict=True):
        if p == q:
            stand[p] = stand.get(p, 0) + 1
    return stand


def shortest_path(grid: Grid, start: int, goals: frozenset[int]) -> tuple[int, ...]:
    """A shortest path by descending the goal's distance field (N, S, E, W tie order)."""
    field = grid.distance_field(goals)
    if field[start] >= UNREACH:
        return (start,)
    path = [start]
    v = start
    while field[v] > 0:
        v = min(grid.nbrs[v], key=lambda w: field[w])
        path.append(v)
    return tuple(path)


class UncontrolledPolicy(_Planned):
    """Shortest paths (A* on an empty map, once per leg), no conflict checks."""

    def __init__(self, grid: Grid, cfg: SimConfig, n_agents: int) -> None:
        super().__init__(grid, cfg, n_agents)
        self.index: list[dict[int, int]] = [{} for _ in range(n_agents)]

    def decide(self, t: int, floor: FleetView, goals: list[Goal]) -> list[int]:
        pos = floor.pos
        desired = list(pos)
        for k, p in enumerate(pos):
            goal = goals[k]
            if floor.frozen[k] > 0 or not active(goal, p):
                continue
            if self.route_key[k] != goal.key or p not in self.index[k]:
                self._plan(k, t, p, goal, _EMPTY)
                self.index[k] = {c: i for i, c in enumerate(self.route[k])}
            r = self.route[k]
            i = self.index[k][p]
            desired[k] = r[i + 1] if i + 1 < len(r) else p
        return desired

    def decision_state(self, t: int, floor: FleetView, goals: list[Goal]) -> Hashable:
        """Per active AGV its next cell when its route stands, else the A* horizon it
        replans with (:mod:`heuristics.quiescence`)."""
        out: list[Hashable] = []
        for k, p in enumerate(floor.pos):
            goal = goals[k]
            if not active(goal, p):
                out.append(None)
            elif self.route_key[k] == goal.key and p in self.index[k]:
                r, i = self.route[k], self.index[k][p]
                out.append(("go", r[i + 1] if i + 1 < len(r) else p))
            else:
                out.append(("plan", astar_bound(self, t, p, goal)))
        return tuple(out)

    def stats(self) -> dict[str, float | int | None]:
        return self.base_stats()


class LocalPolicy(_Planned):
    """Local reasoning: local map from sensing, last-action prediction, yield + safety stay."""

    def __init__(self, grid: Grid, cfg: SimConfig, n_agents: int) -> None:
        super().__init__(grid, cfg, n_agents)
        self.stay_left = [0] * n_agents
        self.safety_slots = 0

    def decide(self, t: int, floor: FleetView, goals: list[Goal]) -> list[int]:
        pos, last = floor.pos, floor.last_action
        grid = self.grid
        near = NeighbourIndex(grid, pos, self.cfg.radius)
        pred = [grid.apply(p, a) for p, a in zip(pos, last, strict=True)]
        desired = list(pos)
        stand = standing(pos, pred)
        within = grid.within(self.cfg.radius)
        for k, p in enumerate(pos):
            goal = goals[k]
            if floor.frozen[k] > 0 or not active(goal, p):
                continue
            if self.cfg.local_memory:
                self._remember(k, t, p, within[p], stand, pred)
            if self.stay_left[k] > 0:
                self.stay_left[k] -= 1
                self.safety_slots += 1
                continue
            if not self._on_plan(k, t, p, goal):
                pen = local_keys(
                    near[k],
                    pos,
                    pred,
                    t,
                    grid.n,
                    self.threshold,
                    self.cfg.hold_slots,
                    self.cfg.map_horizon,
                )
                if self.cfg.local_memory:
                    pen = pen | self._recalled(k, t, p)
                self._plan(k, t, p, goal, pen)
            nxt = self._next(k, t)
            if nxt == p:
                continue
            if self._must_yield(k, p, nxt, near[k], pos, pred):
                self.yields += 1
                self.stay_left[k] = self.cfg.safety_stay
                nxt = p
            desired[k] = nxt
        return desired

    @property
    def threshold(self) -> int:
        return self.cfg.congestion_threshold

    def decision_state(self, t: int, floor: FleetView, goals: list[Goal]) -> Hashable:
        """Per active AGV: safety stay left, route ahead, remembered crowds, A* horizon."""
        return tuple(
            (self.stay_left[k], *planned_state(self, k, t, p, goals[k]))
            if active(goals[k], p)
            else None
            for k, p in enumerate(floor.pos)
        )

    def stats(self) -> dict[str, float | int | None]:
        return {**self.base_stats(), "safety_slots": self.safety_slots}


def local_keys(
    near: list[int],
    pos: list[int],
    pred: list[int],
    t: int,
    n: int,
    threshold: int,
    hold: int,
    horizon: int,
) -> frozenset[int]:
    """The local map's penalised keys, from the sensed neighbours only.

    A neighbour whose last action was a move is predicted in its next cell (``pred``) for
    slots t+1 .. t+1+hold; one that stayed is predicted to stay for the whole map horizon
    (predicting it gone after a few slots would make the planner postpone forever). A key is
    penalised where the predicted load reaches ``threshold``.
    """
    if len(near) < threshold:
        return _EMPTY
    stay: dict[int, int] = {}
    move: dict[int, int] = {}
    for j in near:
        c = pred[j]
        d = stay if c == pos[j] else move
        d[c] = d.get(c, 0) + 1
    short = min(hold + 1, horizon)
    keys: list[int] = []
    for c in stay.keys() | move.keys():
        x = stay.get(c, 0)
        span = horizon if x >= threshold else short if x + move.get(c, 0) >= threshold else 0
        keys.extend(range((t + 1) * n + c, (t + 1 + span) * n + c, n))  # s = t+1 .. t+span
    return frozenset(keys)


class CommPolicy(_Planned):
    """Communication-enabled scheme: routes up, M_global down, merged-map A*, right-of-way."""

    def __init__(self, grid: Grid, cfg: SimConfig, n_agents: int, trace: ReceptionTrace) -> None:
        super().__init__(grid, cfg, n_agents)
        if trace.n_agents != n_agents:
            raise ValueError(f"trace has {trace.n_agents} AGVs, the instance {n_agents}")
        self.trace = trace
        thr = cfg.congestion_threshold
        self.server = EdgeServer(n_agents, grid.n, cfg.map_horizon, cfg.hold_slots, thr)
        self.snap: list[Snapshot | None] = [None] * n_agents
        self.paths = RouteMatrix(n_agents)  # self.route as rows, for the uploads
        self.moving = np.zeros(n_agents, dtype=bool)  # this slot: active, planned in _intend
        self.uplink_ok = np.zeros(n_agents, dtype=np.int64)
        self.slots = 0
        self.age_sum = 0  # ages of the maps planned with (mean_map_age)
        self.age_n = 0
        self.info_sum = 0  # ages of the other AGVs' routes in them (mean_info_age)
        self.info_n = 0
        # the paper's fallback (fallback=local): the local scheme's safety stay after a
        # yield made with a stale map, and stale routes uncertain in the conflict check
        self.fallback = cfg.uplink.fallback == "local"
        self.stale_after = cfg.uplink.stale_after
        self.stay_left = np.zeros(n_agents, dtype=np.int64)
        self.safety_slots = 0

    def decide(self, t: int, floor: FleetView, goals: list[Goal]) -> list[int]:
        pos, last = floor.pos, floor.last_action
        grid = self.grid
        near = NeighbourIndex(grid, pos, max(2, self.cfg.radius))
        sense = near if self.cfg.radius >= 2 else NeighbourIndex(grid, pos, self.cfg.radius)
        pred = [grid.apply(p, a) for p, a in zip(pos, last, strict=True)]
        intent = self._intend(t, floor, goals, sense, pred)
        self._communicate(t, floor, goals, intent)
        if self.fallback:
            return self._resolve_fallback(t, pos, intent, near, sense, pred)
        return self._resolve(t, pos, intent, near, pred)

    def _intend(
        self, t: int, floor: FleetView, goals: list[Goal], sense: NeighbourIndex, pred: list[int]
    ) -> list[int]:
        pos, frozen = floor.pos, floor.frozen
        intent = list(pos)
        cfg, n = self.cfg, self.grid.n
        # the config's fields read once per slot, not once per AGV (each read is a lookup
        # through the config's parts)
        memory, thr, hold, horizon = (
            cfg.local_memory,
            cfg.congestion_threshold,
            cfg.hold_slots,
            cfg.map_horizon,
        )
        stand = standing(pos, pred)
        within = self.grid.within(cfg.radius)
        moving = []
        for k, p in enumerate(pos):
            goal = goals[k]
            if frozen[k] > 0 or not active(goal, p):
                continue
            if memory:
                self._remember(k, t, p, within[p], stand, pred)
            if self.stay_left[k] > 0:  # fallback=local: a safety stay (it uploads a stay)
                self.stay_left[k] -= 1
                self.safety_slots += 1
                continue
            moving.append(k)
            if not self._on_plan(k, t, p, goal):
                pen = self._merged(k, t, local_keys(sense[k], pos, pred, t, n, thr, hold, horizon))
                if memory:
                    pen = pen | self._recalled(k, t, p)
                self._plan(k, t, p, goal, pen)
            intent[k] = self._next(k, t)
        self.moving[:] = False
        self.moving[moving] = True
        return intent

    def _merged(self, k: int, t: int, local: frozenset[int]) -> frozenset[int]:
        """The element-wise max of AGV k's last received M_global (without its own route)
        and its local map, as penalised keys; counts the received map's age and the ages of
        the routes it carries (0: the previous slot's, the freshest a plan at t can use)."""
        snap = self.snap[k]
        if snap is None:
            return local
        self.age_sum += t - 1 - snap.t
        self.age_n += 1
        total, n = snap.route_ages(k, t - 1)
        self.info_sum += total
        self.info_n += n
        pen = snap.penalised_for(k)
        return pen | local if local else pen

    def _communicate(self, t: int, floor: FleetView, goals: list[Goal], intent: list[int]) -> None:
        ok = np.asarray(self.trace.uplink(t), dtype=bool)
        self.slots += 1
        self.uplink_ok += ok
        pos = floor.pos
        senders = np.flatnonzero(ok)
        self._upload(t, senders, np.asarray(floor.frozen)[senders], np.asarray(pos)[senders])
        snap = self.server.snapshot(t)
        if self.cfg.downlink == "all":
            self.snap = [snap] * len(pos)
        else:
            for k in senders.tolist():
                self.snap[k] = snap

    def _upload(self, t: int, senders: np.ndarray, frozen: np.ndarray, cell: np.ndarray) -> None:
        """The senders' routes to the edge server, in one gather: a moving AGV its route from
        now on; a frozen one stays until it can move again (then it replans); an idle one
        (waiting for a product or refilling) stays, as far as it knows."""
        paths, moving = self.paths, self.moving[senders]
        start = t - paths.t0[senders]
        held = np.maximum(frozen, self.stay_left[senders])  # frozen, or in a safety stay
        left = np.where(
            moving,
            paths.length[senders] - start,
            np.where(held > 0, held + 1, self.cfg.map_horizon),
        )
        stay = np.where(moving, -1, cell)
        self.server.receive_rows(t, senders, paths.cells, senders, start, left, stay)

    def _resolve(
        self, t: int, pos: list[int], intent: list[int], near: NeighbourIndex, pred: list[int]
    ) -> list[int]:
        if self.strict:
            return self._resolve_strict(t, pos, intent, near, pred)
        desired = list(intent)
        beliefs = _Beliefs(t, pos, pred)
        for k, p in enumerate(pos):
            nxt = intent[k]
            if nxt != p and self._must_yield(
                k, p, nxt, near[k], pos, beliefs.next_cells(self.snap[k])
            ):
                self.yields += 1
                desired[k] = p
        return desired

    def _stale(self, age: int) -> bool:
        """fallback=local: at the conflict check, information ``age`` slots old (0: this
        slot's broadcast, or a route received this slot) is stale."""
        return age > self.stale_after

    def _resolve_fallback(
        self,
        t: int,
        pos: list[int],
        intent: list[int],
        near: NeighbourIndex,
        sense: NeighbourIndex,
        pred: list[int],
    ) -> list[int]:
        """The conflict check with the paper's fallback (paper physics). A neighbour whose
        route is stale (received more than ``stale_after`` slots ago, or never) is
        uncertain: the mover yields if it conflicts with the neighbour's route or with its
        last action. An AGV whose map is stale reasons as the local scheme: it checks the
        neighbours it senses and, when it yields, stays ``safety_stay`` more slots. With no
        map ever received this is the local scheme's check, move for move."""
        desired = list(intent)
        beliefs = _Beliefs(t, pos, pred)
        for k, p in enumerate(pos):
            nxt = intent[k]
            if nxt == p:
                continue
            snap = self.snap[k]
            stale = snap is None or self._stale(t - snap.t)
            around = sense[k] if stale else near[k]
            routed = beliefs.next_cells(snap)
            unsure = around if stale else self._unsure(snap, t, around)
            if self._must_yield(k, p, nxt, around, pos, routed) or (
                unsure and self._must_yield(k, p, nxt, unsure, pos, pred)
            ):
                self.yields += 1
                desired[k] = p
                if stale:
                    self.stay_left[k] = self.cfg.safety_stay
        return desired

    def _unsure(self, snap: Snapshot | None, t: int, around: list[int]) -> list[int]:
        """The AGVs of ``around`` whose route in ``snap`` is stale or missing."""
        if snap is None:
            return around
        got = snap.received
        return [j for j in around if got[j] < 0 or self._stale(t - int(got[j]))]

    def _sensed(
        self, k: int, pos: list[int], near: NeighbourIndex, beliefs: _Beliefs
    ) -> dict[int, tuple[int, int]]:
        """Sensed neighbours' (cell, next cell): by their received route while it agrees with
        where they are, else by their last action."""
        nxt = beliefs.next_cells(self.snap[k])
        return {j: (pos[j], nxt[j]) for j in near[k]}

    def _resolve_strict(
        self, t: int, pos: list[int], intent: list[int], near: NeighbourIndex, pred: list[int]
    ) -> list[int]:
        """Strict physics: a wait can block the AGV behind, and so on beyond the sensing
        radius, so each mover runs :func:`strict_waits` over the whole fleet as it knows it:
        every route in its last broadcast, overridden by its own sensing and its own move.
        AGVs holding the same broadcast and seeing the same agree (computed once)."""
        desired = list(intent)
        beliefs = _Beliefs(t, pos, pred)
        base: dict[int, dict[int, tuple[int, int]]] = {}
        cache: dict[tuple[int, frozenset[tuple[int, tuple[int, int]]]], set[int]] = {}
        for k, p in enumerate(pos):
            nxt = intent[k]
            if nxt == p:
                continue
            snap = self.snap[k]
            known = base.get(id(snap))
            if known is None:
                known = base[id(snap)] = _route_beliefs(snap, t)
            over = {
                j: b for j, b in self._sensed(k, pos, near, beliefs).items() if known.get(j) != b
            }
            if known.get(k) != (p, nxt):
                over[k] = (p, nxt)
            key = (id(snap), frozenset(over.items()))
            merged = {**known, **over}
            waits = cache.get(key)
            if waits is None:
                cells = {j: c for j, (c, _) in merged.items()}
                nexts = {j: q for j, (_, q) in merged.items()}
                waits = cache[key] = strict_waits(cells, nexts, self.rule.rank)
            if k in waits:
                self.yields += 1
                desired[k] = p
                merged.pop(k)
                if self._outranks(k, p, nxt, merged):
                    self._delay(k, t)
        return desired

    def _outranks(self, k: int, p: int, nxt: int, others: dict[int, tuple[int, int]]) -> bool:
        """Strict physics: k has the right of way over every AGV it conflicts with directly
        (same target, or a swap). It then keeps its route, one slot later, and only the
        others replan: two AGVs that both replanned dodged to the same side forever."""
        rank = self.rule.rank
        mine = rank(k, p, nxt)
        direct = [
            j for j, (c, q) in others.items() if q != c and (q == nxt or (c == nxt and q == p))
        ]
        return bool(direct) and all(mine < rank(j, *others[j]) for j in direct)

    def _delay(self, k: int, t: int) -> None:
        """Insert one wait at slot t into AGV k's route (it stays on plan)."""
        r, i = self.route[k], t - self.route_t0[k]
        self.route[k] = r[: i + 1] + r[i:]
        self._routed(k)

    def _routed(self, k: int) -> None:
        self.paths.set(k, self.route_t0[k], self.route[k])

    def stats(self) -> dict[str, float | int | None]:
        rates = self.uplink_ok / max(1, self.slots)
        return {
            **self.base_stats(),
            "uplink_success_rate": round(float(rates.mean()), 6) if rates.size else None,
            "uplink_success_rate_min": round(float(rates.min()), 6) if rates.size else None,
            "mean_info_age": round(self.info_sum / self.info_n, 6) if self.info_n else None,
            "mean_map_age": round(self.age_sum / self.age_n, 6) if self.age_n else None,
            **({"safety_slots": self.safety_slots} if self.fallback else {}),
        }

    def decision_state(self, t: int, floor: FleetView, goals: list[Goal]) -> Hashable | None:
        """Per active AGV: safety stay left, route ahead, remembered crowds, A* horizon and
        its received map (age, routes ahead in it); and the routes ahead the edge server
        holds. None under a lossy channel: which uplinks get through is drawn afresh each
        slot, and a route not refreshed runs out of the map (so a loss streak changes the
        penalties a stalled AGV plans with), so no repetition proves the future."""
        tr = self.trace.trace if isinstance(self.trace, UplinkGate) else self.trace
        if not isinstance(tr, IdealTrace):  # busy-only senders: who sends follows the goals
            return None
        fb, after = self.fallback, self.stale_after
        maps: dict[int, Hashable] = {}  # id(snapshot) -> its state (AGVs share broadcasts)

        def seen(snap: Snapshot | None) -> Hashable:
            if snap is None:
                return None
            got = maps.get(id(snap))
            if got is None:
                ahead = rows_ahead(snap.cells, snap.t0, snap.length, t)
                got = (t - snap.t, ahead, received_state(snap.received, t, after) if fb else None)
                maps[id(snap)] = got
            return got

        srv = self.server
        fleet = tuple(
            (int(self.stay_left[k]), *planned_state(self, k, t, p, goals[k]), seen(self.snap[k]))
            if active(goals[k], p)
            else None
            for k, p in enumerate(floor.pos)
        )
        held = rows_ahead(srv.cells, srv.t0, srv.length, t)
        return fleet, held, received_state(srv.received, t, after) if fb else None

    def per_agent(self) -> dict[str, list[float]]:
        return {"uplink_success_rate": (self.uplink_ok / max(1, self.slots)).round(6).tolist()}


def _route_beliefs(snap: Snapshot | None, t: int) -> dict[int, tuple[int, int]]:
    """(cell at t, cell at t + 1) of every AGV whose received route covers slot t."""
    if snap is None:
        return {}
    now, after = snap.positions(t), snap.positions(t + 1)
    return {
        j: (c, c if q < 0 else q) for j, (c, q) in enumerate(zip(now, after, strict=True)) if c >= 0
    }


class _Beliefs:
    """One slot's believed next cells of the whole fleet, per broadcast held: an AGV's cell
    at t + 1 by its received route while the route agrees with where it is at t (it stays
    where the route ends), else by its last action. Built once per broadcast and slot, not
    once per mover and neighbour."""

    def __init__(self, t: int, pos: list[int], pred: list[int]) -> None:
        self.t, self.pos, self.pred = t, pos, pred
        self._next: dict[int, list[int]] = {}  # id(snapshot) -> next cell per AGV

    def next_cells(self, snap: Snapshot | None) -> list[int]:
        if snap is None:
            return self.pred
        got = self._next.get(id(snap))
        if got is None:
            now, after = snap.positions(self.t), snap.positions(self.t + 1)
            got = [
                d if c != p else p if q < 0 else q
                for c, q, p, d in zip(now, after, self.pos, self.pred, strict=True)
            ]
            self._next[id(snap)] = got
        return got


def make_policy(
    inst: Instance, grid: Grid, cfg: SimConfig, trace: ReceptionTrace | None
) -> UncontrolledPolicy | LocalPolicy | CommPolicy:
    """The scheme ``cfg.scheme`` for the fleet of ``inst`` (comm needs a reception trace)."""
    k = inst.n_agents
    if cfg.scheme == "uncontrolled":
        return UncontrolledPolicy(grid, cfg, k)
    if cfg.scheme == "local":
        return LocalPolicy(grid, cfg, k)
    if trace is None:
        raise ValueError("the comm scheme needs a reception trace")
    return CommPolicy(grid, cfg, k, trace)
