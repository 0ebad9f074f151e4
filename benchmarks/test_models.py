"""Timing of one exact solve per model on a small instance (K = 3, 12 tasks, proven optimal).

Run: ``.venv/bin/python -m pytest benchmarks/test_models.py --benchmark-only -o addopts=''``
Figures: ``docs/results/exact.md``.
"""

from __future__ import annotations

from typing import Any

import pytest

from instances.model import Instance
from models.cpsat import solve_cpsat
from models.milp import solve_milp
from models.params import ExactParams

PARAMS = ExactParams(time_limit=60.0, threads=1)


@pytest.mark.parametrize("solve", [solve_cpsat, solve_milp], ids=["cpsat", "milp"])
def test_small_solve(benchmark: Any, small_instance: Instance, solve: Any) -> None:
    small_instance.arrays  # noqa: B018  (warm the cached tables outside the timing)
    res = benchmark.pedantic(solve, args=(small_instance, PARAMS), rounds=3, iterations=1)
    assert res.status == "optimal"
