"""Timing of the big MovingAI floor (warehouse-20-40-10-2-2, 340 x 164, 38,736 free cells
after stations): generation at K = 100, and one K = 100 comm episode with space-time A*
(greedy MRTA). Peak memory of the same cases: ``python -m benchmarks.big_map``.

Run: ``.venv/bin/python -m pytest benchmarks/test_big_map.py --benchmark-only -o addopts=''``
"""

from __future__ import annotations

from typing import Any

import pytest

from bench.compose import simulate
from instances.generate import config_for, generate
from instances.model import Instance
from sim.config import SimConfig

BIG = "warehouse-20-40-10-2-2.map"


@pytest.fixture(scope="module")
def big_k100() -> Instance:
    return generate(config_for("paper", map=BIG, agents=100, seed=0))


def test_generate_big_map_k100(benchmark: Any) -> None:
    inst = benchmark.pedantic(
        generate, args=(config_for("paper", map=BIG, agents=100, seed=0),), rounds=1
    )
    assert inst.n_agents == 100


def test_episode_big_map_k100(benchmark: Any, big_k100: Instance) -> None:
    cfg = SimConfig(scheme="comm", mrta="greedy")
    res = benchmark.pedantic(simulate, args=(big_k100, cfg, 0), rounds=1, iterations=1)
    benchmark.extra_info.update({k: res.metrics[k] for k in ("makespan", "astar_calls")})
    assert res.metrics["tasks_done"] == big_k100.n_tasks
