"""Task assigners for the simulator (:class:`sim.protocols.TaskAssigner`).

Both plan exactly ``request.tasks`` (released, not yet picked up) from ``request.state``;
tasks already picked up (``request.locked``) stay with their AGV and are accounted for by
the state (their AGV becomes free after delivering them), so they are not in the plan.
"""

from __future__ import annotations

import numpy as np

from heuristics.sa import SAParams, solve_sa
from instances.greedy import greedy_plan
from instances.model import Instance
from instances.plan import Plan
from sim.protocols import AssignmentRequest


class GreedyAssigner:
    """Earliest-completion append (:func:`instances.greedy.greedy_plan`); ignores ``rng``."""

    def assign(self, inst: Instance, request: AssignmentRequest, rng: np.random.Generator) -> Plan:
        return greedy_plan(inst, tasks=sorted(request.tasks), state=request.state)


class SAAssigner:
    """Simulated annealing with LNS (:func:`heuristics.sa.solve_sa`) from the request's state.

    Starts from the same greedy plan as :class:`GreedyAssigner`, so it is never worse by the
    estimated objective; ``rng`` drives the search (deterministic for a given generator).
    Re-plans keep the paper's single cooling schedule of one move per temperature in the FCFS
    plan space (what the simulator executes) whatever the number of open tasks: settings
    left ``None`` in ``params`` (the small-instance defaults of :func:`solve_sa`) are pinned
    to ``steps=1, restarts=1, station_orders=False, early_resupply=False``.
    """

    def __init__(self, params: SAParams) -> None:
        self.params = params.with_(
            steps=1 if params.steps is None else params.steps,
            restarts=1 if params.restarts is None else params.restarts,
            station_orders=bool(params.station_orders),
            early_resupply=bool(params.early_resupply),
        )

    def assign(self, inst: Instance, request: AssignmentRequest, rng: np.random.Generator) -> Plan:
        if not request.tasks:
            return Plan(tuple(() for _ in range(inst.n_agents)))
        result = solve_sa(inst, self.params, rng, state=request.state, tasks=set(request.tasks))
        assert result.plan is not None
        return result.plan
