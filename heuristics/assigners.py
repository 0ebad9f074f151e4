"""Task assigners for the simulator (:class:`sim.protocols.TaskAssigner`).

Both plan exactly ``request.tasks`` (released, not yet picked up) from ``request.state``;
tasks already picked up (``request.locked``) stay with their AGV and are accounted for by
the state (their AGV becomes free after delivering them), so they are not in the plan.
"""

from __future__ import annotations

import numpy as np

from instances.greedy import greedy_plan
from instances.model import Instance
from instances.plan import Plan
from sim.protocols import AssignmentRequest


class GreedyAssigner:
    """Earliest-completion append (:func:`instances.greedy.greedy_plan`); ignores ``rng``."""

    def assign(self, inst: Instance, request: AssignmentRequest, rng: np.random.Generator) -> Plan:
        return greedy_plan(inst, tasks=sorted(request.tasks), state=request.state)
