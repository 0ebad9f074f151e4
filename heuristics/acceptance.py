"""Pluggable acceptance criteria and stopping rules for the annealing loop."""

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


@dataclass(frozen=True)
class Progress:
    """Where the search is: iterations done, current temperature, seconds elapsed."""

    iteration: int
    temperature: float
    elapsed: float


class StopRule(Protocol):
    def should_stop(self, progress: Progress) -> bool: ...


@dataclass(frozen=True)
class TemperatureStop:
    """Stop once ``T <= t_end`` (the paper's ``while T > T*``)."""

    t_end: float

    def should_stop(self, progress: Progress) -> bool:
        return progress.temperature <= self.t_end


@dataclass(frozen=True)
class IterationStop:
    iterations: int

    def should_stop(self, progress: Progress) -> bool:
        return progress.iteration >= self.iterations


@dataclass(frozen=True)
class TimeStop:
    seconds: float

    def should_stop(self, progress: Progress) -> bool:
        return progress.elapsed >= self.seconds


@dataclass(frozen=True)
class AnyStop:
    """Stop as soon as any of ``rules`` says so."""

    rules: tuple[StopRule, ...]

    def should_stop(self, progress: Progress) -> bool:
        return any(r.should_stop(progress) for r in self.rules)
