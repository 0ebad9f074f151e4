"""Navigation schemes: right-of-way order, yielding, conflict-free ideal comm in a corridor,
and the comm scheme's fall back on stale information."""

from __future__ import annotations

import numpy as np
import pytest

from heuristics.policies import CommPolicy, LocalPolicy, UncontrolledPolicy, local_keys
from heuristics.right_of_way import RightOfWay
from sim.config import SimConfig
from sim.floor import Floor, Grid
from sim.protocols import Goal
from sim.trace import ArrayTrace, IdealTrace


def corridor(n: int = 7) -> Grid:
    return Grid(n, 1, [True] * n)


def test_right_of_way_order() -> None:
    grid = Grid(5, 5, [True] * 25)
    rule = RightOfWay(grid)
    c = 12
    north, south, east, west = c - 5, c + 5, c + 1, c - 1
    # AGV 9 moving north beats everything; south beats east and west; east beats west
    assert rule.yields(0, c, south, 9, c, north)
    assert rule.yields(0, c, east, 9, c, south)
    assert rule.yields(0, c, west, 9, c, east)
    assert not rule.yields(0, c, north, 9, c, south)
    # same direction: lower id wins; a staying AGV never has to be given way
    assert rule.yields(5, c, east, 2, c - 2, c - 1)
    assert not rule.yields(2, c, east, 5, c - 2, c - 1)
    assert not rule.yields(0, c, east, 1, c + 1, c + 1)


def goals_to(cells: list[int]) -> list[Goal]:
    return [Goal(frozenset({c}), key=i, latest=None, hold=False) for i, c in enumerate(cells)]


def run(
    policy: object, grid: Grid, starts: list[int], targets: list[int], slots: int = 20
) -> tuple[Floor, int]:
    f = Floor(grid, starts, 3, 3, 3, np.random.default_rng(0), 0)
    goals = goals_to(targets)
    collisions = 0
    for t in range(slots):
        live = [
            g if f.pos[k] not in g.cells else Goal(frozenset(), -1, None, False)
            for k, g in enumerate(goals)
        ]
        out = f.step(policy.decide(t, f, live))  # type: ignore[attr-defined]
        collisions += out.collisions
    return f, collisions


def test_uncontrolled_collides_head_on() -> None:
    grid = corridor()
    _f, coll = run(UncontrolledPolicy(grid, SimConfig(collision_jitter=0), 2), grid, [0, 6], [6, 0])
    assert coll >= 1


def test_ideal_comm_is_collision_free_head_on() -> None:
    grid = corridor()
    pol = CommPolicy(grid, SimConfig(), 2, IdealTrace(2))
    f, coll = run(pol, grid, [0, 6], [6, 0], slots=25)
    assert coll == 0 and f.pos == [6, 0]
    assert pol.yields >= 1


def test_local_yields_and_stays_safety_slots() -> None:
    grid = corridor()
    pol = LocalPolicy(grid, SimConfig(safety_stay=2), 2)
    f, _ = run(pol, grid, [0, 6], [6, 0], slots=40)
    assert f.pos == [6, 0]
    assert pol.yields >= 1 and pol.safety_slots >= 2 * pol.yields - 2


def test_comm_without_uplink_falls_back_to_local_sensing() -> None:
    grid = corridor()
    dead = ArrayTrace(np.zeros((50, 2), dtype=bool))
    pol = CommPolicy(grid, SimConfig(), 2, dead)
    f, _ = run(pol, grid, [0, 6], [6, 0], slots=40)
    st = pol.stats()
    assert st["uplink_success_rate"] == 0.0 and st["mean_info_age"] is None
    assert f.pos == [6, 0]


def test_local_keys_threshold_and_extrapolation() -> None:
    pos = [2, 3, 4, 5]
    pred = [3, 3, 4, 3]  # AGV 0 moves 2 -> 3; AGVs 1 and 2 stay; AGV 3 moves 5 -> 3
    keys = local_keys([0, 1, 2, 3], pos, pred, t=5, n=10, threshold=2, hold=1, horizon=6)
    # cell 3: AGV 1 stays through slot 11, AGVs 0 and 3 arrive at slot 6 and hold 1 slot
    assert keys == {6 * 10 + 3, 7 * 10 + 3}
    keys3 = local_keys([0, 1, 2, 3], pos, pred, t=5, n=10, threshold=3, hold=1, horizon=6)
    assert keys3 == {6 * 10 + 3, 7 * 10 + 3}
    assert local_keys([0, 2], pos, pred, t=5, n=10, threshold=2, hold=1, horizon=6) == set()


def test_trace_size_must_match() -> None:
    with pytest.raises(ValueError):
        CommPolicy(corridor(), SimConfig(), 3, IdealTrace(2))
