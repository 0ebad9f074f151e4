"""Reception traces: per slot and AGV, whether the uplink got through.

The channel does not depend on where the AGVs are, so one seeded run of it is a boolean
``(slots, agents)`` array, replayable under every scheduler (common random numbers).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal, Protocol

import numpy as np

PastEnd = Literal["wrap", "lost", "error"]


class ReceptionTrace(Protocol):
    """Uplink outcomes: ``uplink(slot)`` is a bool array of length ``n_agents``."""

    @property
    def n_agents(self) -> int: ...

    def uplink(self, slot: int) -> np.ndarray: ...


@dataclass(frozen=True)
class IdealTrace:
    """Every uplink in every slot gets through."""

    n_agents: int

    def uplink(self, slot: int) -> np.ndarray:
        return np.ones(self.n_agents, dtype=bool)


@dataclass(frozen=True, eq=False)
class ArrayTrace:
    """A recorded trace. Past its last slot: ``wrap`` replays from slot 0, ``lost`` reports
    every uplink lost, ``error`` raises (so a too-short trace cannot pass silently)."""

    ok: np.ndarray
    past_end: PastEnd = "wrap"

    def __post_init__(self) -> None:
        if self.ok.ndim != 2 or self.ok.dtype != np.bool_:
            raise ValueError("trace must be a 2-D bool array (slots, agents)")
        if self.ok.shape[0] == 0:
            raise ValueError("trace has no slots")
        self.ok.setflags(write=False)

    @property
    def n_agents(self) -> int:
        return int(self.ok.shape[1])

    @property
    def n_slots(self) -> int:
        return int(self.ok.shape[0])

    def uplink(self, slot: int) -> np.ndarray:
        if slot < self.n_slots:
            return self.ok[slot]
        if self.past_end == "wrap":
            return self.ok[slot % self.n_slots]
        if self.past_end == "lost":
            return np.zeros(self.n_agents, dtype=bool)
        raise IndexError(f"trace has {self.n_slots} slots; slot {slot} requested")


def independent_error_trace(
    n_agents: int, n_slots: int, sigma: float, select: int, rng: np.random.Generator
) -> ArrayTrace:
    """No contention, per-copy loss ``sigma`` on ``select`` copies: P(ok) = 1 - sigma**select."""
    if not 0.0 <= sigma <= 1.0:
        raise ValueError(f"sigma must be in [0, 1], got {sigma}")
    if select < 1:
        raise ValueError(f"select must be >= 1, got {select}")
    lost = rng.random((n_slots, n_agents, select)) < sigma
    return ArrayTrace(np.asarray(~lost.all(axis=2), dtype=bool))
