"""Tiny hand-built instances on a 9 x 3 corridor, small enough to work out times by hand.

::

    y=0   .  .  .  .  .  .  .  .  .
    y=1   .  S0 .  .  S1 .  .  S2 .
    y=2   .  .  .  .  .  .  .  .  .
          x=0 1  2  3  4  5  6  7  8

Node distances (min over access cells): d(S0,S1) = 1 via (2,1)-(3,1); d(S1,S2) = 1 via
(5,1)-(6,1); d(S0,S2) = 6 (row 1 is cut by S1, so a detour through row 0 or 2);
d((0,0),S0) = d((0,2),S0) = 1; d((0,0),S1) = 4.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import pytest

from instances.evaluate import EvalState
from instances.model import Agent, Batch, Cell, Instance, Line, Station, Task

CORRIDOR_STATIONS: tuple[Cell, ...] = ((1, 1), (4, 1), (7, 1))


@dataclass(frozen=True)
class T:
    """A task spec for :func:`build`; defaults keep stock and deadlines out of the way."""

    pickup: int
    delivery: int
    t_p: int
    d_plus: int = 1
    d_minus: int = 1
    deadline: int = 1000
    tau: int = 0


def build(
    lines: Sequence[Sequence[T]],
    agents: Sequence[tuple[Cell, int]],
    *,
    batch_of_line: Sequence[int] | None = None,
    releases: Sequence[int] = (0,),
    resupply: Sequence[Cell] = (),
    refill_time: int = 0,
    capacity: int = 20,
) -> Instance:
    """A corridor instance: ``lines`` of task specs (chained in order), ``agents`` as
    ``(start cell, stock)``; line l belongs to batch ``batch_of_line[l]`` (default 0)."""
    bol = list(batch_of_line) if batch_of_line is not None else [0] * len(lines)
    tasks: list[Task] = []
    line_objs: list[Line] = []
    for li, specs in enumerate(lines):
        ids = list(range(len(tasks), len(tasks) + len(specs)))
        for s, (m, spec) in enumerate(zip(ids, specs, strict=True)):
            tasks.append(
                Task(
                    id=m,
                    line=li,
                    batch=bol[li],
                    mu=s + 1,
                    pickup=spec.pickup,
                    delivery=spec.delivery,
                    t_p=spec.t_p,
                    d_plus=spec.d_plus,
                    d_minus=spec.d_minus,
                    deadline=spec.deadline,
                    tau=spec.tau,
                    upstream=m - 1 if s > 0 else None,
                    downstream=m + 1 if s < len(specs) - 1 else None,
                )
            )
        line_objs.append(Line(id=li, batch=bol[li], tasks=tuple(ids)))
    batches = tuple(
        Batch(id=b, release=r, lines=tuple(li for li in range(len(lines)) if bol[li] == b))
        for b, r in enumerate(releases)
    )
    return Instance.create(
        name="corridor",
        width=9,
        height=3,
        blocked=frozenset(),
        stations=tuple(Station(id=i, type=i, cell=c) for i, c in enumerate(CORRIDOR_STATIONS)),
        resupply=tuple(resupply),
        agents=tuple(
            Agent(id=k, start=c, stock=q, capacity=capacity) for k, (c, q) in enumerate(agents)
        ),
        batches=batches,
        lines=tuple(line_objs),
        tasks=tuple(tasks),
        refill_time=refill_time,
    )


@pytest.fixture
def make_instance() -> Callable[..., Instance]:
    """The :func:`build` function, for tests that need a variant."""
    return build


@pytest.fixture
def chain() -> Instance:
    """One line S0 -> S1 -> S2 (t_p 3 then 2), one AGV at (0,0)."""
    return build([[T(0, 1, 3), T(1, 2, 2)]], [((0, 0), 10)])


@pytest.fixture
def contention() -> Instance:
    """Two one-task lines both picking up at S0 (t_p 3 and 4); AGVs at (0,0) and (0,2)."""
    return build([[T(0, 1, 3)], [T(0, 2, 4)]], [((0, 0), 10), ((0, 2), 10)])


@pytest.fixture
def arrival_order() -> Instance:
    """Line 0: S1 -> S0 (t_p 1), S0 -> S2 (t_p 2); line 1: S0 -> S1 (t_p 8)."""
    return build([[T(1, 0, 1), T(0, 2, 2)], [T(0, 1, 8)]], [((0, 0), 10), ((0, 2), 10)])


@pytest.fixture
def resupply_inst() -> Instance:
    """One AGV at (0,2) with stock 2 must resupply for d_minus 5; R0 = (8,2), R1 = (2,0)."""
    return build(
        [[T(0, 1, 1, d_plus=6, d_minus=5)]], [((0, 2), 2)], resupply=((8, 2), (2, 0)), refill_time=2
    )


@pytest.fixture
def two_lines() -> Instance:
    """Two lines S0 -> S1 -> S2 (tasks 0, 1 and 2, 3); AGVs at (0,0) and (0,2)."""
    return build([[T(0, 1, 1), T(1, 2, 1)], [T(0, 1, 1), T(1, 2, 1)]], [((0, 0), 10), ((0, 2), 10)])


@pytest.fixture
def chain_state() -> EvalState:
    """Mid-episode on ``chain``: task 0 done; the AGV is at (2,1) at t=10 with stock 5;
    task 1's input arrived at 8; station 1 is busy until 9."""
    return EvalState(
        agent_time=(10,),
        agent_cell=((2, 1),),
        agent_stock=(5,),
        input_time={1: 8},
        station_free=(0, 9, 0),
    )
