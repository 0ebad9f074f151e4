"""Right-of-way (paper, Section 4.4): northbound > southbound > eastbound > westbound, then
the lower AGV id. An AGV that does not have the right of way stays this slot.

Under strict physics (one AGV per cell, no swaps) :func:`strict_waits` decides who waits.
"""

from __future__ import annotations

from collections.abc import Callable

from sim.floor import EAST, NORTH, SOUTH, STAY, WEST, Grid

#: rank of each action code (lower goes first); STAY never needs the right of way
DIRECTION_RANK = {NORTH: 0, SOUTH: 1, EAST: 2, WEST: 3, STAY: 4}


class RightOfWay:
    """Implements ``sim.protocols.ConflictRule``."""

    def __init__(self, grid: Grid) -> None:
        self.grid = grid

    def rank(self, k: int, src: int, dst: int) -> tuple[int, int]:
        """Priority key of AGV k's move (smaller wins)."""
        return DIRECTION_RANK[self.grid.action(src, dst)], k

    def yields(self, k: int, k_src: int, k_dst: int, j: int, j_src: int, j_dst: int) -> bool:
        """True when AGV k (moving k_src -> k_dst) must give way to AGV j (j_src -> j_dst)."""
        if j_src == j_dst or k_src == k_dst:
            return False
        return self.rank(j, j_src, j_dst) < self.rank(k, k_src, k_dst)


def strict_waits(
    pos: dict[int, int], nxt: dict[int, int], rank: Callable[[int, int, int], tuple[int, int]]
) -> set[int]:
    """Who waits under strict physics, given believed positions and next cells of some AGVs.

    Repeated until stable: a mover into a cell someone stays in waits; of several movers into
    one cell all but the first by ``rank`` wait; both AGVs of a swap wait (whichever waited,
    it would still stand where the other wants to go: a detour is the planner's job). A wait
    makes a stayer, which can block the AGV following it, hence the rounds. Following a
    leaving AGV and rotations of three or more stay legal.
    """
    waits: set[int] = set()
    at = {p: k for k, p in pos.items()}
    while True:
        moving = {k: q for k, q in nxt.items() if q != pos[k] and k not in waits}
        claims: dict[int, list[int]] = {}
        for k, p in pos.items():
            claims.setdefault(moving.get(k, p), []).append(k)
        new: set[int] = set()
        for ks in claims.values():
            if len(ks) < 2:
                continue
            movers = [k for k in ks if k in moving]
            if len(movers) < len(ks):  # someone stays there
                new.update(movers)
            else:
                best = min(movers, key=lambda k: rank(k, pos[k], moving[k]))
                new.update(k for k in movers if k != best)
        for k, q in moving.items():
            j = at.get(q)
            if j is not None and j != k and moving.get(j) == pos[k]:
                new.update((k, j))
        if not new:
            return waits
        waits |= new
