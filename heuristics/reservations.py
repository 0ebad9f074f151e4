"""Space-time reservation table for strict physics (one agent per cell, no swaps).

``occ`` is a ring of ``window`` slots x ``n`` cells (int16: agent + 1, 0 free) in a numpy
array written in bulk (a whole path per call); the A* reads it through a memoryview, whose
scalar reads are Python ints without numpy's per-element cost. A parked agent holds its
cell from ``park_from[cell]`` on, for good; ``last[cell]`` is the latest slot any path
reserves there, so a search may stop (park) on a cell only after it. Slots older than the
current one are wiped as the clock advances (:meth:`advance`), so paths must stay shorter
than ``window``.
"""

from __future__ import annotations

import numpy as np

FOREVER = 1 << 60
MAX_CELLS_X_SLOTS = 40_000_000  # 80 MB of int16


class Reservations:
    def __init__(self, n_cells: int, window: int) -> None:
        if n_cells * window > MAX_CELLS_X_SLOTS:
            raise ValueError(f"reservation table of {n_cells} cells x {window} slots is too big")
        self.n, self.window = n_cells, window
        self.occ = np.zeros(window * n_cells, dtype=np.int16)
        self.view = memoryview(self.occ.data)
        self.park_from = [FOREVER] * n_cells
        self.park_owner = [-1] * n_cells
        self.last = [-1] * n_cells
        self.now = 0

    def advance(self, t: int) -> None:
        """The clock is at slot t: wipe the slots before it (their ring rows get reused)."""
        n, w = self.n, self.window
        for s in range(max(self.now, t - w), t):
            r = s % w
            self.occ[r * n : (r + 1) * n] = 0
        self.now = max(self.now, t)

    def reserve(self, agent: int, t0: int, cells: tuple[int, ...] | list[int]) -> None:
        """Agent holds ``cells[i]`` at slot ``t0 + i``."""
        if len(cells) >= self.window:
            raise ValueError("path longer than the reservation window")
        slots = np.arange(t0, t0 + len(cells), dtype=np.int64)
        arr = np.asarray(cells, dtype=np.int64)
        self.occ[(slots % self.window) * self.n + arr] = agent + 1
        last = self.last
        for i, c in enumerate(cells):
            if last[c] < t0 + i:
                last[c] = t0 + i

    def park(self, agent: int, cell: int, t: int) -> None:
        """Agent stays on ``cell`` from slot t on, until :meth:`unpark`."""
        self.park_from[cell], self.park_owner[cell] = t, agent

    def unpark(self, cell: int) -> None:
        self.park_from[cell], self.park_owner[cell] = FOREVER, -1

    def holder(self, cell: int, t: int) -> int:
        """Agent holding ``cell`` at slot t (a path or a park), or -1."""
        if self.park_from[cell] <= t:
            return self.park_owner[cell]
        return int(self.occ[(t % self.window) * self.n + cell]) - 1
