"""Optional peer for the MAPD benchmark: PIBT one step at a time from the ``pymapf``
package (``pip install pymapf==0.9.0``; ``pymapf.algorithms.pibt.pibt_step``).

It runs on exactly our task streams and floor. Assignment is the same greedy rule as
``heuristics.mapd`` (open tasks in appearance order, each to the nearest free agent);
PIBT moves every agent one step toward its goal (pickup, then delivery; a free agent's
goal is where it stands), with pibt2's priorities: +1 per step away from the goal, reset
on arrival, ties broken by a fixed per-agent offset. No reservations, no endpoint rule.
"""

from __future__ import annotations

import random
import time
from typing import Any

import numpy as np

from sim.mapd import MapdProblem, MapdView

PACKAGE = "pymapf==0.9.0"


class PymapfPibt:
    """Implements ``sim.mapd.MapdController`` with ``pymapf``'s PIBT step."""

    def __init__(self, problem: MapdProblem, n_agents: int, rng: np.random.Generator) -> None:
        from pymapf.algorithms.pibt import pibt_step  # optional: raises ImportError
        from pymapf.core.grid import GridMap

        g = problem.grid
        self.grid, self.step = g, pibt_step
        rows = [[not g.free[y * g.width + x] for x in range(g.width)] for y in range(g.height)]
        self.map = GridMap(rows)
        self.names = [str(k) for k in range(n_agents)]
        self.base = [k / (n_agents + 1) for k in range(n_agents)]
        self.prio = list(self.base)
        self.rng = random.Random(int(rng.integers(1 << 62)))  # pymapf's own tie-breaking
        self.goal = [-1] * n_agents
        self.failed_steps = 0
        self.plan_s = 0.0

    def decide(self, view: MapdView) -> tuple[dict[int, int], list[int]]:
        assigned = self._assign(view)
        c0 = time.perf_counter()
        w, pos = self.grid.width, view.pos
        for k, p in enumerate(pos):
            i = assigned.get(k, view.task_of[k])
            if i < 0:
                self.goal[k] = p
            else:
                picked = view.picked[k] or p == view.tasks[i].pickup
                self.goal[k] = view.tasks[i].delivery if picked else view.tasks[i].pickup
        fields = [self.grid.distance_field(frozenset({gk})) for gk in self.goal]

        def distance(name: str, cell: tuple[int, int]) -> float:
            return fields[int(name)][cell[0] * w + cell[1]]

        names = self.names
        nxt = self.step(
            self.map,
            names,
            {nm: divmod(pos[k], w) for k, nm in enumerate(names)},
            {nm: divmod(self.goal[k], w) for k, nm in enumerate(names)},
            dict(zip(names, self.prio, strict=True)),
            distance,
            rng=self.rng,
        )
        self.plan_s += time.perf_counter() - c0
        if nxt is None:  # no valid configuration: everyone stays (counted)
            self.failed_steps += 1
            return {i: k for k, i in assigned.items()}, list(pos)
        out = [nxt[nm][0] * w + nxt[nm][1] for nm in names]
        for k, q in enumerate(out):
            self.prio[k] = self.base[k] if q == self.goal[k] else self.prio[k] + 1
        return {i: k for k, i in assigned.items()}, out

    def _assign(self, view: MapdView) -> dict[int, int]:
        """Agent -> task: open tasks in order, each to the nearest free agent."""
        pool = [k for k, i in enumerate(view.task_of) if i < 0]
        out: dict[int, int] = {}
        for i in view.open:
            if not pool:
                break
            field = self.grid.distance_field(frozenset({view.tasks[i].pickup}))
            k = min(pool, key=lambda a: (field[view.pos[a]], a))
            pool.remove(k)
            out[k] = i
        return out

    def stats(self) -> dict[str, Any]:
        return {
            "method": "pymapf-pibt",
            "failed_steps": self.failed_steps,
            "planner_s": round(self.plan_s, 6),
        }
