"""MAPD controllers: space-time A* under vertex and swap reservations, token passing runs
that deliver every task with zero conflicts, reproducibly."""

from __future__ import annotations

import numpy as np
import pytest

from heuristics.astar import SpaceTimeAStar
from heuristics.mapd import TokenPassing
from heuristics.reservations import Reservations
from sim.floor import Grid
from sim.mapd import run_mapd, start_cells, task_stream
from tests.sim.test_mapd import warehouse


def conflict_free(a: tuple[int, ...], b: tuple[int, ...]) -> bool:
    """Two paths from the same slot (the shorter one stays at its end)."""
    n = max(len(a), len(b))
    pa = list(a) + [a[-1]] * (n - len(a))
    pb = list(b) + [b[-1]] * (n - len(b))
    if any(x == y for x, y in zip(pa, pb, strict=True)):
        return False
    return not any(pa[i] == pb[i + 1] and pb[i] == pa[i + 1] for i in range(n - 1))


def test_reserved_search_avoids_vertex_and_swap_conflicts() -> None:
    grid = Grid(5, 2, [True] * 10)  # two rows: room to step aside
    table = Reservations(grid.n, 64)
    other = (4, 3, 2, 1, 0)  # agent 1 runs west along row 0
    table.reserve(1, 0, other)
    table.park(1, 0, len(other) - 1)
    res = SpaceTimeAStar(grid, 0, 16, "exact").plan_reserved(0, 0, frozenset({4}), table, 0, True)
    assert res.found and res.cells[-1] == 4 and conflict_free(res.cells, other)
    assert len(res.cells) > 5 and any(c >= 5 for c in res.cells)  # it stepped aside


def test_parking_waits_until_the_goal_is_free_for_good() -> None:
    grid = Grid(4, 1, [True] * 4)
    astar = SpaceTimeAStar(grid, 0, 16, "exact")
    table = Reservations(grid.n, 64)
    table.reserve(1, 5, (3,))  # agent 1 passes cell 3 at slot 5
    assert astar.plan_reserved(0, 0, frozenset({3}), table, 0, park=False).arrival == 3
    res = astar.plan_reserved(0, 0, frozenset({3}), table, 0, park=True)
    assert res.found and res.arrival == 6  # it may stay only once nobody comes after it
    blocked = Reservations(grid.n, 64)
    blocked.reserve(1, 0, (3, 3, 3, 3, 3, 2))  # leaving 3 for 2 at slot 5 ...
    blocked.park(1, 2, 5)  # ... and staying there: 3 is cut off for good
    assert not astar.plan_reserved(0, 0, frozenset({3}), blocked, 0, park=True).found


@pytest.mark.parametrize("method", ["tp", "greedy"])
def test_token_passing_delivers_everything_conflict_free_and_reproducibly(method: str) -> None:
    prob = warehouse()

    def once(seed: int) -> dict[str, object]:
        rng = np.random.default_rng(seed)
        tasks = task_stream(prob, 120, 1.0, rng)
        starts = start_cells(prob, 30, rng)
        res = run_mapd(prob, tasks, starts, TokenPassing(prob, starts, method), rng)  # type: ignore[arg-type]
        assert all(0 <= p <= d for p, d in zip(res.picked_at, res.delivered_at, strict=True))
        m = dict(res.metrics)
        for timing in ("runtime_s", "planner_s"):
            m.pop(timing)
        return m

    m = once(4)
    assert m["tasks_done"] == 120 and not m["failed"]
    assert m["conflicts"] == 0 and m["deviations"] == 0
    assert (m["sent_on"] > 0) == (method == "greedy")  # paths extended past a needed cell
    assert isinstance(m["service_time"], float) and m["service_time"] > 0
    assert once(4) == m and once(5) != m


def test_pymapf_peer_runs_the_same_stream_conflict_free() -> None:
    pytest.importorskip("pymapf")
    from heuristics.mapd_pibt import PymapfPibt

    prob = warehouse()
    rng = np.random.default_rng(2)
    tasks = task_stream(prob, 60, 1.0, rng)
    starts = start_cells(prob, 20, rng)
    res = run_mapd(prob, tasks, starts, PymapfPibt(prob, 20, rng), rng)
    assert res.metrics["tasks_done"] == 60 and res.metrics["conflicts"] == 0
