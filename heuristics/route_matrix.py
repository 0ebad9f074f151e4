"""The fleet's planned routes as one padded matrix, so a slot's uploads are one gather.

The comm scheme uploads every sender's route from the current slot on, every slot. Read
route by route that is a Python slice and copy per AGV and slot; here row k holds AGV k's
route padded with its last cell (where it stays), and the edge server cuts the
senders' routes at the current slot in one gather
(``sim.congestion.EdgeServer.receive_rows``).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


class RouteMatrix:
    """Row k: AGV k's route (cell at slot ``t0[k] + i``), padded with its last cell."""

    def __init__(self, n_agents: int, width: int = 64) -> None:
        self.cells = np.zeros((n_agents, width), dtype=np.int64)
        self.t0 = np.zeros(n_agents, dtype=np.int64)
        self.length = np.zeros(n_agents, dtype=np.int64)

    def set(self, k: int, t0: int, cells: Sequence[int]) -> None:
        """AGV k's new route (non-empty), starting at slot t0."""
        m = len(cells)
        width = self.cells.shape[1]
        if m > width:  # grow: the old rows' last column is their last cell
            extra = np.repeat(self.cells[:, -1:], max(m, 2 * width) - width, axis=1)
            self.cells = np.concatenate([self.cells, extra], axis=1)
        row = self.cells[k]
        row[:m] = cells
        row[m:] = cells[-1]
        self.t0[k], self.length[k] = t0, m
