"""The gap sweep: exact optima on the small set, and each compared method's gap to them.

The compared methods are registry names (built-ins or plugins); each gets the metrics
``<name>_makespan``, ``<name>_gap``, ``<name>_valid`` and ``<name>_time_s``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from bench.experiments.plan import SEEDS, Axis, Block, Sweep
from bench.experiments.runs import ROOT, file_sha256
from instances.build_sets import instance_files

GAP_METHODS = ("greedy", "sa")
# SA/LNS inside the gap sweep's episodes: its own stop ends it (the wall-clock limit never binds)
GAP_MRTA: dict[str, Any] = {"mrta": "sa", "mrta_time_limit": 30.0}


def small_set(quick: bool) -> list[dict[str, Any]]:
    """Instance specs of the shipped ``small`` set (or generated stand-ins if it is absent)."""
    folder = ROOT / "instances" / "sets" / "small"
    files = instance_files(folder) if folder.is_dir() else []
    if files:
        chosen = files[:: max(1, len(files) // 4)][:4] if quick else files
        return [{"file": str(p.relative_to(ROOT)), "sha256": file_sha256(p)} for p in chosen]
    ks, seeds = ((2, 3), (0,)) if quick else ((2, 3, 4), (0, 1, 2))
    return [{"preset": "small", "agents": k, "seed": s, "lines": 3} for k in ks for s in seeds]


def _case_label(spec: dict[str, Any]) -> str:
    if "file" in spec:
        return Path(spec["file"]).stem
    return f"small-k{spec['agents']}-s{spec['seed']}"


def gap(quick: bool, mrta: str = "sa", methods: tuple[str, ...] = GAP_METHODS) -> Sweep:
    """The gap sweep (``mrta`` is unused: its episodes have their own assignment, GAP_MRTA)."""
    cases = small_set(quick)
    case_axis = Axis(
        "instance",
        tuple(_case_label(c) for c in cases),
        variants={_case_label(c): {"instance": c} for c in cases},
    )
    exact = {"threads": 1, "time_limit": 10.0 if quick else 30.0}
    milp = {"threads": 1, "time_limit": 20.0 if quick else 60.0}
    sa = {"time_limit": None, "iterations": 500 if quick else None}  # no wall-clock stop
    heuristic = {
        "stage": "heuristic",
        "cpsat": exact,
        "methods": {m: (sa if m == "sa" else {}) for m in methods},
        "replay_exact": True,
        "schemes": ["uncontrolled", "local", "comm"],
        "sim": dict(GAP_MRTA),
    }
    return Sweep(
        name="gap",
        title="Gap to optimal on the small set",
        figure="gap",
        blocks=(
            Block(
                "gap",
                {"stage": "exact", "cpsat": exact, "milp": milp},
                (case_axis,),
                seeds=(0,),
                point={"stage": "exact"},
            ),
            Block(
                "gap",
                heuristic,
                (case_axis,),
                seeds=(0,) if quick else SEEDS[:3],
                point={"stage": "heuristic"},
            ),
        ),
        metrics=(
            "n_agents",
            "n_tasks",
            "cpsat_makespan",
            "cpsat_bound",
            "cpsat_time_s",
            "milp_makespan",
            "milp_bound",
            "milp_time_s",
            *(f"{m}_{x}" for m in methods for x in ("makespan", "gap", "time_s")),
            "sim_uncontrolled_makespan",
            "sim_local_makespan",
            "sim_comm_makespan",
            "sim_comm_exact_makespan",
            "cpsat_valid",
            "milp_valid",
            *(f"{m}_valid" for m in methods),
        ),
        methods=methods,
    )
