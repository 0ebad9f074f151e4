"""Channel models: what makes an episode's reception trace (DESIGN section 8).

A channel model is any object with ``trace(n_agents, n_slots, rng) -> ReceptionTrace``
(:class:`ChannelModel`); the episode draws it once, from the seed's channel stream, before
slot 0, and its ``uplink(t)`` says whose uplink got through in slot t. The downlink rule and
the ``senders=busy`` reading are the :class:`~sim.channel_config.ChannelConfig`'s, applied
to any model's trace by :class:`sim.trace.UplinkGate` (a trace that can re-resolve a slot
among the busy AGVs, :class:`sim.trace.DrawnTrace`, does; any other loses a silent AGV's
uplink).

The built-ins below are factories ``make(config) -> ChannelModel``, one per built-in name
of ``ChannelConfig.model``, registered in ``bench.registry.CHANNELS`` (which also loads the
plugins); :func:`builtin_model` resolves them where the registry is not at hand (``sim``
code never imports ``bench``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol, runtime_checkable

import numpy as np

from instances.errors import InputError
from sim.channel_config import BUILTIN_MODELS, ChannelConfig
from sim.trace import (
    IdealTrace,
    PastEnd,
    ReceptionTrace,
    generate_trace,
    independent_error_trace,
)

if TYPE_CHECKING:
    from sim.config import SimConfig


@runtime_checkable
class ChannelModel(Protocol):
    """Makes a reception trace: ``trace(n_agents, n_slots, rng)`` with ``uplink(t)`` defined
    for every slot t < n_slots (a bool array of length n_agents)."""

    def trace(self, n_agents: int, n_slots: int, rng: np.random.Generator) -> ReceptionTrace: ...


ModelFactory = Callable[[ChannelConfig], ChannelModel]


@dataclass(frozen=True)
class Ideal:
    """Every uplink in every slot gets through."""

    def trace(self, n_agents: int, n_slots: int, rng: np.random.Generator) -> IdealTrace:
        return IdealTrace(n_agents)


@dataclass(frozen=True)
class Independent:
    """No contention; each of ``select`` copies is lost independently w.p. ``sigma``."""

    sigma: float
    select: int

    def trace(self, n_agents: int, n_slots: int, rng: np.random.Generator) -> ReceptionTrace:
        return independent_error_trace(n_agents, n_slots, self.sigma, self.select, rng)


@dataclass(frozen=True)
class Aloha:
    """Multi-link ALOHA over C channels, S copies, every D slots (``config.model``:
    contention; tdma, its contention-free band; silent, no uplink)."""

    config: ChannelConfig

    def trace(self, n_agents: int, n_slots: int, rng: np.random.Generator) -> ReceptionTrace:
        return generate_trace(self.config, n_agents, n_slots, rng)


@dataclass(frozen=True)
class TraceFile:
    """A recorded trace (``.npz`` or ``.csv``, :mod:`sim.trace_io`), the same every seed."""

    path: str
    past_end: PastEnd = "wrap"

    def trace(self, n_agents: int, n_slots: int, rng: np.random.Generator) -> ReceptionTrace:
        from sim.trace_io import load_trace  # pandas (0.3-0.5 s): only a recorded trace needs it

        return load_trace(self.path, n_agents, self.past_end, min_slots=n_slots)


def ideal(config: ChannelConfig) -> ChannelModel:
    return Ideal()


def independent(config: ChannelConfig) -> ChannelModel:
    return Independent(config.sigma, config.select)


def contention(config: ChannelConfig) -> ChannelModel:
    return Aloha(config)


tdma = silent = contention  # one generator; the config's model picks the mode


def file(config: ChannelConfig) -> ChannelModel:
    past_end = str(config.params.get("past_end", "wrap"))
    return TraceFile(str(config.params["path"]), past_end)  # type: ignore[arg-type]


def episode_channel(cfg: SimConfig) -> ChannelConfig:
    """The channel of an episode: ``cfg.channel``, or without one the uplink part's reading
    (independent errors when ``sigma`` > 0, else ideal)."""
    if cfg.channel is not None:
        return cfg.channel
    if cfg.sigma > 0:
        return ChannelConfig(model="independent", sigma=cfg.sigma, select=cfg.select)
    return ChannelConfig(model="ideal")


def builtin_model(config: ChannelConfig) -> ChannelModel:
    """The built-in model ``config.model`` names (a plugin needs ``bench.registry``)."""
    if config.model not in BUILTIN_MODELS:
        raise InputError(
            f"{config.model!r} is a plugin channel model: compose the episode with "
            "bench.compose (which loads plugins)",
            field="model",
        )
    factory: ModelFactory = globals()[config.model]
    return factory(config)
