"""Congestion-map-aware space-time A* (the paper's Algorithm 2, Section 3.2.2).

States are ``(cell, slot)``; the successors of ``(v, t)`` are ``(v', t + 1)`` for each free
4-neighbour ``v'`` and the wait ``(v, t + 1)``. The search minimises

    phi(n) = g(n) + h(n) + c(n)

with g the travel time (slots, waits included), h the distance to the nearest goal cell
(Manhattan as in the paper, or the exact obstacle-aware distance; both are consistent, so
both return a minimum-cost path) and c the accumulated penalty
``theta(v', t') = P_congestion`` when ``(v', t')`` is penalised by the congestion map.

The goal is a set of cells (a station's access cells) or one cell.

**Deadline check.** Algorithm 2 pops goal states in cost order and returns the first whose
arrival meets ``deadline + tau``; when no arrival can, its literal form keeps searching
forever (time is unbounded). Here the caller passes ``latest``, the last arrival slot that
still meets the task's deadline. If the shortest possible arrival ``t0 + d`` can meet it,
states later than ``latest`` are pruned, which returns exactly Algorithm 2's answer (the
cheapest path among those arriving in time, and one always exists: the shortest path). If it
cannot, the search runs without that bound and returns the cheapest path, flagged ``late``.

**Reservations (strict physics).** :meth:`SpaceTimeAStar.plan_reserved` searches the same
states under hard constraints from a :class:`~heuristics.reservations.Reservations` table:
a state ``(v', t+1)`` held by another agent (a path or a park) is pruned (vertex conflict),
so is a move ``v -> v'`` when the agent at ``v'`` at t holds ``v`` at t+1 (swap). With
``park=True`` a goal state counts only when no other reservation of the cell follows it,
so the agent can stay there for good (token passing's parking at endpoints). Cost is time.

**Horizon.** Slots beyond ``t0 + d + slack`` are never expanded (d = exact distance), so the
search is finite; an unreachable goal, or ``slack`` too small for the deadline, gives a clean
``found=False`` result.
"""

from __future__ import annotations

import heapq
from collections.abc import Set
from dataclasses import dataclass
from typing import Literal

from heuristics.reservations import Reservations
from sim.floor import UNREACH, Grid

_EMPTY: frozenset[int] = frozenset()


@dataclass(frozen=True, slots=True)
class PathResult:
    """``cells[i]`` is the position at slot ``t0 + i`` (``cells[0]`` is the start)."""

    found: bool
    cells: tuple[int, ...]
    t0: int
    cost: int
    late: bool
    expanded: int

    @property
    def arrival(self) -> int:
        return self.t0 + len(self.cells) - 1


class SpaceTimeAStar:
    """Space-time A* on a :class:`~sim.floor.Grid`; implements ``sim.protocols.RoutePlanner``."""

    def __init__(
        self,
        grid: Grid,
        p_congestion: int = 10,
        slack: int = 32,
        heuristic: Literal["manhattan", "exact"] = "manhattan",
    ) -> None:
        if p_congestion < 0 or slack < 0:
            raise ValueError("p_congestion and slack must be >= 0")
        self.grid = grid
        self.p = p_congestion
        self.slack = slack
        self.heuristic = heuristic
        self.calls = 0
        self.expanded = 0

    def plan(
        self,
        start: int,
        t0: int,
        goals: frozenset[int],
        penalised: Set[int] = _EMPTY,
        latest: int | None = None,
    ) -> PathResult:
        """Cheapest path from ``start`` at slot ``t0`` to any cell of ``goals``.

        ``penalised`` holds absolute keys ``slot * n_cells + cell``; ``latest`` is the last
        arrival slot that meets the deadline (None: no deadline).
        """
        self.calls += 1
        field = self.grid.distance_field(goals)
        d0 = field[start]
        if d0 >= UNREACH:
            return PathResult(False, (start,), t0, 0, False, 0)
        t_max = t0 + d0 + self.slack
        late = False
        if latest is not None:
            if t0 + d0 <= latest:
                t_max = min(t_max, latest)
            else:
                late = True
        h = field if self.heuristic == "exact" else self.grid.manhattan_field(goals)
        res = self._search(start, t0, goals, penalised, h, t_max - t0, late)
        self.expanded += res.expanded
        return res

    def _search(
        self,
        start: int,
        t0: int,
        goals: frozenset[int],
        pen: Set[int],
        h: list[int],
        rel_max: int,
        late: bool,
    ) -> PathResult:
        n = self.grid.n
        succ = self.grid.succ
        p = self.p
        base = t0 * n
        heappop, heappush = heapq.heappop, heapq.heappush
        # heap entries (f, h, key, c) with key = g * n + cell relative to t0: ties go deeper
        h0 = h[start]
        open_: list[tuple[int, int, int, int]] = [(h0, h0, start, 0)]
        best = {start: 0}
        parent = {start: -1}
        closed: set[int] = set()
        use_pen = bool(pen)
        while open_:
            _, _, key, c = heappop(open_)
            if key in closed:
                continue
            closed.add(key)
            g, v = divmod(key, n)
            if v in goals:
                return self._path(key, parent, n, t0, g + c, late, len(closed))
            if g >= rel_max:
                continue
            g1 = g + 1
            kb = g1 * n
            for w in succ[v]:
                k2 = kb + w
                c2 = c + p if use_pen and (base + k2) in pen else c
                old = best.get(k2)
                if old is not None and old <= c2:
                    continue
                best[k2] = c2
                parent[k2] = key
                hw = h[w]
                heappush(open_, (g1 + hw + c2, hw, k2, c2))
        return PathResult(False, (start,), t0, 0, late, len(closed))

    def plan_reserved(
        self,
        start: int,
        t0: int,
        goals: frozenset[int],
        table: Reservations,
        agent: int,
        park: bool,
    ) -> PathResult:
        """Earliest conflict-free path from ``(start, t0)`` to a goal cell (exact h)."""
        self.calls += 1
        h = self.grid.distance_field(goals)
        d0 = h[start]
        if d0 >= UNREACH:
            return PathResult(False, (start,), t0, 0, False, 0)
        rel_max = min(d0 + self.slack, table.window - 2 - (t0 - table.now))
        res = self._search_reserved(start, t0, goals, (table, agent, park), h, rel_max)
        self.expanded += res.expanded
        return res

    def _search_reserved(
        self,
        start: int,
        t0: int,
        goals: frozenset[int],
        who: tuple[Reservations, int, bool],
        h: list[int],
        rel_max: int,
    ) -> PathResult:
        table, agent, park = who
        n, w = self.grid.n, table.window
        succ, occ = self.grid.succ, table.view
        park_from, last = table.park_from, table.last
        me = agent + 1
        heappop, heappush = heapq.heappop, heapq.heappush
        open_: list[tuple[int, int, int]] = [(h[start], h[start], start)]
        parent = {start: -1}
        closed: set[int] = set()
        while open_:
            _, _, key = heappop(open_)
            if key in closed:
                continue
            closed.add(key)
            g, v = divmod(key, n)
            t = t0 + g
            if v in goals and (not park or (last[v] <= t and park_from[v] > t)):
                return self._path(key, parent, n, t0, g, False, len(closed))
            if g >= rel_max:
                continue
            row_now, row_next = (t % w) * n, ((t + 1) % w) * n
            back = occ[row_next + v]
            kb = (g + 1) * n
            for u in succ[v]:
                k2 = kb + u
                if k2 in parent:
                    continue
                holder = occ[row_next + u]
                if (holder and holder != me) or park_from[u] <= t + 1:
                    continue
                if u != v and back and back != me and occ[row_now + u] == back:
                    continue  # the agent at u now moves to v: a swap
                parent[k2] = key
                heappush(open_, (g + 1 + h[u], h[u], k2))
        return PathResult(False, (start,), t0, 0, False, len(closed))

    @staticmethod
    def _path(
        key: int, parent: dict[int, int], n: int, t0: int, cost: int, late: bool, expanded: int
    ) -> PathResult:
        cells = []
        while key >= 0:
            cells.append(key % n)
            key = parent[key]
        cells.reverse()
        return PathResult(True, tuple(cells), t0, cost, late, expanded)
