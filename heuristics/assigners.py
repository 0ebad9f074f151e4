"""Task assigners for the simulator (:class:`sim.protocols.TaskAssigner`).

Both plan exactly ``request.tasks`` (released, not yet picked up) from ``request.state``;
tasks already picked up (``request.locked``) stay with their AGV and are accounted for by
the state (their AGV becomes free after delivering them), so they are not in the plan.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from heuristics.sa import solve_sa
from instances.model import Instance
from instances.plan import Plan
from sim.production import GreedyAssigner
from sim.protocols import AssignmentRequest

if TYPE_CHECKING:  # heuristics.sa loads numba (0.1 GB, seconds): only an SA episode needs it
    from heuristics.sa import SAParams

__all__ = ["GreedyAssigner", "SAAssigner"]  # GreedyAssigner lives in sim (sim.marl's default)


#: a re-plan's cooling schedule is at least this share of a full one
MIN_EFFORT = 0.25


class SAAssigner:
    """Simulated annealing with LNS (:func:`heuristics.sa.solve_sa`) from the request's state.

    Re-plans keep the paper's single schedule of one move per temperature in the FCFS plan
    space (what the simulator executes) whatever the number of open tasks: settings left
    ``None`` in ``params`` are pinned to ``steps=1, restarts=1, station_orders=False,
    early_resupply=False``.

    **Per-release effort rule** (a release re-plans only what changed): the search starts
    from the previous release's plan restricted to the open tasks, with the newly released
    tasks inserted by the repair (or from the greedy plan, if that is better by W, so it is
    never worse than greedy by the estimated objective), and its cooling schedule covers the
    same temperatures T0 -> T_end in ``max(MIN_EFFORT, new / open)`` of the levels
    (``alpha ** (1 / share)``): the first release, where every task is new, gets a full
    schedule; a release that adds 60 tasks to 40 still open ones gets 60%.
    """

    def __init__(self, params: SAParams) -> None:
        self.params = params.with_(
            steps=1 if params.steps is None else params.steps,
            restarts=1 if params.restarts is None else params.restarts,
            station_orders=bool(params.station_orders),
            early_resupply=bool(params.early_resupply),
        )
        self.last: Plan | None = None

    def effort(self, tasks: frozenset[int]) -> float:
        """Share of a full cooling schedule for this release (see the class docstring)."""
        if self.last is None:
            return 1.0
        old = {m for seq in self.last.sequences for m in seq} & tasks
        return max(MIN_EFFORT, (len(tasks) - len(old)) / len(tasks))

    def assign(self, inst: Instance, request: AssignmentRequest, rng: np.random.Generator) -> Plan:
        if not request.tasks:
            return Plan(tuple(() for _ in range(inst.n_agents)))
        share = self.effort(request.tasks)
        params = (
            self.params
            if share >= 1.0
            else self.params.with_(alpha=self.params.alpha ** (1 / share))
        )

        keep = None if self.last is None else self.last.sequences
        result = solve_sa(
            inst, params, rng, state=request.state, tasks=set(request.tasks), keep=keep
        )
        assert result.plan is not None
        self.last = result.plan
        return result.plan
