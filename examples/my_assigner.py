"""A user's task-assignment method for agvbench: copy this file anywhere, then run

    agvbench methods                                                  # (built-ins listed)
    agvbench solve INSTANCE.json --method my_assigner:NearestFirst
    agvbench simulate INSTANCE.json --mrta my_assigner:NearestFirst --scheme local
    agvbench sweep gap --quick --methods greedy,sa,my_assigner:NearestFirst

from the directory that holds it (or with it on PYTHONPATH). ``NearestFirst`` implements
the simulator's online protocol, :class:`sim.protocols.TaskAssigner`; agvbench solves the
whole instance offline by asking it once at time 0, so the same class serves ``solve``,
``simulate`` and the gap sweep (its column there is headed ``NearestFirst gap``).
"""

from __future__ import annotations

import numpy as np

from instances.model import Instance
from instances.plan import Plan
from sim.protocols import AssignmentRequest


class NearestFirst:
    """Round-robin by release: each task to the AGV with the fewest tasks, ties to the
    nearest one (Manhattan distance from where it becomes free to the pickup)."""

    def assign(self, inst: Instance, request: AssignmentRequest, rng: np.random.Generator) -> Plan:
        a = inst.arrays
        cells = list(request.state.agent_cell)
        seqs: list[list[int]] = [[] for _ in range(inst.n_agents)]
        for m in sorted(request.tasks, key=lambda m: (a.release[m], a.mu[m], m)):
            px, py = inst.stations[inst.tasks[m].pickup].cell
            k = min(
                range(inst.n_agents),
                key=lambda k: (len(seqs[k]), abs(cells[k][0] - px) + abs(cells[k][1] - py), k),
            )
            seqs[k].append(m)
            cells[k] = inst.stations[inst.tasks[m].delivery].cell
        return Plan.of(seqs)
