"""Right-of-way (paper, Section 4.4): northbound > southbound > eastbound > westbound, then
the lower AGV id. An AGV that does not have the right of way stays this slot.
"""

from __future__ import annotations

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
