"""The deciding parts the simulator is given. ``sim`` never imports ``heuristics``."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from instances.evaluate import EvalState
from instances.model import Instance
from instances.plan import Plan


@dataclass(frozen=True)
class AssignmentRequest:
    """What a task assigner sees at a batch release (online MRTA).

    ``tasks`` are released and not yet picked up: the returned plan must cover exactly them.
    ``state`` says when/where/with what stock each AGV becomes free (after delivering what it
    carries), the known input times and when each station is free. ``locked`` maps tasks
    already picked up to their AGV; they stay there and are not part of the plan.
    """

    time: int
    state: EvalState
    tasks: frozenset[int]
    locked: dict[int, int]


class TaskAssigner(Protocol):
    """Multi-robot task allocation, called at every batch release."""

    def assign(self, inst: Instance, request: AssignmentRequest,
               rng: np.random.Generator) -> Plan: ...
