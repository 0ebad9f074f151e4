"""The ``bound_probe`` run kind: where an unproven reference entry loses its gap
(docs/results/bounds.md; ``agvbench table bound-probes`` renders the rows).

``config = {"instance": file spec, "plan": {"file", "sha256"} of its best plan, "relax_s":
work units of the relaxation, "step": grid of the energy windows}``. The stored best plan's
travel against the route LP (:mod:`models.routes`; a travel-bound plan whose makespan is its
travel / K needs less travel to close the gap), and the relaxation of :mod:`models.relax`
solved to its optimum with the largest window-energy excess of that optimal schedule
(:func:`models.energy.window_excess`): no excess means no window cut can raise the
relaxation bound. The windows are checked only where the relaxation, not the route LP, is
the bound (with few AGVs the LP is far above it and decides).
"""

from __future__ import annotations

from typing import Any

from bench.experiments.cases import file_sha256, load_case, resolve_path
from instances.errors import InputError
from instances.evaluate import evaluate
from instances.io import load_plan
from models.common import prepare
from models.energy import window_excess
from models.relax import relaxation_bound
from models.routes import least_visits, route_bound, travel

ROUTE_LP_S = 60.0  # the route LP's wall cap (it takes well under a second on the sets)


def bound_probe_run(config: dict[str, Any], seed: int) -> dict[str, Any]:
    """Metrics: ``instance``, ``n_agents``, ``best`` (the plan's makespan), ``lower_bound``
    (a-priori), ``travel``; ``route_total`` and ``route_bound`` (None: no LP); then, when the
    relaxation solved, ``relax_bound`` and ``relax_status``, and either ``route_binds`` or
    the largest window excess (``excess``, ``window_start``, ``window_end``, ``windows``,
    ``complete``; absent when no window holds a task)."""
    inst = load_case(config["instance"], seed)
    spec = config["plan"]
    path = resolve_path(spec["file"])
    if spec.get("sha256") and file_sha256(path) != spec["sha256"]:
        raise InputError(f"{path} changed since the sweep was planned", field="plan.file")
    plan = load_plan(path, inst)
    sched = evaluate(inst, plan)
    p = prepare(inst, plan)
    rb = route_bound(inst, least_visits(inst), ROUTE_LP_S)
    out: dict[str, Any] = {"instance": inst.name, "n_agents": inst.n_agents}
    out.update(best=int(sched.makespan), lower_bound=int(p.lb))
    out.update(travel=float(travel(inst, sched)))
    out.update(route_total=None if rb is None else float(rb.total))
    out.update(route_bound=None if rb is None else int(rb.bound))
    relax = relaxation_bound(p, float(config["relax_s"]))
    if relax is None or relax.delivered is None:
        return out
    out.update(relax_bound=int(relax.bound), relax_status=str(relax.status))
    # the relaxation's C is bounded below by the a-priori bound, route LP included: where the
    # LP is that bound, the schedule is stretched to it and its windows say nothing
    if rb is not None and rb.bound >= relax.bound:
        return {**out, "route_binds": True}
    found = window_excess(inst, relax.delivered, int(config["step"]))
    if found is not None:
        out.update(excess=float(found.excess), window_start=int(found.start))
        out.update(window_end=int(found.end), windows=int(found.windows))
        out.update(complete=bool(found.complete))
    return out
