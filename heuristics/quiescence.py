"""Decision states of the built-in schemes (issue 28): what a deadlock proof needs from them.

A scheme's ``decision_state(t, floor, goals)`` (called at the start of slot t, before
``decide``) is every piece of state its decisions from slot t on depend on besides the
floor and the goals, written relative to t: routes as the cells still ahead, remembered
crowds as the slots they still count, A* horizons as the slots left to the deadline bound,
safety stays as the slots left, received maps as their age and the routes still ahead in
them. Two slots with the same floor, goals and decision state therefore give the same
decisions and again equal states one slot later: :class:`sim.episode.EpisodeRun` ends an
episode whose state repeats with nothing progressing in between at once, as a deadlock.

AGVs that are idle, at their goal or holding (not :func:`active`) are left out: with the
goals unchanged they stay so, and their routes, memories and maps are never read.
"""

from __future__ import annotations

from collections.abc import Hashable
from typing import TYPE_CHECKING

import numpy as np

from sim.protocols import Goal

if TYPE_CHECKING:
    from heuristics.policies import _Planned


def active(goal: Goal, p: int) -> bool:
    """An AGV that plans and moves: it has a goal, is not at it and does not hold."""
    return bool(goal.cells) and not goal.hold and p not in goal.cells


def astar_bound(pl: _Planned, t: int, p: int, goal: Goal) -> tuple[int, bool]:
    """What A* from cell p at slot t depends on in time: its horizon relative to t and the
    late flag (the same arithmetic as :meth:`heuristics.astar.SpaceTimeAStar.plan`)."""
    d0 = pl.grid.distance_field(goal.cells)[p]
    rel = d0 + pl.planner.slack
    latest = goal.latest
    if latest is None:
        return rel, False
    if t + d0 <= latest:
        return min(rel, latest - t), False
    return rel, True


def route_state(pl: _Planned, k: int, t: int, p: int, goal: Goal) -> Hashable:
    """AGV k's route as it matters from slot t on: the cells still ahead while it is on
    plan (what ``_on_plan`` and ``_next`` read), else only that it replans."""
    if pl.route_key[k] != goal.key:
        return None
    r, i = pl.route[k], t - pl.route_t0[k]
    if 0 <= i < len(r) and r[i] == p:
        return r[i:]
    return None


def memory_state(pl: _Planned, k: int, t: int) -> frozenset[tuple[int, int, int]]:
    """The crowds AGV k remembers that can still count: (cell, slots left, load) for a load
    at the threshold whose last counted slot ``seen + local_memory`` is after t. Others are
    never read again: an entry is only overwritten by sensing, never updated from its value."""
    if not pl.cfg.local_memory:
        return frozenset()
    thr, span = pl.cfg.congestion_threshold, pl.cfg.local_memory
    return frozenset(
        (c, seen + span - t, load)
        for c, (seen, load) in pl.memory[k].items()
        if load >= thr and seen + span > t
    )


def planned_state(pl: _Planned, k: int, t: int, p: int, goal: Goal) -> tuple[Hashable, ...]:
    """Route, memory and A* horizon of an active AGV k (local and comm)."""
    return (route_state(pl, k, t, p, goal), memory_state(pl, k, t), astar_bound(pl, t, p, goal))


def rows_ahead(cells: np.ndarray, t0: np.ndarray, length: np.ndarray, t: int) -> Hashable:
    """Route rows (a cell per slot from ``t0``, ``length`` cells) as the cells from slot t
    on: everything a map, a position or a belief at slot t or later reads of them."""
    start = t - t0
    return tuple(
        tuple(cells[j, s:m].tolist()) if s < m else ()
        for j, (s, m) in enumerate(zip(start.tolist(), length.tolist(), strict=True))
    )


def received_state(received: np.ndarray, t: int, stale_after: int) -> Hashable:
    """Reception slots as what fallback=local reads of them: never, or the age up to stale."""
    return tuple(-1 if r < 0 else min(t - r, stale_after + 1) for r in received.tolist())
