"""Composition: wires the heuristics (task assignment, A* policies) into the simulator.

``simulate(inst, config, seed, plan=None, trace=None)``: one seeded episode, the contract
every sweep and the CLI use. The seed feeds three named streams (:mod:`instances.streams`:
task assigner, reception trace, collision jitter), never shared with an instance's streams,
so the same seed gives identical metrics and the channel depends only on (seed, channel, K).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Hashable, Mapping
from typing import Any, NoReturn

import numpy as np

from bench.plugins import PluginError, call, describe, has_methods, plugin_fault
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
        n = config.cap_for(inst) + 1
        trace = call(channel.model, what, model.trace, inst.n_agents, n, rng, field="model")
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
    policy = call(name, "make(inst, grid, config, trace)", make, *args, field="scheme")
    return GuardedPolicy(name, policy)


class GuardedPolicy:
    """A plugin scheme's policy: ``decide`` must give every AGV a legal next cell (its own
    or a free 4-neighbour), ``stats`` a mapping of names to numbers, ``per_agent`` (if it
    has one) a mapping of names to lists."""

    def __init__(self, name: str, inner: Any) -> None:
        if not has_methods(inner, "decide", "stats"):
            raise PluginError(
                f"plugin scheme {name!r} made {describe(inner)}, not a fleet policy "
                "(decide(t, floor, goals), stats())",
                field="scheme",
            )
        self.name, self.inner = name, inner
        if has_methods(inner, "per_agent"):  # sim.episode calls it when it is there
            self.per_agent = self._per_agent

    def decide(self, t: int, floor: Any, goals: list[Any]) -> list[int]:
        what = "decide(t, floor, goals)"
        out = call(self.name, what, self.inner.decide, t, floor, goals, field="scheme")
        ok = isinstance(out, list | tuple) and len(out) == len(goals)
        if not ok or not all(
            isinstance(c, int | np.integer) and not isinstance(c, bool) for c in out
        ):
            self._refuse(what, out, f"not a list of {len(goals)} cell indices")
        cells = [int(c) for c in out]
        if (why := floor.illegal_move(cells)) is not None:
            self._refuse(what, out, f"at slot {t}: {why} (a move is to the AGV's own cell "
                         "or a free 4-neighbour of it)")  # fmt: skip
        return cells

    def stats(self) -> dict[str, float | int | None]:
        out = call(self.name, "stats()", self.inner.stats, field="scheme")
        number = int | float | np.integer | np.floating
        if not isinstance(out, Mapping) or not all(
            isinstance(k, str) and (v is None or isinstance(v, number)) for k, v in out.items()
        ):
            self._refuse("stats()", out, "not a mapping of names to numbers (or None)")
        return {
            k: v if v is None or isinstance(v, int | float) else v.item() for k, v in out.items()
        }

    def _per_agent(self) -> dict[str, list[Any]]:
        out = call(self.name, "per_agent()", self.inner.per_agent, field="scheme")
        if not isinstance(out, Mapping) or not all(
            isinstance(k, str) and isinstance(v, list | tuple) for k, v in out.items()
        ):
            self._refuse("per_agent()", out, "not a mapping of names to lists (one value per AGV)")
        return {k: list(v) for k, v in out.items()}

    def _refuse(self, what: str, out: Any, want: str) -> NoReturn:
        raise PluginError(
            f"plugin scheme {self.name!r}: {what} returned {describe(out)}, {want}", field="scheme"
        )

    @property
    def decision_state(self) -> Callable[[int, Any, list[Any]], Hashable] | None:
        """The plugin's own ``decision_state`` (optional: without it a standstill ends by the
        window rule), guarded like ``decide``: an exception or an unhashable state is the
        plugin's fault."""
        fn = getattr(self.inner, "decision_state", None)
        if not callable(fn):
            return None

        def guarded(t: int, floor: Any, goals: list[Any]) -> Hashable:
            what = "decision_state(t, floor, goals)"
            out = call(self.name, what, fn, t, floor, goals, field="scheme")
            try:
                hash(out)
            except BaseException as e:  # unhashable, or a __hash__ of its own that raises
                if not plugin_fault(e):
                    raise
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
    started: float | None = None,
) -> EpisodeResult:
    """Run one episode. ``plan`` replaces the assigner (replayed restricted to each release's
    tasks); ``trace`` replaces the trace of ``config``'s channel model (:func:`channel_trace`;
    comm and plugin schemes only). ``time_limit`` (s) counts from ``started`` (a
    ``time.perf_counter`` instant, e.g. the command's start), by default from this call."""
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
    res = run.run(policy, time_limit, progress, wall0 if started is None else started)
    res.metrics["runtime_s"] = round(time.perf_counter() - wall0, 6)
    res.metrics["scheme"] = config.scheme
    res.metrics["seed"] = seed
    return res
