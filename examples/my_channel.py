"""A user's channel model for agvbench: copy this file anywhere, then run

    agvbench simulate gen:paper,agents=10,seed=1 --mrta greedy \\
        --channel model=my_channel:GilbertElliott,p_bad=0.05,p_good=0.2
    agvbench sweep channel --quick --mrta greedy --channel model=my_channel:GilbertElliott

from the directory that holds it (or with it on PYTHONPATH). A channel model is any object
with ``trace(n_agents, n_slots, rng) -> reception trace`` (:class:`sim.channel_models.
ChannelModel`); a class is constructed with the ``--channel`` keys that are not agvbench's
own (``downlink=`` and ``senders=`` still apply), so a pydantic model validates them and a bad
value is one line naming the key. Installed as an entry point, e.g. in pyproject.toml::

    [project.entry-points."agvbench.channels"]
    gilbert = "my_channel:GilbertElliott"

it is listed by ``agvbench methods`` and can be named ``--channel model=gilbert``.
"""

from __future__ import annotations

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from sim.trace import ArrayTrace


class GilbertElliott(BaseModel):
    """Bursty loss: a two-state (good/bad) Markov chain per AGV, Gilbert-Elliott."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    p_bad: float = Field(default=0.05, ge=0.0, le=1.0, description="P(good -> bad) per slot.")
    p_good: float = Field(default=0.25, ge=0.0, le=1.0, description="P(bad -> good) per slot.")
    loss_good: float = Field(default=0.0, ge=0.0, le=1.0, description="Loss in the good state.")
    loss_bad: float = Field(default=0.9, ge=0.0, le=1.0, description="Loss in the bad state.")

    @property
    def bad_share(self) -> float:
        """Long-run fraction of slots in the bad state, p_bad / (p_bad + p_good)."""
        total = self.p_bad + self.p_good
        return self.p_bad / total if total > 0 else 0.0

    def trace(self, n_agents: int, n_slots: int, rng: np.random.Generator) -> ArrayTrace:
        """Each AGV starts in the chain's stationary state; in each slot its uplink is lost
        with the loss probability of its current state."""
        bad = np.empty((n_slots, n_agents), dtype=bool)
        state = rng.random(n_agents) < self.bad_share
        flips = rng.random((n_slots, n_agents))
        for t in range(n_slots):  # the chain is sequential; vectorised over the AGVs
            bad[t] = state
            state = np.where(state, flips[t] >= self.p_good, flips[t] < self.p_bad)
        loss = np.where(bad, self.loss_bad, self.loss_good)
        return ArrayTrace(rng.random((n_slots, n_agents)) >= loss)
