"""One episode = one call: production + floor physics + a navigation scheme, slot by slot.

Each slot t: production advances (releases and assignment, pickups and deliveries, stations),
the scheme picks every AGV's next cell, the floor resolves the slot. The episode ends when
every task is delivered (makespan = the last delivery slot) or at ``slot_cap`` (``failed``;
makespan is then the cap).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from instances.model import Instance
from sim.config import SimConfig
from sim.floor import Floor, Grid
from sim.production import Production, TaskRecord
from sim.protocols import FleetPolicy, TaskAssigner
from sim.trace import IdealTrace, ReceptionTrace, UplinkGate, independent_error_trace

METRIC_NAMES: tuple[str, ...] = (
    "makespan",
    "tasks_done",
    "collisions",
    "congestion_events",
    "conflicts",
    "total_tardiness",
    "late_tasks",
    "waits",
    "yields",
    "replans",
    "astar_calls",
    "planner_cpu_s",
    "runtime_s",
    "failed",
    "uplink_success_rate",
    "mean_info_age",
)


@dataclass
class EpisodeResult:
    """Flat ``metrics`` (names in METRIC_NAMES at least), per-task times, per-AGV figures,
    and with ``record_events`` the event log and positions ``(slots + 1, K)``."""

    metrics: dict[str, Any]
    tasks: TaskRecord
    per_agent: dict[str, list[Any]] = field(default_factory=dict)
    events: list[dict[str, Any]] | None = None
    positions: np.ndarray | None = None

    def to_json(self) -> dict[str, Any]:
        return dict(self.metrics)


def build_trace(inst: Instance, cfg: SimConfig, rng: np.random.Generator) -> ReceptionTrace:
    """The reception trace of ``cfg``: contention channel, independent errors, or ideal."""
    k, slots = inst.n_agents, cfg.slot_cap + 1
    if cfg.channel is not None:
        from sim.channel import generate_trace, parse_channel_spec  # lazy: another module

        return generate_trace(parse_channel_spec(cfg.channel), k, slots, rng)
    if cfg.sigma > 0:
        return independent_error_trace(k, slots, cfg.sigma, cfg.select, rng)
    return IdealTrace(k)


def run_episode(
    inst: Instance,
    cfg: SimConfig,
    grid: Grid,
    assigner: TaskAssigner,
    policy: FleetPolicy,
    rng: np.random.Generator,
    floor_rng: np.random.Generator,
    station_orders: dict[int, tuple[int, ...]] | None = None,
    gate: UplinkGate | None = None,
) -> EpisodeResult:
    """Run the episode to completion or ``slot_cap``; see the module docstring.

    ``rng`` feeds the task assigner, ``floor_rng`` the collision-recovery jitter. ``gate``:
    the comm scheme's trace wrapper; each slot it learns which AGVs hold a task (its
    ``senders=busy`` reading), and with ``record_events`` it logs every uplink attempt.
    """
    wall0 = time.perf_counter()
    starts = [inst.flat(a.start) for a in inst.agents]
    floor = Floor(
        grid,
        starts,
        cfg.collision_delay,
        cfg.congestion_delay,
        cfg.kappa_star,
        floor_rng,
        cfg.collision_jitter,
        cfg.physics,
    )
    prod = Production(inst, grid, assigner, rng, station_orders, cfg.record_events)
    record = cfg.record_events
    positions: list[list[int]] = [list(floor.pos)] if record else []
    events = prod.stats.events
    if gate is not None and record:
        gate.log = events
    collisions = congestion = conflicts = waits = frozen_slots = 0
    t = 0
    failed = False
    while True:
        prod.begin_slot(t, floor.pos, floor.frozen)
        if prod.done():
            break
        if t >= cfg.slot_cap:
            failed = True
            break
        goals = prod.goals(t)
        if gate is not None and gate.busy_only:
            gate.set_senders(np.fromiter((bool(g.cells) for g in goals), bool, len(goals)))
        desired = policy.decide(t, floor, goals)
        pos, frz = floor.pos, floor.frozen
        for k, g in enumerate(goals):
            if frz[k] > 0:
                frozen_slots += 1
            elif desired[k] == pos[k] and g.cells and not g.hold and pos[k] not in g.cells:
                waits += 1
        out = floor.step(desired)
        collisions += out.collisions
        congestion += out.congestion_events
        conflicts += out.conflicts
        if record:
            positions.append(list(floor.pos))
            kind = "conflict" if cfg.physics == "strict" else "collision"
            for c in out.contested_cells:
                events.append({"t": t + 1, "event": kind, "cell": c})
            for c in out.congested_cells:
                events.append({"t": t + 1, "event": "congestion", "cell": c})
        t += 1
    metrics = _metrics(inst, prod, t, failed)
    metrics.update(
        collisions=collisions,
        congestion_events=congestion,
        conflicts=conflicts,
        waits=waits,
        frozen_slots=frozen_slots,
    )
    pstats = policy.stats()
    metrics.update(pstats)
    metrics.setdefault("uplink_success_rate", None)
    metrics.setdefault("mean_info_age", None)
    metrics["runtime_s"] = round(time.perf_counter() - wall0, 6)
    per_agent: dict[str, list[Any]] = {"final_stock": list(prod.stock)}
    extra = getattr(policy, "per_agent", None)
    if callable(extra):
        per_agent.update(extra())
    return EpisodeResult(
        metrics=metrics,
        tasks=prod.rec,
        per_agent=per_agent,
        events=events if record else None,
        positions=np.array(positions, dtype=np.int32) if record else None,
    )


def _metrics(inst: Instance, prod: Production, t_end: int, failed: bool) -> dict[str, Any]:
    a, rec = inst.arrays, prod.rec
    done = [m for m in range(inst.n_tasks) if rec.delivered[m] >= 0]
    tard = [max(0, rec.delivered[m] - a.deadline[m]) for m in done]
    makespan = t_end if failed else max((rec.delivered[m] for m in done), default=0)
    return {
        "makespan": makespan,
        "tasks_done": len(done),
        "n_tasks": inst.n_tasks,
        "failed": failed,
        "slots": t_end,
        "total_tardiness": sum(tard),
        "late_tasks": sum(1 for x in tard if x > 0),
        "over_tau_tasks": sum(1 for m, x in zip(done, tard, strict=True) if x > a.tau[m]),
        "assign_calls": prod.stats.assign_calls,
        "assign_cpu_s": round(prod.stats.assign_cpu_s, 6),
        "resupplies": prod.stats.resupplies,
        "pickup_wait_slots": prod.stats.pickup_wait_slots,
        "stock_violations": prod.stats.stock_violations,
    }
