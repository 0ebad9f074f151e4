"""The exact solvers start from SA/LNS by default: never a worse plan than SA's (same seed)."""

from __future__ import annotations

import numpy as np
import pytest

from bench.hybrid import MIN_EXACT_SHARE, sa_start, solve_exact
from instances.generate import config_for, generate
from instances.model import Instance
from instances.result import Result
from models.params import ExactParams

# K = 3: both exact models prove this instance's optimum in well under a second after the SA
# start, so a test costs about its two SA runs, not the time limit; the limit leaves SA/LNS
# (about 3 s of CPU here: the tiny solve's fixed effort) below the cut, so the equality is checked
LIMIT = 6.0


@pytest.fixture(scope="module")
def inst() -> Instance:
    return generate(config_for("small", agents=3, lines=5, seed=1))


@pytest.fixture(scope="module")
def standalone(inst: Instance) -> Result:
    """The standalone seeded SA/LNS run (one for both methods: it does not depend on them)."""
    return sa_start(inst, LIMIT, seed=0)


@pytest.mark.parametrize("method", ["cpsat", "milp"])
def test_exact_never_worse_than_sa(method: str, inst: Instance, standalone: Result) -> None:
    """Never worse than the SA/LNS plan it started from; and that start is the standalone
    seeded SA run whenever neither SA run was cut by the clock (bench/hybrid.py's guarantee:
    on a loaded machine SA can be cut at (1 - MIN_EXACT_SHARE) T, and the cut run is then the
    start, possibly worse than an uncut one)."""
    res = solve_exact(inst, method, ExactParams(time_limit=LIMIT), seed=0)  # type: ignore[arg-type]
    sa = standalone
    assert sa.makespan is not None and res.makespan is not None
    start = res.stats["sa_makespan"]
    assert res.makespan <= start
    cut = (1 - MIN_EXACT_SHARE) * LIMIT - 0.5  # a run this close to the cap may have been cut
    if sa.runtime_s < cut and res.stats["sa_time_s"] < cut:
        assert start == sa.makespan and res.makespan <= sa.makespan  # the same seeded run
    assert res.bound is not None and res.bound <= res.makespan


def test_explicit_warm_start_skips_sa(inst: Instance, standalone: Result) -> None:
    res = solve_exact(inst, "cpsat", ExactParams(time_limit=2, warm_start=standalone.plan))
    assert "sa_makespan" not in res.stats
    assert np.isfinite(res.runtime_s)
