"""``simulate(inst, config, seed, plan=None, trace=None)``: one seeded episode, the contract
every sweep and the CLI use. The seed is split into independent streams for the task
assigner and the reception trace, so the same seed gives identical metrics.
"""

from __future__ import annotations

import time

import numpy as np

from instances.errors import InputError
from instances.greedy import greedy_plan
from instances.model import Instance
from instances.plan import Plan
from sim.config import SimConfig
from sim.episode import EpisodeResult, build_trace, run_episode
from sim.floor import Grid
from sim.production import FixedPlanAssigner
from sim.protocols import AssignmentRequest, TaskAssigner
from sim.trace import ReceptionTrace


class GreedyPlanAssigner:
    """Fallback greedy MRTA (instances.greedy) used when heuristics.assigners is absent."""

    def assign(self, inst: Instance, request: AssignmentRequest, rng: np.random.Generator) -> Plan:
        return greedy_plan(inst, tasks=sorted(request.tasks), state=request.state)


def make_assigner(cfg: SimConfig) -> TaskAssigner:
    """The MRTA of ``cfg.mrta``: heuristics.assigners' SA/LNS or greedy."""
    try:
        from heuristics import assigners
    except ImportError:
        assigners = None  # type: ignore[assignment]
    if cfg.mrta == "greedy":
        if assigners is not None and hasattr(assigners, "GreedyAssigner"):
            return assigners.GreedyAssigner()  # type: ignore[no-any-return,unused-ignore]
        return GreedyPlanAssigner()
    if assigners is None or not hasattr(assigners, "SAAssigner"):
        raise InputError("SA/LNS assignment is not available yet; use --mrta greedy", field="mrta")
    from heuristics.sa import SAParams

    return assigners.SAAssigner(  # type: ignore[no-any-return,unused-ignore]
        SAParams(time_limit=cfg.mrta_time_limit)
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
    if seed < 0:
        raise InputError("seed must be >= 0", field="seed")
    assign_ss, trace_ss, floor_ss = np.random.SeedSequence(seed).spawn(3)
    grid = Grid.of(inst)
    if config.scheme == "comm" and trace is None:
        trace = build_trace(inst, config, np.random.default_rng(trace_ss))
    if trace is not None and trace.n_agents != inst.n_agents:
        raise InputError(
            f"trace has {trace.n_agents} AGVs, the instance {inst.n_agents}", field="trace"
        )
    assigner: TaskAssigner = (
        FixedPlanAssigner(inst, plan) if plan is not None else make_assigner(config)
    )
    policy = make_policy(inst, grid, config, trace)
    orders = plan.station_orders if plan is not None and config.keep_station_orders else None
    res = run_episode(
        inst,
        config,
        grid,
        assigner,
        policy,
        np.random.default_rng(assign_ss),
        np.random.default_rng(floor_ss),
        station_orders=orders,
    )
    res.metrics["runtime_s"] = round(time.perf_counter() - wall0, 6)
    res.metrics["scheme"] = config.scheme
    res.metrics["seed"] = seed
    return res
