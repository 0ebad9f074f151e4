"""MAPD controllers on the strict floor: token passing with space-time A* reservations.

Token passing (Ma, Li, Kumar and Koenig, AAMAS 2017), with the suite's
:meth:`~heuristics.astar.SpaceTimeAStar.plan_reserved`: every agent's path is reserved in a
:class:`~heuristics.reservations.Reservations` table and ends on an endpoint, where the
agent stays (parked, its cell held for good) until it gets its next path. Each slot the
agents whose path is done take the token in id order:

- ``method="tp"``: the agent takes, of the open tasks whose pickup and delivery are not the
  end of another agent's path, the one with the nearest pickup; it plans start -> pickup,
  then pickup -> delivery (parking there) around all reservations;
- ``method="greedy"``: the open tasks, in appearance order, each go to the nearest free
  agent (same constraints, same planning); before that, a busy agent whose path ends on
  the task's pickup or delivery is sent on from there to a free endpoint (its path is
  extended now), which lifts the endpoint rule's block at once instead of after that agent
  finished and left: tasks sharing a cell no longer wait for each other in turn;
- an agent that gets no task moves off its cell to the nearest free endpoint when it
  stands on an open task's delivery (else it would block that task for good), otherwise
  it stays.

Well-formedness (every endpoint has a non-endpoint neighbour and the non-endpoint cells
connect them) makes every parked agent passable and every assignment plannable eventually,
which is why the runs cannot deadlock at endpoints; a search that fails (its horizon is
``slack`` slots beyond the shortest path) is retried at the next slot.
"""

from __future__ import annotations

import time
from typing import Any, Literal

from heuristics.astar import PathResult, SpaceTimeAStar
from heuristics.reservations import Reservations
from sim.floor import UNREACH, Grid
from sim.mapd import MapdProblem, MapdView, Task

Method = Literal["tp", "greedy"]
TRIES = 3  # plans an agent attempts per slot (the nearest allowed tasks); the rest wait
METHODS: tuple[str, ...] = ("tp", "greedy")


class TokenPassing:
    """Implements ``sim.mapd.MapdController``."""

    def __init__(
        self, problem: MapdProblem, starts: list[int], method: Method = "tp", slack: int = 64
    ) -> None:
        grid = problem.grid
        self.grid, self.problem, self.method = grid, problem, method
        self.astar = SpaceTimeAStar(grid, 0, slack, "exact")
        self.table = Reservations(grid.n, window_for(grid, problem, slack))
        self.path: list[tuple[int, ...]] = [(s,) for s in starts]
        self.path_t0 = [0] * len(starts)
        self.end_of: dict[int, int] = {s: k for k, s in enumerate(starts)}  # path end -> agent
        for k, s in enumerate(starts):
            self.table.park(k, s, 0)
        self.failed_plans = self.moved_off = self.sent_on = self.deviations = 0
        self.plan_s = 0.0

    def decide(self, view: MapdView) -> tuple[dict[int, int], list[int]]:
        t = view.t
        self.table.advance(t)
        free = [k for k in range(len(view.pos)) if self._done(k, t) and view.task_of[k] < 0]
        assigned = self._assign(view, free)
        busy = set(assigned.values())
        blocking = {view.tasks[i].delivery for i in view.open if i not in assigned}
        for k in free:
            if k not in busy and view.pos[k] in blocking:
                self._move_off(k, t, view.pos[k], blocking)
        return assigned, [self._next(k, t, view.pos[k]) for k in range(len(view.pos))]

    def _assign(self, view: MapdView, free: list[int]) -> dict[int, int]:
        tasks = [view.tasks[i] for i in view.open]
        out: dict[int, int] = {}
        if self.method == "tp":
            for k in free:
                tries = 0
                for task in self._by_distance(tasks, view.pos[k], out):
                    if tries == TRIES or not self._allowed(task, k):
                        continue
                    tries += 1
                    if self._take(k, view.t, view.pos[k], task):
                        out[task.id] = k
                        break
            return out
        pool = list(free)
        avoid = {c for tk in tasks for c in (tk.pickup, tk.delivery)}
        for task in tasks:
            for cell in (task.pickup, task.delivery):
                self._send_on(self.end_of.get(cell, -1), view.t, avoid)
            pool.sort(key=lambda k: (self._dist(view.pos[k], task.pickup), k))
            for k in pool:
                if self._allowed(task, k) and self._take(k, view.t, view.pos[k], task):
                    out[task.id] = k
                    pool.remove(k)
                    break
        return out

    def _by_distance(self, tasks: list[Task], p: int, taken: dict[int, int]) -> list[Task]:
        left = [tk for tk in tasks if tk.id not in taken]
        return sorted(left, key=lambda tk: (self._dist(p, tk.pickup), tk.id))

    def _allowed(self, task: Task, k: int) -> bool:
        """Token passing's rule: neither cell is the end of another agent's path."""
        return self.end_of.get(task.pickup, k) == k and self.end_of.get(task.delivery, k) == k

    def _take(self, k: int, t: int, p: int, task: Task) -> bool:
        """Plan p -> pickup -> delivery around every reservation; reserve it if found."""
        self._release(k, p)
        first = self._plan(p, t, task.pickup, k, park=False)
        second = None
        if first.found:
            second = self._plan(task.pickup, first.arrival, task.delivery, k, park=True)
        if second is None or not second.found:
            self.failed_plans += 1
            self._hold(k, p, t, (p,))
            return False
        self._hold(k, task.delivery, t, first.cells + second.cells[1:])
        return True

    def _move_off(self, k: int, t: int, p: int, blocking: set[int]) -> None:
        """Leave an open task's delivery for the nearest endpoint nobody ends at."""
        self._release(k, p)
        res = self._to_free_endpoint(k, p, t, blocking)
        if res is None:
            self._hold(k, p, t, (p,))
            return
        self.moved_off += 1
        self._hold(k, res.cells[-1], t, res.cells)

    def _send_on(self, j: int, t: int, avoid: set[int]) -> None:
        """``greedy`` only: a busy agent j whose path ends on a cell an open task needs goes
        on from there to a free endpoint (planned now), so the task need not wait for j to
        finish, then leave. Plain token passing (``tp``) serialises such tasks."""
        if j < 0 or self._done(j, t):
            return
        cells, t0 = self.path[j], self.path_t0[j]
        end, t_end = cells[-1], t0 + len(self.path[j]) - 1
        self._release(j, end)
        res = self._to_free_endpoint(j, end, t_end, avoid)
        if res is None:
            self.table.park(j, end, t_end)
            self.end_of[end] = j
            return
        self.sent_on += 1
        self.table.reserve(j, t_end, res.cells)  # only the extension: earlier slots are gone
        self.table.park(j, res.cells[-1], t_end + len(res.cells) - 1)
        self.end_of[res.cells[-1]] = j
        self.path[j] = cells + res.cells[1:]

    def _to_free_endpoint(self, k: int, p: int, t0: int, avoid: set[int]) -> PathResult | None:
        """Path from (p, t0) to the nearest plannable endpoint nobody ends at, not in avoid."""
        field = self.grid.distance_field(frozenset({p}))
        cands = [e for e in self.problem.endpoints if e not in self.end_of and e not in avoid]
        cands.sort(key=lambda e: (field[e], e))
        for e in cands[:8]:  # the nearest few: when none is plannable now, retry next slot
            res = self._plan(p, t0, e, k, park=True)
            if res.found:
                return res
        return None

    def _plan(self, start: int, t0: int, goal: int, k: int, park: bool) -> PathResult:
        c0 = time.perf_counter()
        res = self.astar.plan_reserved(start, t0, frozenset({goal}), self.table, k, park)
        self.plan_s += time.perf_counter() - c0
        return res

    def _release(self, k: int, p: int) -> None:
        self.table.unpark(p)
        if self.end_of.get(p) == k:
            del self.end_of[p]

    def _hold(self, k: int, end: int, t: int, cells: tuple[int, ...]) -> None:
        """Agent k follows ``cells`` from slot t, then parks on ``end`` (its last cell)."""
        self.path[k], self.path_t0[k] = cells, t
        self.table.reserve(k, t, cells)
        self.table.park(k, end, t + len(cells) - 1)
        self.end_of[end] = k

    def _done(self, k: int, t: int) -> bool:
        return t >= self.path_t0[k] + len(self.path[k]) - 1

    def _next(self, k: int, t: int, p: int) -> int:
        cells, i = self.path[k], t - self.path_t0[k]
        here = cells[min(i, len(cells) - 1)]
        if here != p:  # never with a conflict-free floor; counted, and the agent holds still
            self.deviations += 1
            return p
        return cells[i + 1] if i + 1 < len(cells) else here

    def _dist(self, a: int, b: int) -> int:
        return self.grid.distance_field(frozenset({b}))[a]

    def stats(self) -> dict[str, Any]:
        return {
            "method": self.method,
            "astar_calls": self.astar.calls,
            "astar_expanded": self.astar.expanded,
            "failed_plans": self.failed_plans,
            "moved_off": self.moved_off,
            "sent_on": self.sent_on,
            "deviations": self.deviations,
            "planner_s": round(self.plan_s, 6),
        }


def window_for(grid: Grid, problem: MapdProblem, slack: int) -> int:
    """Ring slots enough for two legs: twice (2 x an endpoint's eccentricity) plus slack."""
    field = grid.distance_field(frozenset({min(problem.endpoints)}))
    ecc = max(d for d in field if d < UNREACH)
    return 2 * (2 * ecc + slack) + 4
