"""The exact solvers start from SA/LNS by default: never a worse plan than SA's (same seed)."""

from __future__ import annotations

import numpy as np
import pytest

from bench.hybrid import sa_start, solve_exact
from instances.generate import config_for, generate
from models.params import ExactParams


@pytest.mark.parametrize("method", ["cpsat", "milp"])
def test_exact_never_worse_than_sa(method: str) -> None:
    inst = generate(config_for("small", agents=2, lines=8, seed=1))
    limit = 6.0
    sa = sa_start(inst, limit, seed=0)
    res = solve_exact(inst, method, ExactParams(time_limit=limit), seed=0)  # type: ignore[arg-type]
    assert sa.makespan is not None and res.makespan is not None
    assert res.makespan <= sa.makespan
    assert res.stats["sa_makespan"] == sa.makespan  # the same seeded SA run was the start
    assert res.bound is not None and res.bound <= res.makespan


def test_explicit_warm_start_skips_sa() -> None:
    inst = generate(config_for("small", agents=2, lines=3, seed=0))
    sa = sa_start(inst, 2.0, seed=0)
    res = solve_exact(inst, "cpsat", ExactParams(time_limit=2, warm_start=sa.plan))
    assert "sa_makespan" not in res.stats
    assert np.isfinite(res.runtime_s)
