"""One episode = one call: production + floor physics + a navigation scheme, slot by slot.

Each slot t: production advances (releases and assignment, pickups and deliveries, stations),
the scheme picks every AGV's next cell, the floor resolves the slot. The episode ends when
every task is delivered (makespan = the last delivery slot), or ``failed`` (makespan = the
last slot, ``stop_reason`` says why) at ``slot_cap``, at a wall-clock limit, or at a
deadlock: at once when the standstill's whole state repeats (:class:`Repeats`), else after
:func:`stall_window` slots of standstill (docs/simulator.md, "How an episode ends").
"""

from __future__ import annotations

import time
from collections.abc import Callable, Hashable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from instances.errors import InputError
from instances.model import Instance
from instances.streams import Domain, stream
from sim.channel_models import builtin_model, episode_channel
from sim.config import SimConfig, uses_channel
from sim.floor import Floor, Grid, StepOutcome
from sim.production import Production, TaskRecord
from sim.protocols import FleetPolicy, FleetView, Goal, TaskAssigner
from sim.trace import ReceptionTrace, UplinkGate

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
    "mean_map_age",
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
    stop_reason: str | None = None  # a failed episode: slot cap, deadlock or wall-clock limit

    def to_json(self) -> dict[str, Any]:
        return dict(self.metrics)


PROGRESS_S = 5.0  # seconds between progress calls of a long episode


def stall_window(cfg: SimConfig) -> int:
    """Slots of standstill after which an episode is a deadlock: longer than anything a
    scheme waits on by design (its memory, map horizon, A* slack, safety stays)."""
    return 256 + 2 * (
        cfg.local_memory + cfg.map_horizon + cfg.astar_slack + cfg.hold_slots + cfg.safety_stay
    )


def build_trace(inst: Instance, cfg: SimConfig, rng: np.random.Generator) -> ReceptionTrace:
    """The reception trace of ``cfg``'s built-in channel model (:mod:`sim.channel_models`),
    for drivers without the registry (:mod:`sim.marl`); ``bench.compose`` passes the trace
    of any registered or plugin model instead."""
    return builtin_model(episode_channel(cfg)).trace(inst.n_agents, cfg.cap_for(inst) + 1, rng)


def episode_gate(
    inst: Instance, cfg: SimConfig, seed: int, trace: ReceptionTrace | None = None
) -> UplinkGate | None:
    """The uplink gate of an episode of ``seed``: ``trace`` (or, under comm, the trace of
    ``cfg``'s built-in channel model, :func:`build_trace` from the seed's channel stream)
    behind an :class:`UplinkGate`; None when there is no trace (uncontrolled and local need
    none)."""
    if uses_channel(cfg.scheme) and trace is None:
        trace = build_trace(inst, cfg, stream(seed, Domain.CHANNEL))
    if trace is None:
        return None
    if trace.n_agents != inst.n_agents:
        raise InputError(
            f"trace has {trace.n_agents} AGVs, the instance {inst.n_agents}", field="trace"
        )

    busy = cfg.channel is not None and cfg.channel.senders == "busy"
    return UplinkGate(trace, busy_only=busy)


def start_run(
    inst: Instance,
    cfg: SimConfig,
    seed: int,
    assigner: TaskAssigner,
    trace: ReceptionTrace | None = None,
    station_orders: dict[int, tuple[int, ...]] | None = None,
) -> EpisodeRun:
    """The episode of ``seed``: its gate (:func:`episode_gate`) and the seed's assigner and
    jitter streams (:mod:`instances.streams`), so every driver of one seed runs one episode."""
    gate = episode_gate(inst, cfg, seed, trace)
    return EpisodeRun(
        inst,
        cfg,
        Grid.of(inst),
        assigner,
        stream(seed, Domain.ASSIGNER),
        stream(seed, Domain.JITTER),
        station_orders,
        gate,
    )


class EpisodeRun:
    """One episode advanced slot by slot: :func:`run_episode` drives it with a fleet policy,
    :mod:`sim.marl` with the agents' actions. Per slot: :meth:`begin` (production; the goals,
    or None once the episode is over), then :meth:`step` with every AGV's desired cell."""

    def __init__(
        self,
        inst: Instance,
        cfg: SimConfig,
        grid: Grid,
        assigner: TaskAssigner,
        rng: np.random.Generator,
        floor_rng: np.random.Generator,
        station_orders: dict[int, tuple[int, ...]] | None = None,
        gate: UplinkGate | None = None,
    ) -> None:
        self.wall0 = time.perf_counter()
        self.inst, self.cfg, self.grid, self.gate = inst, cfg, grid, gate
        starts = [inst.flat(a.start) for a in inst.agents]
        if cfg.physics == "strict":
            _distinct_starts(inst, starts)
        self.floor = Floor(
            grid,
            starts,
            cfg.collision_delay,
            cfg.congestion_delay,
            cfg.kappa_star,
            floor_rng,
            cfg.collision_jitter,
            cfg.physics,
        )
        self.prod = Production(inst, grid, assigner, rng, station_orders, cfg.record_events)
        self.positions: list[list[int]] = [list(self.floor.pos)] if cfg.record_events else []
        self.events = self.prod.stats.events
        if gate is not None and cfg.record_events:
            gate.log = self.events
        self.counts = dict.fromkeys(
            ("collisions", "congestion_events", "conflicts", "waits", "frozen_slots"), 0
        )
        self.t = 0
        self.failed = self.over = False
        self.stop_reason: str | None = None  # why a failed episode stopped
        self.goals: list[Goal] = []
        self.cap = cfg.cap_for(inst)
        self.stall_window = stall_window(cfg)
        self._still: tuple[tuple[int, ...], int, int] | None = None
        self._still_since = 0
        self.policy: FleetPolicy | None = None  # the scheme :meth:`run` drives (its state)
        self.repeats = Repeats()

    def begin(self) -> list[Goal] | None:
        """Production at slot ``t``; this slot's goals, or None when the episode is over."""
        if self.over:
            return None
        prod, t = self.prod, self.t
        prod.begin_slot(t, self.floor.pos, self.floor.frozen)
        if prod.done() or t >= self.cap:
            self.failed = not prod.done()
            self.stop_reason = None if prod.done() else f"slot cap {self.cap} reached"
            self.over = True
            return None
        self.goals = goals = prod.goals(t)
        if self._stalled(goals):
            self.failed = self.over = True
            self.stop_reason = (
                f"deadlock: no AGV moved and no task progressed in slots "
                f"{t - self.stall_window}..{t}, with nothing left to wait for"
            )
            return None
        first = self._repeated(goals)
        if first is not None:
            self.failed = self.over = True
            self.stop_reason = (
                f"deadlock: no AGV moved and no task progressed since slot "
                f"{self.repeats.since}, and at slot {t} the fleet's, the floor's and the "
                f"scheme's state repeat slot {first}'s, so nothing can move any more"
            )
            return None
        gate = self.gate
        if gate is not None and gate.busy_only:
            gate.set_senders(np.fromiter((bool(g.cells) for g in goals), bool, len(goals)))
        return goals

    def _stalled(self, goals: list[Goal]) -> bool:
        """Whether nothing can move any more: for ``stall_window`` slots no AGV moved, no
        task was picked up or delivered, and nothing time alone resolves is pending (a
        release to come, an AGV waiting for a product or refilling, a frozen AGV)."""
        prod, floor = self.prod, self.floor
        waiting = (
            prod.releases_pending or any(g.hold for g in goals) or any(f > 0 for f in floor.frozen)
        )
        state = (tuple(floor.pos), prod.delivered_count, prod.picked_count)
        if waiting or state != self._still:
            self._still, self._still_since = state, self.t
            return False
        return self.t - self._still_since >= self.stall_window

    def _repeated(self, goals: list[Goal]) -> int | None:
        """The earlier slot of this standstill whose whole state slot ``t`` repeats, or None
        (:class:`Repeats`). Time alone still moves the episode on while a release is to
        come, an AGV holds or a product is in the making: no repetition counts then."""
        prod, floor = self.prod, self.floor
        fn = getattr(self.policy, "decision_state", None)
        pending = (
            fn is None
            or prod.releases_pending
            or any(g.hold for g in goals)
            or prod.products_pending(self.t, floor.pos)
        )
        still = (tuple(floor.pos), prod.delivered_count, prod.picked_count)
        return self.repeats.check(self.t, still, floor, goals, None if pending else fn)

    def step(self, desired: list[int]) -> StepOutcome:
        """Resolve slot ``t`` on the floor with every AGV's desired cell; then ``t += 1``."""
        floor, n, cfg = self.floor, self.counts, self.cfg
        pos, frz = floor.pos, floor.frozen
        for k, g in enumerate(self.goals):
            if frz[k] > 0:
                n["frozen_slots"] += 1
            elif desired[k] == pos[k] and g.cells and not g.hold and pos[k] not in g.cells:
                n["waits"] += 1
        out = floor.step(desired)
        if out.collided and cfg.collision_jitter:  # a random draw: earlier states predict nothing
            self.repeats.forget()
        n["collisions"] += out.collisions
        n["congestion_events"] += out.congestion_events
        n["conflicts"] += out.conflicts
        if cfg.record_events:
            self.positions.append(list(floor.pos))
            kind = "conflict" if cfg.physics == "strict" else "collision"
            for c in out.contested_cells:
                self.events.append({"t": self.t + 1, "event": kind, "cell": c})
            for c in out.congested_cells:
                self.events.append({"t": self.t + 1, "event": "congestion", "cell": c})
        self.t += 1
        return out

    def run(
        self,
        policy: FleetPolicy,
        time_limit: float | None = None,
        progress: Callable[[EpisodeRun], None] | None = None,
        started: float | None = None,
    ) -> EpisodeResult:
        """Drive the rest of the episode with ``policy`` choosing every AGV's next cell.
        ``time_limit``: a wall-clock safety cap (s) counted from ``started`` (a
        ``time.perf_counter`` instant; default: when this run was set up), checked after every
        slot; an episode it cuts is failed and says so in ``stop_reason`` (the only result
        that depends on the clock). ``progress`` is called about every ``PROGRESS_S`` s."""
        since = self.wall0 if started is None else started
        deadline = None if time_limit is None else since + time_limit
        self.policy = policy
        next_note = self.wall0 + PROGRESS_S
        while (goals := self.begin()) is not None:
            self.step(policy.decide(self.t, self.floor, goals))
            if deadline is not None or progress is not None:
                now = time.perf_counter()  # every slot: one slot of 4000 tasks is milliseconds
                if deadline is not None and now >= deadline:
                    self.failed = self.over = True
                    self.stop_reason = f"wall-clock limit of {time_limit:g} s at slot {self.t}"
                elif progress is not None and (self.t & 15) == 0 and now >= next_note:
                    progress(self)
                    next_note = now + PROGRESS_S
        return self.result(policy)

    def result(self, policy: FleetPolicy | None = None) -> EpisodeResult:
        """Metrics (with ``policy``'s own statistics when given), per-task times, per AGV."""
        metrics = _metrics(self.inst, self.prod, self.t, self.failed)
        metrics.update(self.counts)
        if policy is not None:
            metrics.update(policy.stats())
        metrics.setdefault("uplink_success_rate", None)
        metrics.setdefault("mean_info_age", None)
        metrics.setdefault("mean_map_age", None)
        metrics["runtime_s"] = round(time.perf_counter() - self.wall0, 6)
        per_agent: dict[str, list[Any]] = {"final_stock": list(self.prod.stock)}
        extra = getattr(policy, "per_agent", None)
        if callable(extra):
            per_agent.update(extra())
        record = self.cfg.record_events
        return EpisodeResult(
            metrics=metrics,
            tasks=self.prod.rec,
            per_agent=per_agent,
            events=self.events if record else None,
            positions=np.array(self.positions, dtype=np.int32) if record else None,
            stop_reason=self.stop_reason,
        )


class Repeats:
    """The deadlock proof that ends an episode at once (issue 28): in a standstill (no AGV
    moved, nothing picked up or delivered), a slot whose whole state (AGV cells, last
    actions, freeze counters, goals and the scheme's ``decision_state``, see
    :class:`sim.protocols.StatefulPolicy`) equals an earlier slot's repeats the slots in
    between forever, so nothing ever moves again. :meth:`forget` after a random draw (the
    floor's collision jitter): the states before it predict nothing."""

    def __init__(self) -> None:
        self.seen: dict[Hashable, int] = {}  # this standstill's states -> their first slot
        self.still: Hashable = None  # cells and progress counts of the standstill
        self.since = 0  # its first slot

    def forget(self) -> None:
        self.seen.clear()

    def check(
        self,
        t: int,
        still: Hashable,
        floor: FleetView,
        goals: list[Goal],
        scheme: Callable[[int, FleetView, list[Goal]], Hashable | None] | None,
    ) -> int | None:
        """The first slot of the standstill ``still`` whose state slot t repeats, or None.
        ``scheme``: the scheme's ``decision_state``, None while time alone still changes
        something or the scheme exposes no state (then nothing is compared)."""
        if still != self.still:
            self.still, self.since = still, t
            self.seen.clear()
            return None
        state = None if scheme is None else scheme(t, floor, goals)
        if state is None:
            self.seen.clear()
            return None
        key = (tuple(floor.last_action), tuple(floor.frozen), tuple(goals), state)
        first = self.seen.get(key)
        if first is None:
            self.seen[key] = t
        return first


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
    return EpisodeRun(inst, cfg, grid, assigner, rng, floor_rng, station_orders, gate).run(policy)


def _distinct_starts(inst: Instance, starts: list[int]) -> None:
    """Strict physics holds one AGV per cell from slot 0 on."""
    first: dict[int, int] = {}
    for k, c in enumerate(starts):
        j = first.setdefault(c, k)
        if j != k:
            raise InputError(
                f"strict physics needs distinct start cells; AGVs {j} and {k} start at "
                f"{inst.agents[k].start}",
                field="physics",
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
