"""The floor BFS of :class:`instances.model.Instance` (numpy on wide frontiers, Python on
narrow ones) gives exactly the distances of a plain queue BFS, for every switch point."""

from __future__ import annotations

from collections import deque

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import instances.floorbfs as model
from instances.model import UNREACHABLE, CellKind, Instance


def reference(w: int, h: int, free: list[bool], sources: list[int]) -> list[int]:
    dist = [UNREACHABLE] * (w * h)
    queue = deque(sources)
    for s in sources:
        dist[s] = 0
    while queue:
        c = queue.popleft()
        x, y = c % w, c // w
        for nx, ny in ((x, y - 1), (x, y + 1), (x + 1, y), (x - 1, y)):
            n = ny * w + nx
            if 0 <= nx < w and 0 <= ny < h and free[n] and dist[n] > dist[c] + 1:
                dist[n] = dist[c] + 1
                queue.append(n)
    return dist


class _Floor:
    """The two attributes the BFS reads, on a random floor (no stations needed)."""

    def __init__(self, w: int, h: int, free: np.ndarray) -> None:
        self.width, self.height = w, h
        self.cell_kind = np.where(free, CellKind.FREE, CellKind.BLOCKED).reshape(h, w)
        self._neighbour_table = Instance._neighbour_table.func(self)  # type: ignore[arg-type]


@settings(max_examples=60, deadline=None)
@given(
    w=st.integers(2, 30),
    h=st.integers(2, 30),
    density=st.floats(0.0, 0.6),
    seed=st.integers(0, 2**32 - 1),
    narrow=st.sampled_from([1, 4, model.NARROW, 10**9]),
)
def test_bfs_equals_a_plain_queue_bfs(
    w: int, h: int, density: float, seed: int, narrow: int
) -> None:
    rng = np.random.default_rng(seed)
    free = rng.random(w * h) >= density
    sources = sorted(set(rng.integers(0, w * h, int(rng.integers(1, 5))).tolist()))
    floor = _Floor(w, h, free)
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(model, "NARROW", narrow)
        got = Instance._bfs(floor, sources)  # type: ignore[arg-type]
    assert got.dtype == np.int32
    assert got.tolist() == reference(w, h, free.tolist(), sources)


@settings(max_examples=40, deadline=None)
@given(
    w=st.integers(1, 20),
    h=st.integers(1, 20),
    density=st.floats(0.0, 0.5),
    seed=st.integers(0, 2**32 - 1),
)
def test_the_simulators_grid_keeps_its_moves_fields_and_sensing(
    w: int, h: int, density: float, seed: int
) -> None:
    """``sim.floor.Grid`` builds its tables with numpy and senses lazily: the same neighbours
    (N, S, E, W; none off a blocked cell), distance fields and cells within r as the loops."""
    from sim.floor import UNREACH, Grid

    rng = np.random.default_rng(seed)
    free = (rng.random(w * h) >= density).tolist()
    g = Grid(w, h, free)
    for v in range(w * h):
        x, y = v % w, v // w
        cand = [(v - w, y > 0), (v + w, y < h - 1), (v + 1, x < w - 1), (v - 1, x > 0)]
        want = tuple(c for c, ok in cand if ok and free[v] and free[c])
        assert g.nbrs[v] == want and g.succ[v] == (*want, v)
        for r in (0, 2):
            assert g.within(r)[v] == tuple(
                yy * w + xx
                for yy in range(h)
                for xx in range(w)
                if abs(xx - x) + abs(yy - y) <= r and free[yy * w + xx]
            )
    goals = sorted(set(rng.integers(0, w * h, 3).tolist()))
    field = g.distance_field(frozenset(goals))
    # a goal on a blocked cell is at 0 and expands nowhere
    ref = reference(w, h, free, [v for v in goals if free[v]])
    for v in range(w * h):
        want = 0 if v in goals else (UNREACH if ref[v] >= UNREACHABLE or not free[v] else ref[v])
        assert field[v] == want
