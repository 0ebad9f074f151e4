"""Where the unproven reference entries of a set lose their gap (docs/results/bounds.md).

    agvbench table bound-probes --sets paper

For every entry of ``instances/sets/<set>/references.json`` that is not optimal: the stored
best plan's travel against the route LP (:mod:`models.routes`; a travel-bound plan whose
makespan is its travel / K needs less travel to close the gap), and the relaxation of
:mod:`models.relax` solved to its optimum with the largest window-energy excess of that
optimal schedule (:func:`models.energy.window_excess`): no excess means no window cut can
raise the relaxation bound. The windows are checked only where the relaxation, not the route
LP, is the bound (with few AGVs the LP is far above it and decides).
"""

from __future__ import annotations

from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

from bench.references import load_references, plan_path, set_files
from bench.report.tables import md_table
from instances.build_sets import SETS_DIR
from instances.errors import InputError
from instances.evaluate import evaluate
from instances.io import load_instance, load_plan
from models.common import prepare
from models.energy import window_excess
from models.relax import relaxation_bound
from models.routes import least_visits, route_bound, travel

HEAD = (
    "instance",
    "K",
    "best",
    "a-priori bound",
    "plan travel / K",
    "route LP / K",
    "travel over LP",
    "relaxation",
    "largest window excess [a, b]",
    "windows",
)


def probe(path: str, relax_s: float, step: int) -> list[Any]:
    """One row of the table for the instance file ``path``."""
    inst = load_instance(path)
    plan = load_plan(plan_path(Path(path).parent, inst.name), inst)
    sched = evaluate(inst, plan)
    p = prepare(inst, plan)
    k = inst.n_agents
    rb = route_bound(inst, least_visits(inst), 60.0)
    trav = travel(inst, sched)
    row: list[Any] = [inst.name, k, sched.makespan, p.lb, f"{trav / k:.1f}"]
    row += ["-", "-"] if rb is None else [f"{rb.total / k:.1f}", f"{trav / rb.total - 1:.1%}"]
    relax = relaxation_bound(p, relax_s)
    if relax is None or relax.delivered is None:
        return [*row, "-", "-", "-"]
    name = f"{relax.bound} ({relax.status.lower()})"
    # the relaxation's C is bounded below by the a-priori bound, route LP included: where the
    # LP is that bound, the schedule is stretched to it and its windows say nothing
    if rb is not None and rb.bound >= relax.bound:
        return [*row, name, "route LP binds", "-"]
    found = window_excess(inst, relax.delivered, step)
    if found is None:
        return [*row, name, "-", "-"]
    cut = f"{found.excess:+.1f} [{found.start}, {found.end}]"
    return [*row, name, cut, f"{found.windows}{'' if found.complete else ' (cut short)'}"]


def bound_probe_table(
    sets: Sequence[str], min_agents: int, relax_s: float, step: int, workers: int
) -> str:
    """The markdown table of every non-optimal entry with at least ``min_agents`` AGVs."""
    jobs = []
    for name in sets:
        set_dir = SETS_DIR / name
        refs = load_references(set_dir)
        if not refs:
            raise InputError(f"no references.json for set {name!r} ({set_dir})", field="--sets")
        for f in set_files(set_dir):
            entry = refs.get(f.stem)
            if entry is None or entry["status"] == "optimal":
                continue
            if load_instance(f).n_agents >= min_agents:
                jobs.append(str(f))
    with ProcessPoolExecutor(max_workers=workers) as pool:
        rows = list(pool.map(probe, jobs, [relax_s] * len(jobs), [step] * len(jobs)))
    return md_table(HEAD, rows)
