"""Floor physics of one slot: moves, collisions (shared target, swap), congestion, freezing."""

from __future__ import annotations

import numpy as np
import pytest

from sim.floor import EAST, NORTH, SOUTH, STAY, WEST, Floor, Grid


def open_grid(w: int = 5, h: int = 5, blocked: tuple[int, ...] = ()) -> Grid:
    return Grid(w, h, [v not in blocked for v in range(w * h)])


def floor(starts: list[int], grid: Grid | None = None, kappa: int = 3, jitter: int = 0) -> Floor:
    return Floor(
        grid or open_grid(),
        starts,
        collision_delay=2,
        congestion_delay=4,
        kappa_star=kappa,
        rng=np.random.default_rng(0),
        collision_jitter=jitter,
    )


def test_free_moves_and_actions() -> None:
    f = floor([12, 0])
    out = f.step([7, 1])
    assert f.pos == [7, 1] and out.collisions == 0
    assert f.last_action == [NORTH, EAST]
    f.step([12, 0])
    assert f.last_action == [SOUTH, WEST]
    f.step([12, 0])
    assert f.last_action == [STAY, STAY]


def test_shared_target_collides_and_freezes() -> None:
    f = floor([11, 13, 0])
    out = f.step([12, 12, 1])
    assert out.collisions == 1 and out.collided == [0, 1]
    assert f.pos == [11, 13, 1]
    assert f.frozen[:2] == [2, 2]
    for _ in range(2):  # frozen: the requested move is ignored
        f.step([12, 13, 1])
        assert f.pos[0] == 11
    f.step([12, 13, 1])
    assert f.pos[0] == 12


def test_swap_collides_but_entering_an_occupied_cell_does_not() -> None:
    f = floor([11, 12])
    out = f.step([12, 11])
    assert out.collisions == 1 and f.pos == [11, 12]
    g = floor([11, 12])
    out = g.step([12, 12])  # AGV 1 stays, AGV 0 joins it: legal
    assert out.collisions == 0 and g.pos == [12, 12]


def test_congestion_on_entry_sticks_everyone_in_the_cell() -> None:
    f = floor([12, 12, 11, 0])
    out = f.step([12, 12, 12, 1])
    assert out.congestion_events == 1 and sorted(out.congested) == [0, 1, 2]
    assert f.frozen[:3] == [4, 4, 4] and f.frozen[3] == 0
    out = f.step([12, 12, 12, 0])  # nobody enters: no new event
    assert out.congestion_events == 0


def test_illegal_moves_raise() -> None:
    f = floor([0], grid=open_grid(blocked=(1,)))
    with pytest.raises(ValueError):
        f.step([1])  # blocked
    with pytest.raises(ValueError):
        f.step([6])  # diagonal
    with pytest.raises(ValueError):
        floor([1], grid=open_grid(blocked=(1,)))


def test_jitter_extends_recovery_within_bounds() -> None:
    seen = set()
    for seed in range(20):
        f = Floor(open_grid(), [11, 13], 2, 4, 3, np.random.default_rng(seed), 3)
        f.step([12, 12])
        seen.update(f.frozen)
    assert seen <= {2, 3, 4, 5} and len(seen) > 1


def test_grid_fields() -> None:
    g = open_grid(blocked=(6, 7, 8))
    d = g.distance_field(frozenset({2}))
    assert d[12] == 6  # around the wall: 12 -> 13 -> 14 -> 9 -> 4 -> 3 -> 2
    m = g.manhattan_field(frozenset({2}))
    assert m[12] == 2 and d[12] >= m[12]
    within = g.within(1)
    assert set(within[0]) == {0, 1, 5}
