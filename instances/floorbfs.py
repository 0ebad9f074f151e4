"""Breadth-first search over the free cells of a grid floor, vectorised.

One neighbour table per floor (numpy: a Python loop over a 1024 x 1024 floor took 15 s) and
a level-by-level BFS: numpy on wide frontiers (open floors), a Python step on narrow ones
(corridors, where a level is a cell or two and numpy's per-call cost would dominate).
"""

from __future__ import annotations

import numpy as np

from instances.cells import UNREACHABLE

NARROW = 48  # a frontier below this many cells is stepped in Python


def neighbour_table(free: np.ndarray, from_free_only: bool = False) -> tuple[np.ndarray, list[int]]:
    """For a ``(height, width)`` free mask: the flat indices ``y * width + x`` of each cell's
    free 4-neighbours (N, S, E, W; -1: none) as ``(W*H, 4)``, and the same as a flat list.
    ``from_free_only``: a cell that is not free has none (nothing moves off a station)."""
    h, w = free.shape
    flat_free = free.ravel()
    idx = np.arange(w * h, dtype=np.int64)
    x, y = idx % w, idx // w
    cols = []
    for ok, off in ((y > 0, -w), (y < h - 1, w), (x < w - 1, 1), (x > 0, -1)):
        j = np.where(ok, idx + off, 0)
        if from_free_only:
            ok &= flat_free
        cols.append(np.where(ok & flat_free[j], j, -1))
    table = np.stack(cols, axis=1)
    return table, table.ravel().tolist()


def bfs(table: np.ndarray, flat: list[int], sources: list[int]) -> np.ndarray:
    """Distance (int32) of every cell to the nearest of ``sources`` over the free cells of
    ``table`` (:func:`neighbour_table`); UNREACHABLE where no source reaches."""
    n = len(table)
    dist = np.full(n, UNREACHABLE, dtype=np.int32)
    slot = np.zeros(n, dtype=np.int64)  # scratch: which candidate claimed a cell
    frontier = np.unique(np.asarray(sources, dtype=np.int64))
    dist[frontier] = 0
    d = 0
    while len(frontier):
        d += 1
        if len(frontier) < NARROW:
            nxt = []
            for c in frontier.tolist():
                for v in flat[4 * c : 4 * c + 4]:
                    if v >= 0 and dist[v] == UNREACHABLE:
                        dist[v] = d
                        nxt.append(v)
            frontier = np.asarray(nxt, dtype=np.int64)
            continue
        cand = table[frontier].ravel()
        cand = cand[cand >= 0]
        cand = cand[dist[cand] == UNREACHABLE]
        # deduplicate without sorting: the last candidate writing a cell keeps it
        order = np.arange(len(cand))
        slot[cand] = order
        frontier = cand[slot[cand] == order]
        dist[frontier] = d
    return dist
