"""Timing of whole simulator episodes (paper preset, greedy MRTA so the assigner does not
dominate) and of the hot parts: one floor slot, the comm scheme's map build.

Run: ``.venv/bin/python -m pytest benchmarks/test_sim.py --benchmark-only -o addopts=''``
Targets (docs/results/simulator.md): a K=60 comm episode <= 2 s of runtime_s, K=100 <= 5 s.
The K=60 greedy comm episode and one edge-server slot are the "Per-slot bookkeeping" figures
of docs/results/sa.md.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from bench.compose import simulate
from heuristics.route_matrix import RouteMatrix
from instances.generate import config_for, generate
from instances.model import Instance
from sim.config import Scheme, SimConfig
from sim.congestion import EdgeServer
from sim.floor import Floor, Grid


@pytest.fixture(scope="module", params=[60, 100], ids=["K60", "K100"])
def paper(request: Any) -> Instance:
    inst = generate(config_for("paper", agents=request.param, seed=0))
    _ = inst.cell_distances, inst.arrays, inst.via_resupply  # built once, like a loaded file
    return inst


@pytest.mark.parametrize("scheme", ["uncontrolled", "local", "comm"])
def test_episode(benchmark: Any, paper: Instance, scheme: Scheme) -> None:
    cfg = SimConfig(scheme=scheme, mrta="greedy")
    res = benchmark.pedantic(simulate, args=(paper, cfg, 0), rounds=2, iterations=1)
    benchmark.extra_info.update(
        {k: res.metrics[k] for k in ("makespan", "runtime_s", "astar_calls", "planner_cpu_s")}
    )
    assert not res.metrics["failed"]


def test_comm_episode_greedy_k60(benchmark: Any, paper_k60: Instance) -> None:
    """The K=60 greedy comm episode of docs/results/sa.md ("Per-slot bookkeeping"): min of 3
    rounds after a warm-up; A*'s share (``planner_cpu_s``) in extra_info."""
    cfg = SimConfig(scheme="comm", mrta="greedy")
    simulate(paper_k60, cfg, 0)
    res = benchmark.pedantic(simulate, args=(paper_k60, cfg, 0), rounds=3, iterations=1)
    benchmark.extra_info.update(
        {k: res.metrics[k] for k in ("makespan", "runtime_s", "astar_calls", "planner_cpu_s")}
    )
    assert not res.metrics["failed"] and res.metrics["makespan"] == 445


def test_comm_upload_and_snapshot_k60(benchmark: Any) -> None:
    """One slot of the edge server at K=60: every AGV's route in one gather, then M_global."""
    rng = np.random.default_rng(0)
    paths = RouteMatrix(60)
    for k in range(60):
        paths.set(k, 0, rng.integers(0, 100, 30).tolist())
    srv = EdgeServer(60, 100, 48, 4, 2)
    agents = np.arange(60)
    start, left = np.full(60, 5), paths.length - 5
    stay = np.where(agents % 10 == 0, agents, -1)  # some idle ones

    def slot() -> None:
        srv.receive_rows(5, agents, paths.cells, agents, start, left, stay)
        srv.snapshot(5)

    benchmark(slot)


def test_floor_step_k100(benchmark: Any) -> None:
    grid = Grid(10, 10, [True] * 100)
    rng = np.random.default_rng(0)
    starts = rng.integers(0, 100, 100).tolist()
    floor = Floor(grid, starts, 3, 3, 3, rng, 2)

    def step() -> None:
        desired = [grid.nbrs[p][int(rng.integers(len(grid.nbrs[p])))] for p in floor.pos]
        floor.step(desired)

    benchmark(step)


def test_map_build_k100(benchmark: Any) -> None:
    rng = np.random.default_rng(0)
    srv = EdgeServer(100, 100, 48, 4, 2)
    for k in range(100):
        srv.receive(k, 0, 0, rng.integers(0, 100, 30).tolist())
    benchmark(srv.snapshot, 5)
