"""Timing: one simulator episode at K = 20.

``test_sim.py`` times K = 60 and K = 100; the issue also asks for K = 20. Paper preset, seed 0,
greedy MRTA (so the assigner does not dominate), each scheme.

Run (from the repository root):
``pytest benchmarks/test_sim_k20.py --benchmark-only -o addopts=''``
"""

from __future__ import annotations

from typing import Any

import pytest

from bench.compose import simulate
from instances.model import Instance
from sim.config import SimConfig


@pytest.mark.parametrize("scheme", ["uncontrolled", "local", "comm"])
def test_episode_k20(benchmark: Any, paper_k20: Instance, scheme: str) -> None:
    _ = paper_k20.cell_distances, paper_k20.arrays, paper_k20.via_resupply
    cfg = SimConfig.model_validate({"scheme": scheme, "mrta": "greedy"})
    res = benchmark.pedantic(simulate, args=(paper_k20, cfg, 0), rounds=3, iterations=1)
    benchmark.extra_info["makespan"] = res.metrics["makespan"]
    assert res.metrics["tasks_done"] == paper_k20.n_tasks
