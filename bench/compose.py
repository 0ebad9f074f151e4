"""Composition: wires the heuristics (task assignment, A* policies) into the simulator.

``simulate(inst, config, seed, plan=None, trace=None)``: one seeded episode, the contract
every sweep and the CLI use. The seed feeds three named streams (:mod:`instances.streams`:
task assigner, reception trace, collision jitter), never shared with an instance's streams,
so the same seed gives identical metrics and the channel depends only on (seed, channel, K).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Hashable
from typing import Any

import numpy as np

from bench.plugins import PluginError, call, describe, has_methods
from bench.registry import CHANNELS, SCHEMES, channel_model, online_method
from instances.model import Instance
from instances.plan import Plan
from instances.streams import Domain, stream
from sim.channel_models import episode_channel
from sim.config import SimConfig, uses_channel
from sim.episode import EpisodeResult, start_run
from sim.production import FixedPlanAssigner
from sim.protocols import FleetPolicy, TaskAssigner
from sim.trace import ReceptionTrace


def make_assigner(cfg: SimConfig) -> TaskAssigner:
    """The online task assigner of ``cfg.mrta`` (a registered method or a plugin)."""
    method = online_method(cfg.mrta, "mrta")
    method.online_params(cfg.assignment.params)  # checked as offline, before the episode
    factory = method.assigner
    assert factory is not None
    return factory(cfg)


def channel_trace(inst: Instance, config: SimConfig, seed: int) -> ReceptionTrace:
    """The reception trace of an episode of ``seed``: the channel model of ``config``
    (:func:`sim.channel_models.episode_channel`; registered or a plugin) over ``slot_cap + 1``
    slots, drawn from the seed's channel stream."""
    channel = episode_channel(config)
    model = channel_model(channel, "model")
    what = "trace(n_agents, n_slots, rng)"
    rng = stream(seed, Domain.CHANNEL)
    if channel.model in CHANNELS._entries:  # a built-in: its faults are agvbench's
        trace = model.trace(inst.n_agents, config.cap_for(inst) + 1, rng)
    else:
        trace = call(channel.model, what, model.trace, inst.n_agents, config.cap_for(inst) + 1, rng)
    check_trace(channel.model, trace, inst.n_agents)
    return trace


def check_trace(name: str, trace: Any, n_agents: int) -> None:
    """A channel model's trace must be one of ``n_agents`` AGVs whose ``uplink(slot)`` is a
    bool vector of that length (checked on slot 0)."""
    what = f"channel model {name!r}"
    if not has_methods(trace, "uplink") or not hasattr(trace, "n_agents"):
        raise PluginError(
            f"{what} made {describe(trace)}, not a reception trace (n_agents, uplink(slot))",
            field="model",
        )
    first = call(name, "uplink(0)", trace.uplink, 0, field="model")
    shape = getattr(first, "shape", None)
    if trace.n_agents != n_agents or shape != (n_agents,):
        raise PluginError(
            f"{what} made a trace of {describe(trace.n_agents)} AGVs whose uplink(0) has shape "
            f"{shape}, for {n_agents} AGVs (want n_agents = {n_agents}, shape ({n_agents},))",
            field="model",
        )


def scheme_policy(name: str, make: Any, *args: Any) -> FleetPolicy:
    """The fleet policy of scheme ``name``; a plugin scheme's must have ``decide`` and
    ``stats``, and its ``decide`` is checked every slot (:class:`GuardedPolicy`)."""
    if name in SCHEMES._entries:  # a built-in
        return make(*args)
    return GuardedPolicy(name, call(name, "make(inst, grid, config, trace)", make, *args))


class GuardedPolicy:
    """A plugin scheme's policy: ``decide`` must give one cell index per AGV."""

    def __init__(self, name: str, inner: Any) -> None:
        if not has_methods(inner, "decide", "stats"):
            raise PluginError(
                f"plugin scheme {name!r} made {describe(inner)}, not a fleet policy "
                "(decide(t, floor, goals), stats())",
                field="scheme",
            )
        self.name, self.inner = name, inner

    def decide(self, t: int, floor: Any, goals: list[Any]) -> list[int]:
        out = call(self.name, "decide(t, floor, goals)", self.inner.decide, t, floor, goals)
        ok = isinstance(out, list | tuple) and len(out) == len(goals)
        if not ok or not all(
            isinstance(c, int | np.integer) and not isinstance(c, bool) for c in out
        ):
            raise PluginError(
                f"plugin scheme {self.name!r}: decide(t, floor, goals) returned {describe(out)}, "
                f"not a list of {len(goals)} cell indices",
                field="scheme",
            )
        cells = [int(c) for c in out]
        return cells

    def stats(self) -> dict[str, float | int | None]:
        return dict(call(self.name, "stats()", self.inner.stats))

    @property
    def decision_state(self) -> Callable[[int, Any, list[Any]], Hashable] | None:
        """The plugin's own ``decision_state`` (optional: without it a standstill ends by the
        window rule), guarded like ``decide``: an exception or an unhashable state is the
        plugin's fault."""
        fn = getattr(self.inner, "decision_state", None)
        if not callable(fn):
            return None

        def guarded(t: int, floor: Any, goals: list[Any]) -> Hashable:
            out = call(self.name, "decision_state(t, floor, goals)", fn, t, floor, goals)
            try:
                hash(out)
            except TypeError:
                raise PluginError(
                    f"plugin scheme {self.name!r}: decision_state(t, floor, goals) returned "
                    f"{describe(out)}, not a hashable state",
                    field="scheme",
                ) from None
            return out

        return guarded

    def __getattr__(self, attr: str) -> Any:
        return getattr(self.inner, attr)


def simulate(
    inst: Instance,
    config: SimConfig,
    seed: int,
    plan: Plan | None = None,
    trace: ReceptionTrace | None = None,
    time_limit: float | None = None,
    progress: Any = None,
) -> EpisodeResult:
    """Run one episode. ``plan`` replaces the assigner (replayed restricted to each release's
    tasks); ``trace`` replaces the trace of ``config``'s channel model (:func:`channel_trace`;
    comm and plugin schemes only)."""
    make_policy = SCHEMES.get(config.scheme, "scheme")
    wall0 = time.perf_counter()
    assigner: TaskAssigner = (
        FixedPlanAssigner(inst, plan) if plan is not None else make_assigner(config)
    )
    orders = plan.station_orders if plan is not None and config.keep_station_orders else None
    if trace is None and uses_channel(config.scheme):
        trace = channel_trace(inst, config, seed)
    run = start_run(inst, config, seed, assigner, trace, orders)
    policy = scheme_policy(config.scheme, make_policy, inst, run.grid, config, run.gate)
    res = run.run(policy, time_limit=time_limit, progress=progress)
    res.metrics["runtime_s"] = round(time.perf_counter() - wall0, 6)
    res.metrics["scheme"] = config.scheme
    res.metrics["seed"] = seed
    return res
