"""Timing of congestion-aware space-time A* on a 50 x 50 floor, next to networkx.astar_path.

The floor has aisles: walls on every fifth column with a gap every sixth row (16% blocked).
The congestion map is populated by ``N_ROUTES`` AGV routes (shortest paths between random
cells, starting at random slots 0..10); states where the others' load reaches 2 (kappa_star
3 with the planning AGV) are penalised ("congested"), or, as a stress case, every state
another AGV is predicted in ("dense": load >= 1). Queries are random start/goal pairs.

Run: ``.venv/bin/python -m pytest benchmarks/test_astar.py --benchmark-only -o addopts=''``
Side by side in one process (the table in docs/results/simulator.md):
``.venv/bin/python benchmarks/test_astar.py``
"""

from __future__ import annotations

import itertools
import statistics
import time
from collections.abc import Callable, Iterator
from typing import Any

import networkx as nx
import numpy as np
import pytest

from heuristics.astar import SpaceTimeAStar
from heuristics.policies import shortest_path
from sim.congestion import Route, extend, occupancy, penalised
from sim.floor import Grid

SIDE = 50
N_ROUTES = 400
N_QUERIES = 200
HORIZON = 64


def aisle_grid(side: int = SIDE) -> Grid:
    free = [not (x % 5 == 2 and y % 6 != 0) for y in range(side) for x in range(side)]
    return Grid(side, side, free)


def setup(seed: int = 0, threshold: int = 2) -> tuple[Grid, frozenset[int], list[tuple[int, int]]]:
    grid = aisle_grid()
    rng = np.random.default_rng(seed)
    cells = [v for v in range(grid.n) if grid.free[v]]
    routes: list[Route | None] = []
    for _ in range(N_ROUTES):
        a, b = (int(x) for x in rng.choice(cells, 2, replace=False))
        t0 = int(rng.integers(0, 11))
        routes.append(
            (-t0, extend(list(shortest_path(grid, a, frozenset({b}))), 4))
        )  # started t0 slots ago
    counts = occupancy(routes, 0, HORIZON, grid.n)
    pen = penalised(counts, 0, threshold)
    queries = [tuple(int(x) for x in rng.choice(cells, 2, replace=False)) for _ in range(N_QUERIES)]
    return grid, pen, queries  # type: ignore[return-value]


def nx_grid(grid: Grid) -> nx.Graph:
    g = nx.Graph()
    for v in range(grid.n):
        for w in grid.nbrs[v]:
            g.add_edge(v, w)
    return g


def ours(grid: Grid, pen: frozenset[int], heuristic: str) -> Callable[[int, int], Any]:
    planner = SpaceTimeAStar(grid, p_congestion=10, slack=32, heuristic=heuristic)  # type: ignore[arg-type]

    def run(a: int, b: int) -> Any:
        return planner.plan(a, 0, frozenset({b}), pen)

    return run


def networkx(grid: Grid) -> Callable[[int, int], Any]:
    g = nx_grid(grid)
    w = grid.width

    def h(u: int, v: int) -> int:
        return abs(u % w - v % w) + abs(u // w - v // w)

    return lambda a, b: nx.astar_path(g, a, b, heuristic=h)


@pytest.fixture(scope="module", params=[2, 1], ids=["congested", "dense"])
def world(request: Any) -> tuple[Grid, frozenset[int], list[tuple[int, int]]]:
    return setup(threshold=request.param)


def _cycle(queries: list[tuple[int, int]]) -> Iterator[tuple[int, int]]:
    return itertools.cycle(queries)


@pytest.mark.parametrize("heuristic", ["manhattan", "exact"])
@pytest.mark.parametrize("populated", [True, False], ids=["map", "empty"])
def test_astar_50x50(benchmark: Any, world: Any, heuristic: str, populated: bool) -> None:
    grid, pen, queries = world
    run = ours(grid, pen if populated else frozenset(), heuristic)
    for _a, b in queries:  # warm the distance-field caches, as in an episode
        grid.distance_field(frozenset({b}))
        grid.manhattan_field(frozenset({b}))
    it = _cycle(queries)
    benchmark(lambda: run(*next(it)))


def test_networkx_astar_50x50(benchmark: Any, world: Any) -> None:
    grid, _, queries = world
    run = networkx(grid)
    it = _cycle(queries)
    benchmark(lambda: run(*next(it)))


def side_by_side(repeat: int = 3) -> dict[str, tuple[float, float]]:
    """(median, p95) ms per plan of each variant, measured interleaved in one process."""
    grid, pen, queries = setup(threshold=2)
    _, dense, _ = setup(threshold=1)
    for _, b in queries:
        grid.distance_field(frozenset({b}))
        grid.manhattan_field(frozenset({b}))
    variants = {
        "ours, congested map (load >= 2), h=manhattan": ours(grid, pen, "manhattan"),
        "ours, congested map (load >= 2), h=exact": ours(grid, pen, "exact"),
        "ours, dense map (load >= 1), h=manhattan": ours(grid, dense, "manhattan"),
        "ours, dense map (load >= 1), h=exact": ours(grid, dense, "exact"),
        "ours, empty map, h=manhattan": ours(grid, frozenset(), "manhattan"),
        "ours, empty map, h=exact": ours(grid, frozenset(), "exact"),
        "networkx.astar_path (static)": networkx(grid),
    }
    times: dict[str, list[float]] = {k: [] for k in variants}
    for _ in range(repeat):
        for a, b in queries:
            for name, fn in variants.items():
                t0 = time.perf_counter()
                fn(a, b)
                times[name].append(time.perf_counter() - t0)
    return {
        k: (1000 * statistics.median(v), 1000 * statistics.quantiles(v, n=20)[-1])
        for k, v in times.items()
    }


if __name__ == "__main__":
    for thr in (2, 1):
        pen = setup(threshold=thr)[1]
        print(f"50x50 aisles, {N_ROUTES} routes, load >= {thr}: {len(pen)} penalised states")
    grid, pen, queries = setup(threshold=2)
    planner = SpaceTimeAStar(grid, 10, 32, "manhattan")
    exp = [planner.plan(a, 0, frozenset({b}), pen).expanded for a, b in queries]
    dist = [grid.distance_field(frozenset({b}))[a] for a, b in queries]
    print(
        f"queries: median distance {statistics.median(dist)}, median expansions "
        f"(congested, manhattan) {statistics.median(exp)}, max {max(exp)}"
    )
    res = side_by_side()
    ref = res["networkx.astar_path (static)"][0]
    print("| variant | median ms/plan | p95 ms | median ratio to networkx |")
    print("|---|---|---|---|")
    for k, (med, p95) in res.items():
        print(f"| {k} | {med:.3f} | {p95:.3f} | {med / ref:.2f} |")
