"""Strict physics (one AGV per cell, no swaps): the floor's fault accounting, who waits, and
head-on, swap and three-way contention under every scheme without a shared cell or a swap."""

from __future__ import annotations

import numpy as np
import pytest

from heuristics.policies import CommPolicy, LocalPolicy, UncontrolledPolicy
from heuristics.right_of_way import RightOfWay, strict_waits
from sim.config import SimConfig
from sim.floor import Floor, Grid
from sim.protocols import Goal
from sim.trace import IdealTrace

W, H = 5, 3
GRID = Grid(W, H, [True] * (W * H))


def strict_floor(starts: list[int], grid: Grid = GRID, delay: int = 0) -> Floor:
    return Floor(grid, starts, delay, 0, 3, np.random.default_rng(0), 0, physics="strict")


def test_entering_a_cell_someone_stays_in_is_a_counted_fault() -> None:
    f = strict_floor([6, 7])
    out = f.step([7, 7])
    assert out.conflicts == 1 and out.contested_cells == [7] and f.pos == [6, 7]
    assert out.collisions == 0 and out.congestion_events == 0


def test_swap_and_shared_target_are_faults_following_and_rotation_are_not() -> None:
    f = strict_floor([6, 7])
    assert f.step([7, 6]).conflicts == 1 and f.pos == [6, 7]
    g = strict_floor([6, 8])
    assert g.step([7, 7]).conflicts == 1 and g.pos == [6, 8]
    h = strict_floor([5, 6, 7])  # a train: each enters the cell the one ahead leaves
    assert h.step([6, 7, 8]).conflicts == 0 and h.pos == [6, 7, 8]
    r = strict_floor([0, 1, 6, 5])  # a 2 x 2 rotation of four
    assert r.step([1, 6, 5, 0]).conflicts == 0 and r.pos == [1, 6, 5, 0]


def test_a_cancelled_move_cancels_the_moves_behind_it() -> None:
    f = strict_floor([5, 6, 8], delay=2)
    out = f.step([6, 7, 7])  # 1 and 2 both claim 7; 0 follows 1, which now stays
    assert out.conflicts == 1 and f.pos == [5, 6, 8]
    assert out.collided == [0, 1, 2] and f.frozen == [2, 2, 2]


def test_strict_start_cells_must_differ() -> None:
    with pytest.raises(ValueError, match="one cell"):
        strict_floor([3, 3])


def test_strict_waits_rules() -> None:
    rank = RightOfWay(GRID).rank
    # two movers into 7 from west (6, eastbound) and north (2, southbound): south wins
    assert strict_waits({0: 6, 1: 2}, {0: 7, 1: 7}, rank) == {0}
    # a swap: both wait; a follower behind a waiting AGV waits too
    assert strict_waits({0: 6, 1: 7, 2: 5}, {0: 7, 1: 6, 2: 6}, rank) == {0, 1, 2}
    # a stayer blocks; a train and a rotation go
    assert strict_waits({0: 6, 1: 7}, {0: 7, 1: 7}, rank) == {0}
    assert strict_waits({0: 5, 1: 6}, {0: 6, 1: 7}, rank) == set()
    assert strict_waits({0: 0, 1: 1, 2: 6, 3: 5}, {0: 1, 1: 6, 2: 5, 3: 0}, rank) == set()


CASES = {
    "head_on": ([5, 9], [9, 5]),
    "swap": ([6, 7], [7, 6]),
    "three_way": ([5, 9, 2], [9, 5, 12]),
    "three_way_blocked": ([5, 9, 2, 7], [9, 5, 12, -1]),  # AGV 3 idles in the crossing
}


def make(scheme: str, k: int) -> UncontrolledPolicy | LocalPolicy | CommPolicy:
    cfg = SimConfig(scheme=scheme, physics="strict")  # type: ignore[arg-type]
    if scheme == "uncontrolled":
        return UncontrolledPolicy(GRID, cfg, k)
    if scheme == "local":
        return LocalPolicy(GRID, cfg, k)
    return CommPolicy(GRID, cfg, k, IdealTrace(k))


@pytest.mark.parametrize("scheme", ["uncontrolled", "local", "comm"])
@pytest.mark.parametrize("case", sorted(CASES))
def test_no_shared_cell_and_no_swap_under_every_scheme(scheme: str, case: str) -> None:
    starts, targets = CASES[case]
    f = Floor(GRID, starts, 3, 0, 3, np.random.default_rng(1), 2, physics="strict")
    policy = make(scheme, len(starts))
    goals = [Goal(frozenset({c} if c >= 0 else ()), i, None, False) for i, c in enumerate(targets)]
    conflicts = 0
    for t in range(60):
        before = list(f.pos)
        idle = Goal(frozenset(), -1, None, False)
        live = [g if f.pos[k] not in g.cells else idle for k, g in enumerate(goals)]
        conflicts += f.step(policy.decide(t, f, live)).conflicts
        after = f.pos
        assert len(set(after)) == len(after), f"slot {t}: shared cell {after}"
        for k in range(len(after)):
            for j in range(k + 1, len(after)):
                swapped = after[k] == before[j] and after[j] == before[k] and after[k] != before[k]
                assert not swapped, f"slot {t}: AGVs {k} and {j} swapped"
    arrived = all(c < 0 or f.pos[k] == c for k, c in enumerate(targets))
    if scheme == "comm":  # ideal comm: every wait decided from fresh routes, no fault
        assert conflicts == 0
        # a direct swap and a crossing held by an idle AGV deadlock the soft-penalty planner
        # (documented in docs/simulator.md); the MAPD runner's hard reservations do not
        assert arrived or case in ("swap", "three_way_blocked")
    if scheme == "uncontrolled" and case in ("head_on", "swap"):
        assert conflicts > 0  # shortest paths straight into each other: reported faults
