"""What one AGV observes (paper, Section 2.1): its own state and, for every other AGV within
Manhattan distance r, that AGV's position and last action.

``Observation`` is the per-AGV object (tests, debugging); :func:`neighbour_lists` is the
fleet-wide fast path the policies use every slot (bucket AGVs by cell, then scan the
precomputed cells within r of each AGV).
"""

from __future__ import annotations

from dataclasses import dataclass

from sim.floor import Grid


@dataclass(frozen=True, slots=True)
class Observation:
    agent: int
    cell: int
    neighbours: tuple[tuple[int, int, int], ...]  # (agent, cell, last action)


def neighbour_lists(grid: Grid, pos: list[int], r: int) -> list[list[int]]:
    """For each AGV, the other AGVs within Manhattan distance ``r`` (ascending ids)."""
    at: dict[int, list[int]] = {}
    for k, p in enumerate(pos):
        at.setdefault(p, []).append(k)
    within = grid.within(r)
    out: list[list[int]] = []
    for k, p in enumerate(pos):
        near = [j for c in within[p] for j in at.get(c, ()) if j != k]
        near.sort()
        out.append(near)
    return out


class NeighbourIndex:
    """Lazy :func:`neighbour_lists`: AGVs are bucketed once per slot, an AGV's neighbours
    (unsorted) are listed only when asked for."""

    def __init__(self, grid: Grid, pos: list[int], r: int) -> None:
        self.pos = pos
        self.within = grid.within(r)
        self.at: dict[int, list[int]] = {}
        for k, p in enumerate(pos):
            self.at.setdefault(p, []).append(k)
        self._cache: dict[int, list[int]] = {}

    def __getitem__(self, k: int) -> list[int]:
        got = self._cache.get(k)
        if got is None:
            at = self.at
            got = [j for c in self.within[self.pos[k]] for j in at.get(c, ()) if j != k]
            self._cache[k] = got
        return got


def observe(grid: Grid, pos: list[int], last_action: list[int], k: int, r: int) -> Observation:
    """AGV k's observation ``(l_k, {l_j}, {a_j})`` over its neighbours within r."""
    p = pos[k]
    xk, yk = grid.xs[p], grid.ys[p]
    nb = tuple(
        (j, q, last_action[j])
        for j, q in enumerate(pos)
        if j != k and abs(grid.xs[q] - xk) + abs(grid.ys[q] - yk) <= r
    )
    return Observation(agent=k, cell=p, neighbours=nb)
