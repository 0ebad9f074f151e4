"""Before the search: the relaxation bound and its cover plan (docs/model.md, section 10).

``strengthen`` spends ``relax_share`` of the work left (deterministic units) on
:func:`models.relax.relaxation_bound`
(a higher ``LB``) and turns the relaxation's schedule into a plan (:func:`models.cover.cover_plan`).
A better plan becomes the incumbent and the preparation is redone around it (smaller horizon,
tighter windows, fewer arcs). When the incumbent meets the bound the search is not needed.
"""

from __future__ import annotations

from dataclasses import replace

from instances.statistics import Scalar
from models.common import Deadline, Prep, prepare
from models.cover import cover_plan
from models.params import ExactParams
from models.relax import relaxation_bound


def strengthen(
    p: Prep, params: ExactParams, dl: Deadline, seconds_per_arc: float
) -> tuple[Prep, dict[str, Scalar]]:
    """``p`` with the relaxation bound folded into ``lb`` and the cover plan as incumbent if it
    is better; the statistics say what happened."""
    stats: dict[str, Scalar] = {}
    if params.relax_share <= 0 or p.infeasible is not None:
        return p, stats
    rb = relaxation_bound(p, params.relax_share * dl.work_left(), params.threads, dl)
    if rb is None:
        return p, stats
    stats.update(
        lb_relax=rb.bound,
        relax_status=rb.status,
        relax_work=round(rb.work, 3),
        relax_wall_s=round(rb.wall_s, 3),
    )
    inc = p.incumbent
    if rb.start is not None and rb.delivered is not None:
        sched = cover_plan(p.inst, rb.start, rb.delivered, dl.t0 + dl.limit, dl.cut)
        stats["cover_makespan"] = sched.makespan if sched is not None else -1
        if sched is not None and (inc is None or sched.makespan < inc.schedule.makespan):
            route = p.lb_parts.get("route")  # instance-only: not solved again
            p = prepare(p.inst, sched.plan, 0, dl, seconds_per_arc, route=route)
            if p.incumbent is not None and p.incumbent.source == "warm_start":
                p = replace(p, incumbent=replace(p.incumbent, source="cover"))
    if rb.bound > p.lb:
        parts = {**p.lb_parts, "relax": rb.bound}
        p = replace(p, lb=min(rb.bound, p.horizon), lb_parts=parts)
    return p, stats


def solved(p: Prep) -> bool:
    """The incumbent meets the bound: optimal without a search."""
    return p.incumbent is not None and p.incumbent.schedule.makespan <= p.lb
