"""The gap sweep's parts in code (the sweep is ``named/gap.toml``): exact optima on the small
set and each compared method's gap to them, and each method's gaps to the reference file of
every shipped set.

The compared methods are registry names (built-ins or plugins). On the small set each gets
``<name>_makespan``, ``<name>_gap`` (to the optimum W*), ``<name>_valid`` and
``<name>_time_s``; on each set with a ``references.json`` (stage ``reference``, point label
``set``) ``<name>_gap_best`` and ``<name>_gap_bound``, against the entry's ``best_makespan``
and ``lower_bound`` (docs/benchmarks.md defines both).

W* is never guessed: it is the small set's reference when that is proven (its entry is part
of the run's config), else the sweep's own CP-SAT run when that proves it; an unproven
instance has no W* and its gaps are the interval ``[<name>_gap_best, <name>_gap_bound]``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

GAP_METHODS = ("greedy", "sa")
REFERENCE_SETS = ("small", "medium", "paper")
SIM_METRICS = (
    "sim_uncontrolled_makespan",
    "sim_local_makespan",
    "sim_comm_makespan",
    "sim_comm_exact_makespan",
)
REFERENCE_METRICS = ("best_makespan", "lower_bound", "ref_optimal", "ref_gap")


def excess(value: float | None, ref: float | None) -> float | None:
    """Relative excess over a reference, ``(value - ref) / ref``: the gap tables' "gap to the
    optimum" (W - W*) / W*, "gap to best" and "gap to bound" (docs/benchmarks.md; not
    :attr:`Result.gap`, a solver's (W - LB) / W). None when either is missing or ref is 0."""
    if value is None or ref is None or ref == 0:
        return None
    return (float(value) - float(ref)) / float(ref)


def gap_metrics(methods: tuple[str, ...]) -> tuple[str, ...]:
    """The gap report's metrics for the compared ``methods``."""
    return (
        "n_agents",
        "n_tasks",
        "opt_makespan",
        "ref_best",
        "ref_bound",
        "cpsat_makespan",
        "cpsat_bound",
        "cpsat_time_s",
        "milp_makespan",
        "milp_bound",
        "milp_time_s",
        *(f"{m}_{x}" for m in methods for x in ("makespan", "gap", "time_s")),
        *SIM_METRICS,
        *(x.replace("_makespan", "_gap") for x in SIM_METRICS),
        "cpsat_valid",
        "milp_valid",
        *(f"{m}_valid" for m in methods),
        *REFERENCE_METRICS,
        *(f"{m}_{x}" for m in methods for x in ("gap_best", "gap_bound")),
    )


def compared_methods(methods: Sequence[str], quick: bool) -> dict[str, dict[str, Any]]:
    """Each compared method's parameters: SA/LNS without a wall-clock stop (its own stop ends
    it, so a run does not depend on the machine's load), 500 iterations in a quick sweep."""
    sa = {"time_limit": None, "iterations": 500 if quick else None}
    return {m: (sa if m == "sa" else {}) for m in methods}
