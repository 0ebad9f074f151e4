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
    """The MRTA of ``cfg.mrta``: heuristics.assigners' SA/LNS or greedy."""
    from heuristics import assigners

    if cfg.mrta == "greedy":
        return assigners.GreedyAssigner()
    from heuristics.sa import SAParams

    return assigners.SAAssigner(
        SAParams(time_limit=cfg.mrta_time_limit, iterations=cfg.mrta_iterations)
    )


def simulate(
    inst: Instance,
    config: SimConfig,
    seed: int,
    plan: Plan | None = None,
    trace: ReceptionTrace | None = None,
) -> EpisodeResult:
    """Run one episode. ``plan`` replaces the assigner (replayed restricted to each release's
    tasks); ``trace`` replaces the trace that ``config`` describes (comm only)."""
    from heuristics.policies import make_policy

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
