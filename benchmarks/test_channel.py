"""Channel timing: trace generation (goal: K=100, 10^5 slots in <= 1 s) and the closed form.

Run: ``.venv/bin/python -m pytest benchmarks/test_channel.py --benchmark-only -o addopts=''``
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from sim.channel import ChannelConfig, generate_trace, montecarlo, p_success

SPECS = {
    "C60_S1_D2": ChannelConfig(60, 1, 2),
    "C60_S2_D2": ChannelConfig(60, 2, 2),
    "C60_S4_D2_sigma0.1": ChannelConfig(60, 4, 2, 0.1),
    "C60_S2_D2_periodic": ChannelConfig(60, 2, 2, access="periodic"),
    "C1_S1_D25": ChannelConfig(1, 1, 25),
}


@pytest.mark.parametrize("name", sorted(SPECS))
def test_generate_trace_k100_1e5_slots(benchmark: Any, name: str) -> None:
    cfg = SPECS[name]
    tr = benchmark.pedantic(
        lambda: generate_trace(cfg, 100, 100_000, np.random.default_rng(0)), rounds=3, iterations=1
    )
    assert tr.ok.shape == (100_000, 100)


def test_montecarlo_k60_1e5_slots(benchmark: Any) -> None:
    cfg = ChannelConfig(60, 2, 2, 0.1)
    p, se = benchmark.pedantic(
        lambda: montecarlo(cfg, 60, 100_000, np.random.default_rng(0)), rounds=3, iterations=1
    )
    assert abs(p - p_success(cfg, 60)) < 5 * se


def test_closed_form_grid(benchmark: Any) -> None:
    """Fig. 4 (b)/(c) grid: S = 1..4, K = 1..150 (600 exact evaluations)."""
    cfgs = [ChannelConfig(60, s, 2) for s in (1, 2, 3, 4)]
    benchmark(lambda: [p_success(c, k) for c in cfgs for k in range(1, 151)])
