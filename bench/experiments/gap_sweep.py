"""The gap sweep: exact optima on the small set and each compared method's gap to them, and
each method's gaps to the reference file of every shipped set.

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
from pathlib import Path
from typing import Any

from bench.experiments.cases import ROOT, file_sha256
from bench.experiments.plan import SEEDS, Axis, Block, Sweep
from bench.references import load_references
from instances.build_sets import instance_files

GAP_METHODS = ("greedy", "sa")
# SA/LNS inside the gap sweep's episodes: its own stop ends it (the wall-clock limit never binds)
GAP_MRTA: dict[str, Any] = {"mrta": "sa", "mrta_time_limit": 30.0}
REFERENCE_SETS = ("small", "medium", "paper")
SIM_METRICS = (
    "sim_uncontrolled_makespan",
    "sim_local_makespan",
    "sim_comm_makespan",
    "sim_comm_exact_makespan",
)
REFERENCE_METRICS = ("best_makespan", "lower_bound", "ref_optimal", "ref_gap")


def _spec(path: Path) -> dict[str, Any]:
    return {"file": str(path.relative_to(ROOT)), "sha256": file_sha256(path)}


def _quick_pick(files: list[Path], quick: bool) -> list[Path]:
    """Four files spread over the set in a quick sweep, else all of them."""
    return files[:: max(1, len(files) // 4)][:4] if quick else files


def small_set(quick: bool) -> list[dict[str, Any]]:
    """Instance specs of the shipped ``small`` set (or generated stand-ins if it is absent)."""
    folder = ROOT / "instances" / "sets" / "small"
    files = instance_files(folder) if folder.is_dir() else []
    if files:
        return [_spec(p) for p in _quick_pick(files, quick)]
    ks, seeds = ((2, 3), (0,)) if quick else ((2, 3, 4), (0, 1, 2))
    return [{"preset": "small", "agents": k, "seed": s, "lines": 3} for k in ks for s in seeds]


def small_references() -> dict[str, dict[str, Any]]:
    """The small set's reference entries by instance (best, bound, status), {} without."""
    folder = ROOT / "instances" / "sets" / "small"
    refs = load_references(folder) if folder.is_dir() else {}
    keep = ("best_makespan", "lower_bound", "status")
    return {name: {k: e[k] for k in keep} for name, e in refs.items()}


def _case_variant(spec: dict[str, Any], refs: dict[str, dict[str, Any]]) -> dict[str, Any]:
    """A small-set case's config: its instance and, when the set has one, its reference."""
    ref = refs.get(_case_label(spec))
    return {"instance": spec} if ref is None else {"instance": spec, "reference": ref}


def _case_label(spec: dict[str, Any]) -> str:
    if "file" in spec:
        return Path(spec["file"]).stem
    return f"small-k{spec['agents']}-s{spec['seed']}"


def reference_cases(set_name: str, quick: bool) -> dict[str, dict[str, Any]]:
    """``{instance: {"instance": spec, "reference": entry}}`` for the referenced instances of a
    shipped set ({} when it has no reference file). The entry's best makespan, bound and status
    are part of the run's config: an improved reference file makes new runs."""
    folder = ROOT / "instances" / "sets" / set_name
    refs = load_references(folder) if folder.is_dir() else {}
    files = [p for p in instance_files(folder) if p.stem in refs] if refs else []
    keep = ("best_makespan", "lower_bound", "status")
    return {
        p.stem: {"instance": _spec(p), "reference": {k: refs[p.stem][k] for k in keep}}
        for p in _quick_pick(files, quick)
    }


def _reference_blocks(quick: bool, methods: dict[str, dict[str, Any]]) -> list[Block]:
    blocks = []
    for name in REFERENCE_SETS:
        cases = reference_cases(name, quick)
        if cases:
            blocks.append(
                Block(
                    "gap",
                    {"stage": "reference", "methods": methods},
                    (Axis("instance", tuple(cases), variants=cases),),
                    seeds=(0,) if quick else SEEDS[:3],
                    point={"stage": "reference", "set": name},
                )
            )
    return blocks


def _metrics(methods: tuple[str, ...]) -> tuple[str, ...]:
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


def gap(quick: bool, mrta: str = "sa", methods: tuple[str, ...] = GAP_METHODS) -> Sweep:
    """The gap sweep (``mrta`` is unused: its episodes have their own assignment, GAP_MRTA)."""
    cases = small_set(quick)
    refs = small_references()
    case_axis = Axis(
        "instance",
        tuple(_case_label(c) for c in cases),
        variants={_case_label(c): _case_variant(c, refs) for c in cases},
    )
    # deterministic budgets decide (docs/model.md, "Budgets"); the wall caps never bind
    exact = {"threads": 1, "work": 10.0 if quick else 30.0, "time_limit": 600.0}
    milp = {"threads": 1, "work": 20.0 if quick else 60.0, "time_limit": 1200.0}
    compared = compared_methods(methods, quick)
    heuristic = {
        "stage": "heuristic",
        "cpsat": exact,
        "methods": compared,
        "replay_exact": True,
        "schemes": ["uncontrolled", "local", "comm"],
        "sim": dict(GAP_MRTA),
    }
    exact_stage = {"stage": "exact", "cpsat": exact, "milp": milp}
    return Sweep(
        name="gap",
        title="Gap to optimal on the small set, and to the references of every set",
        figure="gap",
        blocks=(
            Block("gap", exact_stage, (case_axis,), seeds=(0,), point={"stage": "exact"}),
            Block(
                "gap",
                heuristic,
                (case_axis,),
                seeds=(0,) if quick else SEEDS[:3],
                point={"stage": "heuristic"},
            ),
            *_reference_blocks(quick, compared),
        ),
        metrics=_metrics(methods),
        methods=methods,
    )
