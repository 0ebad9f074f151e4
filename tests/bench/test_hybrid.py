"""The exact solvers start from SA/LNS by default: never a worse plan than SA's (same seed)."""

from __future__ import annotations

import numpy as np
import pytest

from bench.hybrid import MIN_EXACT_SHARE, sa_start, solve_exact
from instances.generate import config_for, generate
from models.params import ExactParams


@pytest.mark.parametrize("method", ["cpsat", "milp"])
def test_exact_never_worse_than_sa(method: str) -> None:
    """Never worse than the SA/LNS plan it started from; and that start is the standalone
    seeded SA run whenever neither SA run was cut by the clock (bench/hybrid.py's guarantee:
    on a loaded machine SA can be cut at (1 - MIN_EXACT_SHARE) T, and the cut run is then the
    start, possibly worse than an uncut one)."""
    inst = generate(config_for("small", agents=2, lines=5, seed=1))
    limit = 4.0  # SA/LNS takes 1-2 s of it here: below the cut, so the equality is checked
    res = solve_exact(inst, method, ExactParams(time_limit=limit), seed=0)  # type: ignore[arg-type]
    sa = sa_start(inst, limit, seed=0)
    assert sa.makespan is not None and res.makespan is not None
    start = res.stats["sa_makespan"]
    assert res.makespan <= start
    cut = (1 - MIN_EXACT_SHARE) * limit - 0.5  # a run this close to the cap may have been cut
    if sa.runtime_s < cut and res.stats["sa_time_s"] < cut:
        assert start == sa.makespan and res.makespan <= sa.makespan  # the same seeded run
    assert res.bound is not None and res.bound <= res.makespan


def test_explicit_warm_start_skips_sa() -> None:
    inst = generate(config_for("small", agents=2, lines=3, seed=0))
    sa = sa_start(inst, 2.0, seed=0)
    res = solve_exact(inst, "cpsat", ExactParams(time_limit=2, warm_start=sa.plan))
    assert "sa_makespan" not in res.stats
    assert np.isfinite(res.runtime_s)
