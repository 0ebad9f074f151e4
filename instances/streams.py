"""Named random streams: every consumer of randomness draws from its own domain of a seed.

``stream(seed, Domain.X)`` is ``default_rng(SeedSequence(seed, spawn_key=(X,)))``. Two
domains never share a stream, so the same integer can be an instance seed and an episode
seed without the layout repeating the assigner's draws, or the tasks repeating the channel
trace's (the sweeps use one integer for both). The instance domains are 0, 1, 2, which are
exactly the children ``SeedSequence(seed).spawn(3)`` gave before, so generated instances
(and the shipped sets) are unchanged; the episode domains are new.
"""

from __future__ import annotations

from enum import IntEnum

import numpy as np

from instances.errors import InputError


class Domain(IntEnum):
    """One value per consumer; never reuse or renumber one (it would change results)."""

    LAYOUT = 0  # instances.generate: stations, resupply points, blocked cells
    TASKS = 1  # instances.generate: batches, lines, task parameters
    FLEET = 2  # instances.generate: AGV starts and stocks
    ASSIGNER = 3  # the episode's task assigner (SA/LNS)
    CHANNEL = 4  # the episode's reception trace (contention draws, per-copy errors)
    JITTER = 5  # the floor's collision-recovery jitter
    MAPD_TASKS = 6  # sim.mapd: the pickup-and-delivery task stream
    MAPD_STARTS = 7  # sim.mapd: the agents' start endpoints
    MAPD_PEER = 8  # a MAPD peer's own tie-breaking (heuristics.mapd_pibt)


def stream(seed: int, domain: Domain) -> np.random.Generator:
    """The generator of ``domain`` for ``seed`` (independent of every other domain); the one
    check of a seed that a library caller passes (the CLI's flags check their range first)."""
    if seed < 0:
        raise InputError(f"must be >= 0, got {seed}", field="seed")
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(int(domain),)))
