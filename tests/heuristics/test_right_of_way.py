"""Right of way (paper, Section 4.4) and the strict-physics wait rule."""

from __future__ import annotations

import itertools

from heuristics.right_of_way import RightOfWay, strict_waits
from sim.floor import Grid

# 3 x 3 open floor; flat index y * 3 + x; centre 4, north 1, south 7, west 3, east 5
GRID = Grid(3, 3, [True] * 9)
ROW = RightOfWay(GRID)


def test_direction_order_north_south_east_west() -> None:
    # four AGVs entering the centre from each side: N-bound (from 7), S-bound (from 1), ...
    moves = {"north": (7, 4), "south": (1, 4), "east": (3, 4), "west": (5, 4)}
    order = ["north", "south", "east", "west"]
    for (a, da), (b, db) in itertools.permutations(enumerate(order), 2):
        k_src, k_dst = moves[da]
        j_src, j_dst = moves[db]
        # k yields to j exactly when j's direction ranks first (ids equal in rank: 0 and 1)
        assert ROW.yields(0, k_src, k_dst, 1, j_src, j_dst) == (b < a), (da, db)


def test_same_direction_lower_id_wins_and_stayers_never_yield() -> None:
    assert ROW.yields(2, 3, 4, 1, 0, 1)  # both eastbound: id 1 goes first
    assert not ROW.yields(1, 0, 1, 2, 3, 4)
    assert not ROW.yields(0, 4, 4, 1, 7, 4)  # k stays: nothing to yield
    assert not ROW.yields(0, 7, 4, 1, 4, 4)  # j stays: no right of way involved


def _rank(k: int, src: int, dst: int) -> tuple[int, int]:
    return ROW.rank(k, src, dst)


def test_strict_waits_head_on_swap_both_wait() -> None:
    assert strict_waits({0: 3, 1: 4}, {0: 4, 1: 3}, _rank) == {0, 1}


def test_strict_waits_one_winner_per_cell_and_chains() -> None:
    # 0 (northbound from 7) and 1 (eastbound from 3) both want 4: 0 wins by direction
    assert strict_waits({0: 7, 1: 3}, {0: 4, 1: 4}, _rank) == {1}
    # 2 follows 1 into 3 while 1 must wait: the wait propagates to 2
    assert strict_waits({0: 7, 1: 3, 2: 0}, {0: 4, 1: 4, 2: 3}, _rank) == {1, 2}


def test_strict_waits_following_and_rotation_are_legal() -> None:
    assert strict_waits({0: 3, 1: 4}, {0: 4, 1: 5}, _rank) == set()  # follow a leaver
    ring = {0: 0, 1: 1, 2: 4, 3: 3}  # 0 -> 1 -> 4 -> 3 -> 0
    assert strict_waits(ring, {0: 1, 1: 4, 2: 3, 3: 0}, _rank) == set()
    assert strict_waits({0: 3, 1: 4}, {0: 4, 1: 4}, _rank) == {0}  # into a stayer's cell
