"""Composition: wires the heuristics (task assignment, A* policies) into the simulator.

``simulate(inst, config, seed, plan=None, trace=None)``: one seeded episode, the contract
every sweep and the CLI use. The seed feeds three named streams (:mod:`instances.streams`:
task assigner, reception trace, collision jitter), never shared with an instance's streams,
so the same seed gives identical metrics and the channel depends only on (seed, channel, K).
"""

from __future__ import annotations

import time

from instances.errors import InputError
from instances.model import Instance
from instances.plan import Plan
from instances.streams import Domain, stream
from sim.channel_models import episode_channel
from sim.config import SimConfig, uses_channel
from sim.episode import EpisodeResult, start_run
from sim.production import FixedPlanAssigner
from sim.protocols import TaskAssigner
from sim.trace import ReceptionTrace


def make_assigner(cfg: SimConfig) -> TaskAssigner:
    """The online task assigner of ``cfg.mrta`` (a registered method or a plugin)."""
    from bench.registry import online_method

    factory = online_method(cfg.mrta, "mrta").assigner
    assert factory is not None
    return factory(cfg)


def channel_trace(inst: Instance, config: SimConfig, seed: int) -> ReceptionTrace:
    """The reception trace of an episode of ``seed``: the channel model of ``config``
    (:func:`sim.channel_models.episode_channel`; registered or a plugin) over ``slot_cap + 1``
    slots, drawn from the seed's channel stream."""
    from bench.registry import channel_model

    if seed < 0:
        raise InputError("seed must be >= 0", field="seed")
    channel = episode_channel(config)
    model = channel_model(channel, "model")
    trace = model.trace(inst.n_agents, config.slot_cap + 1, stream(seed, Domain.CHANNEL))
    if not callable(getattr(trace, "uplink", None)) or not hasattr(trace, "n_agents"):
        raise InputError(
            f"channel model {channel.model!r} made {type(trace).__name__}, not a reception "
            "trace (n_agents, uplink(slot))",
            field="model",
        )
    return trace


def simulate(
    inst: Instance,
    config: SimConfig,
    seed: int,
    plan: Plan | None = None,
    trace: ReceptionTrace | None = None,
) -> EpisodeResult:
    """Run one episode. ``plan`` replaces the assigner (replayed restricted to each release's
    tasks); ``trace`` replaces the trace of ``config``'s channel model (:func:`channel_trace`;
    comm and plugin schemes only)."""
    from bench.registry import SCHEMES

    make_policy = SCHEMES.get(config.scheme, "scheme")
    wall0 = time.perf_counter()
    assigner: TaskAssigner = (
        FixedPlanAssigner(inst, plan) if plan is not None else make_assigner(config)
    )
    orders = plan.station_orders if plan is not None and config.keep_station_orders else None
    if trace is None and uses_channel(config.scheme):
        trace = channel_trace(inst, config, seed)
    run = start_run(inst, config, seed, assigner, trace, orders)
    res = run.run(make_policy(inst, run.grid, config, run.gate))
    res.metrics["runtime_s"] = round(time.perf_counter() - wall0, 6)
    res.metrics["scheme"] = config.scheme
    res.metrics["seed"] = seed
    return res
