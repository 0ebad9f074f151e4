"""Space-time A*: shortest on an empty map (vs BFS), optimal cost with penalties (vs a
time-expanded dynamic programme), deadline handling, horizon and unreachable goals."""

from __future__ import annotations

import itertools
from collections import deque

from hypothesis import given
from hypothesis import strategies as st

from heuristics.astar import SpaceTimeAStar
from sim.floor import Grid


@st.composite
def grids(draw: st.DrawFn, max_side: int = 9) -> tuple[Grid, int, frozenset[int]]:
    w, h = draw(st.integers(2, max_side)), draw(st.integers(2, max_side))
    n = w * h
    mask = draw(st.lists(st.sampled_from([True, True, True, False]), min_size=n, max_size=n))
    cells = [i for i in range(n) if mask[i]]
    if len(cells) < 2:
        mask = [True] * n
        cells = list(range(n))
    start = draw(st.sampled_from(cells))
    goals = frozenset(draw(st.lists(st.sampled_from(cells), min_size=1, max_size=3)))
    return Grid(w, h, mask), start, goals


def bfs(grid: Grid, start: int, goals: frozenset[int]) -> int | None:
    dist = {start: 0}
    q = deque([start])
    while q:
        v = q.popleft()
        if v in goals:
            return dist[v]
        for w in grid.nbrs[v]:
            if w not in dist:
                dist[w] = dist[v] + 1
                q.append(w)
    return None


def valid(grid: Grid, cells: tuple[int, ...], start: int, goals: frozenset[int]) -> bool:
    steps = all(b == a or b in grid.nbrs[a] for a, b in itertools.pairwise(cells))
    return cells[0] == start and cells[-1] in goals and steps


@given(g=grids(), heuristic=st.sampled_from(["manhattan", "exact"]), t0=st.integers(0, 50))
def test_empty_map_is_shortest(
    g: tuple[Grid, int, frozenset[int]], heuristic: str, t0: int
) -> None:
    grid, start, goals = g
    res = SpaceTimeAStar(grid, 10, 8, heuristic).plan(start, t0, goals)  # type: ignore[arg-type]
    want = bfs(grid, start, goals)
    if want is None:
        assert not res.found
        return
    assert res.found and valid(grid, res.cells, start, goals)
    assert len(res.cells) - 1 == want == res.cost
    assert res.arrival == t0 + want and not res.late


def brute_cost(
    grid: Grid, start: int, goals: frozenset[int], pen: set[int], p: int, t0: int, t_max: int
) -> int | None:
    """Min g + c over space-time paths arriving by t_max (DP over slots)."""
    inf = 1 << 30
    cost = {start: 0}
    best = inf
    for t in range(t0, t_max + 1):
        for v, c in cost.items():
            if v in goals:
                best = min(best, c + (t - t0))
        nxt: dict[int, int] = {}
        for v, c in cost.items():
            for w in grid.succ[v]:
                c2 = c + (p if (t + 1) * grid.n + w in pen else 0)
                if c2 < nxt.get(w, inf):
                    nxt[w] = c2
        cost = nxt
    return None if best == inf else best


@given(g=grids(max_side=6), data=st.data(), heuristic=st.sampled_from(["manhattan", "exact"]))
def test_cost_is_optimal_with_penalties(
    g: tuple[Grid, int, frozenset[int]], data: st.DataObject, heuristic: str
) -> None:
    grid, start, goals = g
    slack, p, t0 = 4, data.draw(st.integers(1, 6)), 3
    keys = st.integers(t0 * grid.n, (t0 + 20) * grid.n)
    pen = set(data.draw(st.lists(keys, max_size=80)))
    res = SpaceTimeAStar(grid, p, slack, heuristic).plan(  # type: ignore[arg-type]
        start, t0, goals, frozenset(pen)
    )
    d = bfs(grid, start, goals)
    if d is None:
        assert not res.found
        return
    want = brute_cost(grid, start, goals, pen, p, t0, t0 + d + slack)
    assert res.found and valid(grid, res.cells, start, goals)
    assert res.cost == want
    c = sum(p for i, v in enumerate(res.cells[1:], 1) if (t0 + i) * grid.n + v in pen)
    assert res.cost == len(res.cells) - 1 + c


def test_penalty_makes_a_detour_or_a_wait() -> None:
    grid = Grid(5, 3, [True] * 15)
    planner = SpaceTimeAStar(grid, p_congestion=10, slack=6)
    straight = planner.plan(5, 0, frozenset({9}))
    assert straight.cells == (5, 6, 7, 8, 9)
    pen = frozenset({2 * 15 + 7})  # the middle cell at slot 2
    around = planner.plan(5, 0, frozenset({9}), pen)
    assert around.cost == 5 and 7 not in around.cells[2:3]


def test_deadline_bounds_the_search_or_flags_lateness() -> None:
    grid = Grid(7, 1, [True] * 7)
    planner = SpaceTimeAStar(grid, p_congestion=100, slack=10)
    pen = frozenset((t * 7 + 3) for t in range(0, 8))  # cell 3 congested for slots 0..7
    free_wait = planner.plan(0, 0, frozenset({6}), pen)
    assert free_wait.arrival >= 9 and not free_wait.late  # waits until the jam clears
    on_time = planner.plan(0, 0, frozenset({6}), pen, latest=7)
    assert on_time.arrival <= 7 and not on_time.late  # pays the penalty to be in time
    hopeless = planner.plan(0, 0, frozenset({6}), pen, latest=4)
    assert hopeless.found and hopeless.late


def test_unreachable_goal_is_a_clean_no_path() -> None:
    grid = Grid(3, 3, [True, False, True, True, False, True, True, False, True])
    res = SpaceTimeAStar(grid).plan(0, 0, frozenset({2}))
    assert not res.found and res.cells == (0,)
