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
from functools import cached_property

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


def _routes(t0: np.ndarray, cells: np.ndarray, length: np.ndarray) -> list[Route | None]:
    """Route matrix rows as ``(t0, cells)`` (None where nothing was received)."""
    return [
        (int(s), row[:m].tolist()) if m else None
        for s, row, m in zip(t0, cells, length, strict=True)
    ]


@dataclass(frozen=True, eq=False)
class Snapshot:
    """What the edge server broadcasts at slot ``t``: the routes it holds and M_global.

    The routes are the server's route matrix at ``t`` (copies: the server keeps writing):
    AGV k's route puts it at ``cells[k, i]`` at slot ``t0[k] + i`` for ``i < length[k]``
    (length 0: nothing received). ``pen`` holds the keys where M_global >= threshold,
    ``pen_plus`` where it is >= threshold + 1: an AGV removes its own contribution with
    :meth:`penalised_for`.
    """

    t: int
    n_cells: int
    horizon: int
    cells: np.ndarray  # (K, width) int64
    t0: np.ndarray  # (K,) start slot of each route
    length: np.ndarray  # (K,) cells of each route (0: none received)
    received: np.ndarray  # (K,) slot each route was received, -1 if never
    keys: np.ndarray  # relative keys (s - t) * n_cells + cell with a load > 0, ascending
    loads: np.ndarray  # the predicted load at each of ``keys``
    pen: frozenset[int]
    pen_plus: frozenset[int]

    @property
    def routes(self) -> tuple[Route | None, ...]:
        """Each AGV's route ``(t0, cells)`` as received, or None."""
        return tuple(_routes(self.t0, self.cells, self.length))

    @property
    def received_at(self) -> tuple[int, ...]:
        return tuple(self.received.tolist())

    @cached_property
    def received_sum(self) -> tuple[int, int]:
        """(sum of the reception slots, number of routes) over the routes ever received:
        with them a planner counts the age of the routes it plans with in O(1)."""
        got = self.received[self.received >= 0]
        return int(got.sum()), int(got.size)

    def route_ages(self, k: int, t: int) -> tuple[int, int]:
        """(total age at slot ``t``, count) of the other AGVs' routes this snapshot carries
        (the age of a route received at slot s is ``t - s``)."""
        total, n = self.received_sum
        own = int(self.received[k])
        if own >= 0:
            total, n = total - own, n - 1
        return n * t - total, n

    @property
    def counts(self) -> np.ndarray:
        """M_global as a dense ``(horizon, n_cells)`` array (built on demand: on a big floor
        it is large, and AGVs holding stale snapshots would otherwise keep one each)."""
        dense = np.zeros(self.horizon * self.n_cells, dtype=np.int64)
        dense[self.keys] = self.loads
        return dense.reshape(self.horizon, self.n_cells)

    def position(self, k: int, s: int) -> int:
        """Cell where AGV k's received route puts it at slot s, or -1 when unknown."""
        i = s - int(self.t0[k])
        return int(self.cells[k, i]) if 0 <= i < self.length[k] else -1

    def positions(self, s: int) -> list[int]:
        """:meth:`position` of every AGV at slot s, in one gather over the fleet (a mover
        checking its neighbours reads this list instead of asking route by route)."""
        i = s - self.t0
        ok = (i >= 0) & (i < self.length)
        at = self.cells[np.arange(self.cells.shape[0]), np.where(ok, i, 0)]
        return np.where(ok, at, -1).tolist()

    def own_keys(self, k: int) -> frozenset[int]:
        m = int(self.length[k])
        if not m:
            return frozenset()
        t0, n = int(self.t0[k]), self.n_cells
        i0 = max(0, self.t - t0)
        seg = self.cells[k, i0 : min(m, i0 + self.horizon)]
        return frozenset(((np.arange(seg.size) + (t0 + i0)) * n + seg).tolist())

    def penalised_for(self, k: int) -> frozenset[int]:
        """Penalised keys of M_global without AGV k's own route (it must not avoid itself)."""
        own = self.own_keys(k)
        if not own or not self.pen:
            return self.pen
        return self.pen - (own - self.pen_plus)


class EdgeServer:
    """Keeps each AGV's last received route and its reception slot; builds snapshots.

    Routes live in one ``(K, 2 * horizon + hold)`` int64 matrix (a route's cells past that
    are dropped: a stale route older than ``horizon + hold`` slots then says nothing), so a
    snapshot's M_global is one gather and one count for the whole fleet.
    """

    def __init__(self, n_agents: int, n_cells: int, horizon: int, hold: int, threshold: int):
        self.n_cells, self.horizon, self.hold, self.threshold = n_cells, horizon, hold, threshold
        self.width = 2 * horizon + hold
        self.cells = np.zeros((n_agents, self.width), dtype=np.int64)
        self.length = np.zeros(n_agents, dtype=np.int64)
        self.t0 = np.zeros(n_agents, dtype=np.int64)
        self.received = np.full(n_agents, -1, dtype=np.int64)
        self._cols = np.arange(horizon, dtype=np.int64)
        self._wcols = np.arange(self.width, dtype=np.int64)
        self._rows = np.arange(n_agents, dtype=np.int64)[:, None]
        # M_global counted densely (one bincount) while the window is small next to what
        # the fleet can occupy; on a big floor sparsely (sort), so cost follows the fleet
        self._dense = n_cells <= 16 * n_agents

    @property
    def routes(self) -> list[Route | None]:
        """Each AGV's last received route ``(t0, cells)``, or None."""
        return _routes(self.t0, self.cells, self.length)

    @property
    def received_at(self) -> list[int]:
        return self.received.tolist()

    def receive(self, k: int, t: int, t0: int, cells: Sequence[int]) -> None:
        """AGV k's route, sent at slot t, starting at slot t0 (``cells`` non-empty)."""
        self.receive_all(t, [k], [cells], t0)

    def receive_all(
        self, t: int, agents: list[int], routes: Sequence[Sequence[int]], t0: int | None = None
    ) -> None:
        """The routes ``routes[i]`` (non-empty) of AGVs ``agents[i]`` (distinct), all sent
        at slot t and starting at slot ``t0`` (default t)."""
        if not agents:
            return
        keep, n = self.width - self.hold, len(routes)
        padded = np.empty((n, keep), dtype=np.int64)
        for row, cells in zip(padded, routes, strict=True):  # each cut or padded to keep
            m = min(len(cells), keep)
            row[:m] = cells[:m]
            row[m:] = cells[m - 1]
        left = np.fromiter(map(len, routes), dtype=np.int64, count=n)
        idx = np.asarray(agents, dtype=np.int64)
        self.receive_rows(t, idx, padded, np.arange(n), np.zeros(n, dtype=np.int64), left)
        if t0 is not None:
            self.t0[idx] = t0

    def receive_rows(
        self,
        t: int,
        agents: np.ndarray,
        source: np.ndarray,
        rows: np.ndarray,
        start: np.ndarray,
        left: np.ndarray,
        stay: np.ndarray | None = None,
    ) -> None:
        """Routes of AGVs ``agents[i]`` (distinct) sent at slot t, read from a matrix of
        routes padded with their last cell: ``left[i] >= 1`` cells from column ``start[i]``
        of row ``rows[i]``, or where ``stay[i] >= 0`` the cell ``stay[i]`` for ``left[i]``
        slots. One gather and one scatter for the whole slot (a write per AGV and slot was
        most of a greedy comm episode's bookkeeping)."""
        if not agents.size:
            return
        m = np.minimum(left, self.width - self.hold)  # then ``hold`` copies of the last cell
        cols = start[:, None] + np.minimum(self._wcols[None, :], m[:, None] - 1)
        got = source[rows[:, None], np.minimum(cols, source.shape[1] - 1)]
        if stay is not None:
            got = np.where(stay[:, None] >= 0, stay[:, None], got)
        self.cells[agents] = got
        self.length[agents] = m + self.hold
        self.t0[agents] = t
        self.received[agents] = t

    def age(self, k: int, t: int) -> int:
        """Slots since AGV k's route was last received (-1 if never)."""
        got = int(self.received[k])
        return -1 if got < 0 else t - got

    def loads(self, t: int) -> tuple[np.ndarray, np.ndarray]:
        """M_global over ``[t, t + horizon)`` in sparse form: the relative keys
        ``(s - t) * n_cells + cell`` that some route occupies (ascending), and how many AGVs
        each (sparse because the map is ``horizon x cells`` but the fleet occupies at most
        ``K x horizon`` of its entries)."""
        n = self.n_cells
        idx = (t - self.t0)[:, None] + self._cols[None, :]
        valid = (idx >= 0) & (idx < self.length[:, None])
        cells = self.cells[self._rows, np.where(valid, idx, 0)]
        keys = (self._cols[None, :] * n + cells)[valid]
        if self._dense:
            counts = np.bincount(keys, minlength=self.horizon * n)
            uniq = np.flatnonzero(counts)
            return uniq, counts[uniq]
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
            cells=self.cells.copy(),
            t0=self.t0.copy(),
            length=self.length.copy(),
            received=self.received.copy(),
            keys=keys,
            loads=loads,
            pen=frozenset((keys[loads >= self.threshold] + base).tolist()),
            pen_plus=frozenset((keys[loads >= self.threshold + 1] + base).tolist()),
        )
