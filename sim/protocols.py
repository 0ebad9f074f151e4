"""The deciding parts the simulator is given. ``sim`` never imports ``heuristics``."""

from __future__ import annotations

from collections.abc import Hashable
from collections.abc import Set as AbstractSet
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from instances.evaluate import EvalState
from instances.model import Instance
from instances.plan import Plan


@dataclass(frozen=True)
class AssignmentRequest:
    """What a task assigner sees at a batch release (online MRTA).

    ``tasks`` are released and not yet picked up: the returned plan must cover exactly them.
    ``state`` says when/where/with what stock each AGV becomes free (after delivering what it
    carries), the known input times and when each station is free. ``locked`` maps tasks
    already picked up to their AGV; they stay there and are not part of the plan.
    """

    time: int
    state: EvalState
    tasks: frozenset[int]
    locked: dict[int, int]


class TaskAssigner(Protocol):
    """Multi-robot task allocation, called at every batch release."""

    def assign(
        self, inst: Instance, request: AssignmentRequest, rng: np.random.Generator
    ) -> Plan: ...


class PlannedPath(Protocol):
    """A planner's answer: ``cells[i]`` is the position at slot ``t0 + i``."""

    @property
    def found(self) -> bool: ...

    @property
    def cells(self) -> tuple[int, ...]: ...

    @property
    def late(self) -> bool: ...

    @property
    def expanded(self) -> int: ...


class RoutePlanner(Protocol):
    """Space-time route planning on the flat grid (heuristics.astar.SpaceTimeAStar)."""

    def plan(
        self,
        start: int,
        t0: int,
        goals: frozenset[int],
        penalised: AbstractSet[int] = ...,
        latest: int | None = None,
    ) -> PlannedPath: ...


class ConflictRule(Protocol):
    """Right-of-way between two AGVs about to conflict (heuristics.right_of_way)."""

    def yields(self, k: int, k_src: int, k_dst: int, j: int, j_src: int, j_dst: int) -> bool:
        """True when AGV k (moving k_src -> k_dst) must give way to AGV j."""
        ...


@dataclass(frozen=True, slots=True)
class Goal:
    """Where production sends an AGV now. ``cells`` empty: idle. ``hold``: it is at its goal
    and must stay (waiting for a product or refilling). ``key`` changes when the goal does;
    ``latest`` is the last arrival slot that meets the task's deadline (None: no deadline)."""

    cells: frozenset[int]
    key: int
    latest: int | None
    hold: bool


class FleetView(Protocol):
    """Read-only floor state a policy may use (each AGV only reads what it may observe)."""

    @property
    def pos(self) -> list[int]: ...

    @property
    def last_action(self) -> list[int]: ...

    @property
    def frozen(self) -> list[int]: ...


class FleetPolicy(Protocol):
    """A navigation scheme: every slot, each AGV's desired next cell.

    Optional (:class:`StatefulPolicy`): ``decision_state(t, floor, goals)``, which lets a
    deadlock end at once (``sim.episode.EpisodeRun``); without it a standstill ends after
    ``sim.episode.stall_window`` slots."""

    def decide(self, t: int, floor: FleetView, goals: list[Goal]) -> list[int]: ...

    def stats(self) -> dict[str, float | int | None]: ...


class StatefulPolicy(FleetPolicy, Protocol):
    """A scheme that exposes what its decisions depend on (issue 28).

    ``decision_state(t, floor, goals)``, called at the start of slot t before ``decide``:
    a hashable value of every piece of state ``decide`` reads from slot t on besides the
    floor and the goals, relative to t (slots left, not absolute slots), such that two
    slots with equal floor, goals and decision state get equal decisions and again equal
    decision states one slot later, whatever the scheme's random inputs (channel
    receptions). None: no such value now (the window rule decides)."""

    def decision_state(self, t: int, floor: FleetView, goals: list[Goal]) -> Hashable | None: ...
