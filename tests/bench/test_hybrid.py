"""The exact solvers start from SA/LNS by default: never a worse plan than SA's (same seed)."""

from __future__ import annotations

import numpy as np
import pytest

from bench.hybrid import sa_start, solve_exact
from instances.generate import config_for, generate
from instances.model import Instance
from instances.result import Result
from models.params import ExactParams
from tests.budgets import NO_CAP

# K = 3: both exact models prove this instance's optimum after the SA start; the wall-clock
# cap is out of reach (tests/budgets.py), so SA's deterministic budget decides its plan
LIMIT = NO_CAP


@pytest.fixture(scope="module")
def inst() -> Instance:
    return generate(config_for("small", agents=3, lines=5, seed=1))


@pytest.fixture(scope="module")
def standalone(inst: Instance) -> Result:
    """The standalone seeded SA/LNS run (one for both methods: it does not depend on them)."""
    return sa_start(inst, LIMIT, seed=0)


@pytest.mark.parametrize("method", ["cpsat", "milp"])
def test_exact_never_worse_than_sa(method: str, inst: Instance, standalone: Result) -> None:
    """Never worse than the SA/LNS plan it started from, and that start is the standalone
    seeded SA run (its deterministic budget decides, the cap never binds)."""
    res = solve_exact(inst, method, ExactParams(time_limit=LIMIT), seed=0)  # type: ignore[arg-type]
    sa = standalone
    assert sa.makespan is not None and res.makespan is not None
    assert sa.stats.stopped_by == "budget" and res.stats.stopped_by == "budget"
    assert res.stats.extra["sa_makespan"] == sa.makespan and res.makespan <= sa.makespan
    assert res.bound is not None and res.bound <= res.makespan


def test_explicit_warm_start_skips_sa(inst: Instance, standalone: Result) -> None:
    res = solve_exact(inst, "cpsat", ExactParams(time_limit=NO_CAP, warm_start=standalone.plan))
    assert "sa_makespan" not in res.stats.extra
    assert np.isfinite(res.runtime_s)
