"""Composition: wires the heuristics (task assignment, A* policies) into the simulator.

``simulate(inst, config, seed, plan=None, trace=None)``: one seeded episode, the contract
every sweep and the CLI use. The seed feeds three named streams (:mod:`instances.streams`:
task assigner, reception trace, collision jitter), never shared with an instance's streams,
so the same seed gives identical metrics and the channel depends only on (seed, channel, K).
"""

from __future__ import annotations

import time

from instances.model import Instance
from instances.plan import Plan
from sim.config import SimConfig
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


def simulate(
    inst: Instance,
    config: SimConfig,
    seed: int,
    plan: Plan | None = None,
    trace: ReceptionTrace | None = None,
) -> EpisodeResult:
    """Run one episode. ``plan`` replaces the assigner (replayed restricted to each release's
    tasks); ``trace`` replaces the trace that ``config`` describes (comm only)."""
    from bench.registry import SCHEMES

    make_policy = SCHEMES.get(config.scheme, "scheme")
    wall0 = time.perf_counter()
    assigner: TaskAssigner = (
        FixedPlanAssigner(inst, plan) if plan is not None else make_assigner(config)
    )
    orders = plan.station_orders if plan is not None and config.keep_station_orders else None
    run = start_run(inst, config, seed, assigner, trace, orders)
    res = run.run(make_policy(inst, run.grid, config, run.gate))
    res.metrics["runtime_s"] = round(time.perf_counter() - wall0, 6)
    res.metrics["scheme"] = config.scheme
    res.metrics["seed"] = seed
    return res
