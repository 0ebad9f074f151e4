"""Pluggable acceptance criteria for the annealing loop. Its stopping rules are not
pluggable: they are :class:`heuristics.sa.SAParams` (``t_end`` and ``restarts`` end the
cooling, ``iterations`` caps it, ``time_limit`` is the wall-clock safety cap), one system
for the compiled and the Python loop."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np


class Acceptance(Protocol):
    """Decides whether the search moves to a candidate ``delta = W_new - W`` worse."""

    def accept(self, delta: float, temperature: float, rng: np.random.Generator) -> bool: ...


@dataclass(frozen=True)
class Metropolis:
    """The paper's rule: accept if ``delta < 0``, else with probability ``exp(-delta / T)``.

    A random number is drawn only when ``delta >= 0`` (so equal moves are always accepted).
    """

    def accept(self, delta: float, temperature: float, rng: np.random.Generator) -> bool:
        if delta < 0:
            return True
        if math.isinf(delta) or temperature <= 0:
            return False
        return bool(rng.random() < math.exp(-delta / temperature))
