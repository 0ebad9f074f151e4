"""Timing of the MAPD benchmark: one whole run on pibt2's warehouse (50 agents, 500 tasks,
frequency 1, seed 0) per method, and one reserved space-time A* query.

Run: ``.venv/bin/python -m pytest benchmarks/test_mapd.py --benchmark-only -o addopts=''``
Target (docs/results/mapd.md): 10 seeds x 500 tasks within minutes on 2 shared cores.
"""

from __future__ import annotations

from typing import Any

import pytest

from bench.mapd import load_problem, run_one
from heuristics.astar import SpaceTimeAStar
from heuristics.reservations import Reservations
from sim.mapd import MapdProblem


@pytest.fixture(scope="module")
def warehouse() -> MapdProblem:
    return load_problem("warehouse.map", "warehouse.map.pd")


@pytest.mark.parametrize("method", ["greedy", "tp"])
def test_mapd_run(benchmark: Any, warehouse: MapdProblem, method: str) -> None:
    res = benchmark.pedantic(
        run_one, args=(warehouse, method, 50, 500, 1.0, 0), rounds=2, iterations=1
    )
    benchmark.extra_info.update({k: res[k] for k in ("service_time", "makespan", "astar_calls")})
    assert res["conflicts"] == 0 and not res["failed"]


def test_reserved_astar_across_the_warehouse(benchmark: Any, warehouse: MapdProblem) -> None:
    grid = warehouse.grid
    table = Reservations(grid.n, 256)
    ends = sorted(warehouse.endpoints)
    astar = SpaceTimeAStar(grid, 0, 64, "exact")
    for k, e in enumerate(ends[1:40]):  # 39 parked agents around the start and goal
        table.park(k + 1, e, 0)
    goal = frozenset({ends[-1]})
    res = benchmark(astar.plan_reserved, ends[0], 0, goal, table, 0, True)
    assert res.found
