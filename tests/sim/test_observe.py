"""Observations within Manhattan radius r."""

from __future__ import annotations

from hypothesis import given
from hypothesis import strategies as st

from sim.floor import Grid
from sim.observe import neighbour_lists, observe


@given(pos=st.lists(st.integers(0, 35), min_size=1, max_size=12), r=st.integers(0, 3))
def test_neighbours_match_brute_force(pos: list[int], r: int) -> None:
    grid = Grid(6, 6, [True] * 36)
    near = neighbour_lists(grid, pos, r)
    last = [k % 5 for k in range(len(pos))]
    for k, p in enumerate(pos):
        want = [
            j
            for j, q in enumerate(pos)
            if j != k and abs(q % 6 - p % 6) + abs(q // 6 - p // 6) <= r
        ]
        assert near[k] == want
        obs = observe(grid, pos, last, k, r)
        assert [j for j, _, _ in obs.neighbours] == want
        assert all(a == last[j] and c == pos[j] for j, c, a in obs.neighbours)
