"""Space-time congestion maps and the edge server that builds M_global from received routes.

A route is ``(t0, cells)``: the AGV plans to be at ``cells[i]`` at slot ``t0 + i``; after its
last cell it is assumed to stay there ``hold`` more slots (it waits at a pickup, refills or
idles). A map over the window ``[t, t + horizon)`` is a flat count array indexed
``(s - t) * n_cells + cell``, built in one ``np.bincount`` over all routes.

The planner never reads counts: it reads the set of *penalised keys* ``s * n_cells + cell``
(absolute slot s) whose load reaches the threshold. Sets give O(1) membership in the A* inner
loop and make the paper's element-wise max merge of two maps a set union (``max(a, b) >= x``
iff ``a >= x`` or ``b >= x``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from itertools import chain

import numpy as np

Route = tuple[int, Sequence[int] | np.ndarray]  # (start slot, cell per slot from then on)


def extend(cells: list[int] | np.ndarray, hold: int) -> np.ndarray:
    """The route's cells followed by ``hold`` copies of its last cell (int32)."""
    arr = np.asarray(cells, dtype=np.int32)
    if hold <= 0 or arr.size == 0:
        return arr
    return np.concatenate([arr, np.full(hold, arr[-1], dtype=np.int32)])


def window_keys(route: Route, t: int, horizon: int, n_cells: int) -> np.ndarray:
    """Relative keys ``(s - t) * n + cell`` of an (already extended) route over the window."""
    t0, cells = route
    ext = np.asarray(cells, dtype=np.int64)
    i0 = t - t0
    if i0 < 0:
        ext = np.concatenate([np.full(-i0, ext[0], dtype=np.int64), ext])
        i0 = 0
    seg = ext[i0 : i0 + horizon]
    return np.arange(seg.size, dtype=np.int64) * n_cells + seg


def occupancy(routes: list[Route | None], t: int, horizon: int, n_cells: int) -> np.ndarray:
    """Predicted AGV count per (slot, cell) over ``[t, t + horizon)``: shape (horizon, n_cells)."""
    parts = [window_keys(r, t, horizon, n_cells) for r in routes if r is not None]
    size = horizon * n_cells
    if not parts:
        return np.zeros((horizon, n_cells), dtype=np.int64)
    counts = np.bincount(np.concatenate(parts), minlength=size)
    return counts[:size].reshape(horizon, n_cells)


def penalised(counts: np.ndarray, t: int, threshold: int) -> frozenset[int]:
    """Absolute keys ``s * n + cell`` where the count reaches ``threshold``."""
    n = counts.shape[1]
    return frozenset((np.flatnonzero(counts.ravel() >= threshold) + t * n).tolist())


@dataclass(frozen=True, eq=False)
class Snapshot:
    """What the edge server broadcasts at slot ``t``: the routes it holds and M_global.

    ``pen`` holds the keys where M_global >= threshold, ``pen_plus`` where it is >= threshold
    + 1: an AGV removes its own contribution with :meth:`penalised_for`.
    """

    t: int
    n_cells: int
    horizon: int
    routes: tuple[Route | None, ...]
    received_at: tuple[int, ...]
    keys: np.ndarray  # relative keys (s - t) * n_cells + cell with a load > 0, ascending
    loads: np.ndarray  # the predicted load at each of ``keys``
    pen: frozenset[int]
    pen_plus: frozenset[int]

    @property
    def counts(self) -> np.ndarray:
        """M_global as a dense ``(horizon, n_cells)`` array (built on demand: on a big floor
        it is large, and AGVs holding stale snapshots would otherwise keep one each)."""
        dense = np.zeros(self.horizon * self.n_cells, dtype=np.int64)
        dense[self.keys] = self.loads
        return dense.reshape(self.horizon, self.n_cells)

    def position(self, k: int, s: int) -> int:
        """Cell where AGV k's received route puts it at slot s, or -1 when unknown."""
        r = self.routes[k]
        if r is None:
            return -1
        t0, ext = r
        i = s - t0
        if i < 0 or i >= len(ext):
            return -1
        return int(ext[i])

    def own_keys(self, k: int) -> frozenset[int]:
        r = self.routes[k]
        if r is None:
            return frozenset()
        t0, ext = r
        t, n = self.t, self.n_cells
        i0 = max(0, t - t0)
        seg = ext[i0 : i0 + self.horizon]
        return frozenset((t0 + i0 + i) * n + c for i, c in enumerate(seg))

    def penalised_for(self, k: int) -> frozenset[int]:
        """Penalised keys of M_global without AGV k's own route (it must not avoid itself)."""
        own = self.own_keys(k)
        if not own or not self.pen:
            return self.pen
        return self.pen - (own - self.pen_plus)


class EdgeServer:
    """Keeps each AGV's last received route and its reception slot; builds snapshots.

    Routes live in one ``(K, 2 * horizon + hold)`` int32 matrix (a route's cells past that
    are dropped: a stale route older than ``horizon + hold`` slots then says nothing), so a
    snapshot's M_global is one gather and one ``np.bincount`` for the whole fleet.
    """

    def __init__(self, n_agents: int, n_cells: int, horizon: int, hold: int, threshold: int):
        self.n_cells, self.horizon, self.hold, self.threshold = n_cells, horizon, hold, threshold
        self.width = 2 * horizon + hold
        self.cells = np.zeros((n_agents, self.width), dtype=np.int64)
        self.length = np.zeros(n_agents, dtype=np.int64)
        self.t0 = np.zeros(n_agents, dtype=np.int64)
        self.routes: list[Route | None] = [None] * n_agents
        self.received_at = [-1] * n_agents
        self._cols = np.arange(horizon, dtype=np.int64)

    def receive(self, k: int, t: int, t0: int, cells: list[int]) -> None:
        m = min(len(cells), self.width - self.hold)
        ext = cells[:m] + [cells[m - 1]] * self.hold
        self.cells[k, : len(ext)] = ext
        self.length[k] = len(ext)
        self.t0[k] = t0
        self.routes[k] = (t0, ext)
        self.received_at[k] = t

    def receive_all(self, t: int, agents: list[int], routes: list[list[int]]) -> None:
        """:meth:`receive` of ``routes[i]`` from ``agents[i]``, all sent at slot t, with one
        scatter into the route matrix (the per-AGV, per-slot writes were most of a greedy
        comm episode's bookkeeping)."""
        if not agents:
            return
        keep, hold = self.width - self.hold, self.hold
        exts = []
        for k, cells in zip(agents, routes, strict=True):
            m = min(len(cells), keep)
            ext = cells[:m] + [cells[m - 1]] * hold
            self.routes[k] = (t, ext)
            self.received_at[k] = t
            exts.append(ext)
        lens = np.fromiter(map(len, exts), dtype=np.int64, count=len(exts))
        flat = np.fromiter(chain.from_iterable(exts), dtype=np.int64, count=int(lens.sum()))
        idx = np.asarray(agents, dtype=np.int64)
        starts = np.cumsum(lens) - lens
        cols = np.arange(flat.size, dtype=np.int64) - np.repeat(starts, lens)
        self.cells[np.repeat(idx, lens), cols] = flat
        self.length[idx] = lens
        self.t0[idx] = t

    def age(self, k: int, t: int) -> int:
        """Slots since AGV k's route was last received (-1 if never)."""
        return -1 if self.received_at[k] < 0 else t - self.received_at[k]

    def loads(self, t: int) -> tuple[np.ndarray, np.ndarray]:
        """M_global over ``[t, t + horizon)`` in sparse form: the relative keys
        ``(s - t) * n_cells + cell`` that some route occupies, and how many AGVs each.

        Sparse because the map is ``horizon x cells`` but the fleet occupies at most
        ``K x horizon`` of its entries: cost and memory follow the fleet, not the floor.
        """
        n = self.n_cells
        idx = (t - self.t0)[:, None] + self._cols[None, :]
        valid = (idx >= 0) & (idx < self.length[:, None])
        safe = np.where(valid, idx, 0)
        cells = np.take_along_axis(self.cells, safe, axis=1)
        keys = (self._cols[None, :] * n + cells)[valid]
        uniq, loads = np.unique(keys, return_counts=True)
        return uniq, loads.astype(np.int64)

    def counts(self, t: int) -> np.ndarray:
        """M_global over ``[t, t + horizon)`` as a dense (slot, cell) array."""
        return self.snapshot(t).counts

    def snapshot(self, t: int) -> Snapshot:
        keys, loads = self.loads(t)
        base = t * self.n_cells
        return Snapshot(
            t=t,
            n_cells=self.n_cells,
            horizon=self.horizon,
            routes=tuple(self.routes),
            received_at=tuple(self.received_at),
            keys=keys,
            loads=loads,
            pen=frozenset((keys[loads >= self.threshold] + base).tolist()),
            pen_plus=frozenset((keys[loads >= self.threshold + 1] + base).tolist()),
        )
