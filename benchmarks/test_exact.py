"""Timing of the exact machinery at realistic sizes (issue 10): the preparation at 4000 tasks,
the relaxation bound and relax-and-cover proof at the paper preset, a medium-set proof, the
time-indexed bound on a K = 2 medium instance, and one of its LPs in both link forms.

Run: ``.venv/bin/python -m pytest benchmarks/test_exact.py --benchmark-only -o addopts=''``
Figures: ``docs/results/exact.md``; the frontier table: ``python -m benchmarks.frontier``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import pytest

from benchmarks.timeidx_lp import prepared
from instances.build_sets import SETS_DIR
from instances.generate import config_for, generate
from instances.io import load_instance
from instances.model import Instance
from models.common import Deadline, prepare
from models.cpsat import SECONDS_PER_ARC, solve_cpsat
from models.params import ExactParams
from models.relax import relaxation_bound


@pytest.fixture(scope="module")
def huge() -> Instance:
    inst = generate(config_for("paper", agents=60, lines=1000, seed=0))  # 4000 tasks
    inst.arrays  # noqa: B018  (cached tables outside the timing)
    return inst


def test_prepare_4000_tasks(benchmark: Any, huge: Instance) -> None:
    def run() -> Any:
        return prepare(huge, None, 12_500, Deadline.start(5.0, 10.0), SECONDS_PER_ARC)

    p = benchmark.pedantic(run, rounds=3, iterations=1)
    assert not p.arcs_listed and p.lb > 0  # too large to model in 5 s, bound still there


def test_relaxation_paper_k60(benchmark: Any, paper_instance: Callable[[int], Instance]) -> None:
    p = prepare(paper_instance(60), None)
    rb = benchmark.pedantic(relaxation_bound, args=(p, 30.0), rounds=3, iterations=1)
    assert rb is not None and rb.bound >= p.lb


def test_cpsat_paper_k60_proof(benchmark: Any, paper_instance: Callable[[int], Instance]) -> None:
    inst = paper_instance(60)
    params = ExactParams(time_limit=60.0)
    res = benchmark.pedantic(solve_cpsat, args=(inst, params), rounds=3, iterations=1)
    assert res.status == "optimal"


def test_cpsat_medium_k2_m16(benchmark: Any) -> None:
    # the one K = 2 medium instance proven today (2 threads: the bound-proving portfolio of
    # models.cpsat.PORTFOLIO); no SA start, so the search has to find the plan too
    inst = load_instance(SETS_DIR / "medium" / "medium-s0-k2-m16.json")
    params = ExactParams(time_limit=60.0, threads=2)
    res = benchmark.pedantic(solve_cpsat, args=(inst, params), rounds=3, iterations=1)
    assert res.bound is not None and res.makespan is not None and res.bound <= res.makespan


def test_cpsat_medium_k3_m24(benchmark: Any) -> None:
    inst = generate(config_for("small", agents=3, lines=12, seed=0))
    params = ExactParams(time_limit=60.0, threads=2)
    res = benchmark.pedantic(solve_cpsat, args=(inst, params), rounds=3, iterations=1)
    assert res.makespan is not None


def test_time_indexed_bound_medium_s1_k2_m16(benchmark: Any) -> None:
    # the time-indexed destructive bound (models.timeidx) from the stored best plan (49):
    # LP search over 43..48, then the MILP refutes 48, so the plan is proven optimal
    from models.timeidx import time_indexed_bound

    p = prepared("medium-s1-k2-m16")
    tb = benchmark.pedantic(time_indexed_bound, args=(p, 120.0), rounds=3, iterations=1)
    assert p.incumbent is not None and tb.bound <= p.incumbent.schedule.makespan


@pytest.mark.parametrize("cumulative", [False, True], ids=["per-slot", "running-sums"])
def test_time_indexed_lp_medium_s1_k2_m32(benchmark: Any, cumulative: bool) -> None:
    # one LP step of the time-indexed bound: H = 91 on medium-s1-k2-m32, refuted (bound 92),
    # with the link rows as per-slot sums or through running-sum columns (models.timeidx)
    from models.timeidx import build, refute

    p = prepared("medium-s1-k2-m32")
    md = build(p, 91, cumulative=cumulative)
    assert md is not None
    verdict = benchmark.pedantic(refute, args=(md, 120.0, False), rounds=3, iterations=1)
    assert verdict is True
