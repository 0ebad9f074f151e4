"""Timing: space-time A* on the paper's 10 x 10 floor.

The A* suite (``test_astar.py``) times 50 x 50; the issue also asks for 10 x 10. The floor is
the paper preset's (K = 60, seed 0: stations in columns), the congestion map is built from 60
random shortest-path routes, queries are random free-cell pairs (all seeded).

Run (from the repository root):
``pytest benchmarks/test_astar_paper_floor.py --benchmark-only -o addopts=''``
"""

from __future__ import annotations

import itertools
from typing import Any

import numpy as np
import pytest

from heuristics.astar import SpaceTimeAStar
from heuristics.policies import shortest_path
from instances.model import Instance
from sim.congestion import Route, extend, occupancy, penalised
from sim.floor import Grid

N_ROUTES = 60
N_QUERIES = 200
HORIZON = 48


@pytest.fixture(scope="module")
def world(paper_k60: Instance) -> tuple[Grid, frozenset[int], list[tuple[int, int]]]:
    grid = Grid.of(paper_k60)
    rng = np.random.default_rng(0)
    cells = [v for v in range(grid.n) if grid.free[v]]
    routes: list[Route | None] = []
    for _ in range(N_ROUTES):
        a, b = (int(x) for x in rng.choice(cells, 2, replace=False))
        routes.append(
            (-int(rng.integers(0, 11)), extend(list(shortest_path(grid, a, frozenset({b}))), 4))
        )
    pen = penalised(occupancy(routes, 0, HORIZON, grid.n), 0, 2)
    queries = [tuple(int(x) for x in rng.choice(cells, 2, replace=False)) for _ in range(N_QUERIES)]
    for _, b in queries:  # warm the distance-field caches, as in an episode
        grid.distance_field(frozenset({b}))
        grid.manhattan_field(frozenset({b}))
    return grid, pen, queries  # type: ignore[return-value]


@pytest.mark.parametrize("populated", [True, False], ids=["map", "empty"])
def test_astar_10x10(benchmark: Any, world: Any, populated: bool) -> None:
    grid, pen, queries = world
    planner = SpaceTimeAStar(grid, p_congestion=10, slack=32, heuristic="exact")
    it = itertools.cycle(queries)
    mask = pen if populated else frozenset()

    def run() -> Any:
        a, b = next(it)
        return planner.plan(a, 0, frozenset({b}), mask)

    res = benchmark(run)
    assert res.found
