"""Exact models started from an SA/LNS plan (docs/model.md, section 10, "Hybrid start").

``models`` and ``heuristics`` do not import each other, so the composition lives here: SA/LNS
runs first with its own defaults (seeded): its deterministic budget (iterations) decides, and
the call's wall-clock cap ``T`` only caps it at ``(1 - MIN_EXACT_SHARE) T``. Its plan is the
exact model's warm start (CP-SAT hints, HiGHS MIP start, and the horizon). The exact model
gets the call's whole deterministic ``work`` and what is left of ``T``, at least
:data:`MIN_EXACT_SHARE` of it (for its preparation and bound). Because the exact model never
returns a plan worse than its warm start, the result is never worse than SA's plan. If the
cap cuts SA, the result says ``stopped_by: "wall_clock"`` (it may then differ run to run).
"""

from __future__ import annotations

import time
from dataclasses import replace
from typing import Literal

import numpy as np

from heuristics.sa import SAParams, solve_sa, warm_kernels
from instances.model import Instance
from instances.result import Result
from models.cpsat import solve_cpsat
from models.params import ExactParams

MIN_EXACT_SHARE = 0.1
MIN_CAP_S = 1e-3  # SA's cap when the call's cap is spent already: its start plan, cut at once


def sa_start(
    inst: Instance, time_limit: float, seed: int = 0, rng: np.random.Generator | None = None
) -> Result:
    """SA/LNS with its default (deterministic) budget, capped at ``(1 - MIN_EXACT_SHARE) *
    time_limit`` wall-clock seconds; its stream is ``rng``, else the generator of ``seed``."""
    cap = max(MIN_CAP_S, (1 - MIN_EXACT_SHARE) * time_limit)
    return solve_sa(inst, SAParams(time_limit=cap), rng or np.random.default_rng(seed))


def solve_exact(
    inst: Instance,
    method: Literal["cpsat", "milp"],
    params: ExactParams,
    start_with_sa: bool = True,
    seed: int = 0,
    rng: np.random.Generator | None = None,
) -> Result:
    """``method`` within ``params.work`` (capped at ``params.time_limit`` wall-clock seconds
    for the whole call), warm-started from SA/LNS unless ``params.warm_start`` is given or
    ``start_with_sa`` is false."""
    if method == "cpsat":
        solve = solve_cpsat
    else:
        from models.milp import solve_milp  # Pyomo, scipy.stats: ~1.3 s CPU cpsat need not pay

        solve = solve_milp
    # final operations: SA/LNS runs on its (slow) reference path, which found worse plans in
    # its 10 s than CP-SAT's own search from greedy (EX31: 132 against the optimum 99)
    if params.warm_start is not None or not start_with_sa or inst.n_tasks == 0 or inst.has_final:
        return solve(inst, params)
    t0 = time.perf_counter()
    warm_kernels()  # the kernels' compile (or cache load) counts against the call's cap
    sa = sa_start(inst, params.time_limit - (time.perf_counter() - t0), seed, rng)
    left = max(MIN_EXACT_SHARE * params.time_limit, params.time_limit - (time.perf_counter() - t0))
    warm = sa.plan if sa.is_feasible() else None
    res = solve(inst, params.model_copy(update={"time_limit": left, "warm_start": warm}))
    stats = res.stats.with_extra(sa_makespan=sa.makespan, sa_time_s=round(sa.runtime_s, 3))
    if sa.stats.stopped_by == "wall_clock":
        stats = replace(stats, stopped_by="wall_clock", wall_cuts=("sa", *stats.wall_cuts))
    src = (res.stats.incumbent_source or "").replace("warm_start", "sa")
    stats = replace(stats, incumbent_source=src)
    return replace(res, runtime_s=time.perf_counter() - t0, stats=stats)
