"""Multi-agent pickup and delivery (MAPD) on the strict floor: an open stream of tasks.

The benchmark of pibt2's MAPD experiments: each task appears at its timestep with a pickup
and a different delivery cell drawn uniformly from the ``.pd`` marks (``frequency`` tasks
per timestep; a fractional frequency spaces them out); agents start on distinct endpoints
(the non-task endpoints first, as in token passing's well-formed warehouses). A controller
(``MapdController``: task assignment and moves; ``heuristics.mapd``) decides every slot;
the strict floor (``sim.floor``) executes and counts conflicts as planner faults.

The runner, not the controller, observes pickups and deliveries from the floor's positions:
a task is picked up when its agent stands on the pickup, delivered when the agent, carrying
it, stands on the delivery. ``service_time`` is the mean of delivery minus appearance,
``makespan`` the last delivery.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from instances.errors import InputError
from instances.maps import GridMap
from instances.pd import PdMarks
from sim.floor import UNREACH, Floor, Grid


@dataclass(frozen=True, slots=True)
class Task:
    id: int
    appear: int
    pickup: int
    delivery: int


@dataclass(frozen=True)
class MapdProblem:
    """A grid and its marked cells as flat indices ``y * width + x``."""

    grid: Grid
    pickups: tuple[int, ...]
    deliveries: tuple[int, ...]
    parking: tuple[int, ...]
    endpoints: frozenset[int]

    @classmethod
    def of(cls, gm: GridMap, marks: PdMarks) -> MapdProblem:
        """Build it; :class:`InputError` (field ``pd``) when a mark is unreachable."""
        free = [
            (v % gm.width, v // gm.width) not in gm.blocked for v in range(gm.width * gm.height)
        ]
        grid = Grid(gm.width, gm.height, free)

        def flat(cells: Sequence[tuple[int, int]]) -> tuple[int, ...]:
            return tuple(y * gm.width + x for x, y in cells)

        ends = flat(marks.endpoints)
        field = grid.distance_field(frozenset({ends[0]}))
        for v in ends:
            if field[v] >= UNREACH:
                x, y = v % gm.width, v // gm.width
                raise InputError(
                    f"mark at row {y}, col {x} is unreachable from row "
                    f"{ends[0] // gm.width}, col {ends[0] % gm.width}",
                    field="pd",
                )
        return cls(
            grid, flat(marks.pickups), flat(marks.deliveries), flat(marks.parking), frozenset(ends)
        )


def task_stream(
    problem: MapdProblem, n_tasks: int, frequency: float, rng: np.random.Generator
) -> list[Task]:
    """``n_tasks`` tasks, ``frequency`` per timestep from t = 0; pickup != delivery."""
    if n_tasks < 1 or frequency <= 0:
        raise ValueError("n_tasks must be >= 1 and frequency > 0")
    tasks = []
    for i in range(n_tasks):
        p = d = 0
        while p == d:
            p = problem.pickups[int(rng.integers(len(problem.pickups)))]
            d = problem.deliveries[int(rng.integers(len(problem.deliveries)))]
        tasks.append(Task(i, int(i // frequency), p, d))
    return tasks


def start_cells(problem: MapdProblem, n_agents: int, rng: np.random.Generator) -> list[int]:
    """Distinct start endpoints: non-task endpoints while they last, then task endpoints."""
    park = list(problem.parking)
    rest = sorted(problem.endpoints - set(park))
    if n_agents > len(park) + len(rest):
        raise InputError(
            f"{n_agents} agents but only {len(park) + len(rest)} endpoints", field="agents"
        )
    first = [park[i] for i in rng.permutation(len(park))[:n_agents]]
    more = [rest[i] for i in rng.permutation(len(rest))[: n_agents - len(first)]]
    return first + more


@dataclass
class MapdView:
    """What a controller reads each slot (it must not change it)."""

    t: int
    pos: list[int]
    tasks: list[Task]  # appeared so far (index = task id)
    open: list[int]  # appeared, not yet assigned (ids, appearance order)
    task_of: list[int]  # agent -> task id or -1
    picked: list[bool]  # agent -> its task is picked up


class MapdController(Protocol):
    def decide(self, view: MapdView) -> tuple[dict[int, int], list[int]]:
        """New assignments ``{task id: free agent}`` and every agent's next cell."""
        ...

    def stats(self) -> dict[str, Any]: ...


@dataclass
class MapdResult:
    """``agent_of[i]``: the agent task i was assigned to (-1: never); ``positions[t][a]``:
    agent a's cell at timestep t from t = 0 (kept only when asked: ``record``)."""

    metrics: dict[str, Any]
    picked_at: list[int]
    delivered_at: list[int]
    agent_of: list[int]
    positions: list[list[int]] | None = None


def run_mapd(
    problem: MapdProblem,
    tasks: list[Task],
    starts: list[int],
    controller: MapdController,
    rng: np.random.Generator,
    max_timesteps: int = 3000,
    on_slot: Callable[[int, int], None] | None = None,
    record: bool = False,
    deadline: float | None = None,
) -> MapdResult:
    """Run until every task is delivered or ``max_timesteps`` (``failed``).

    ``rng`` only feeds the floor (whose fault recovery draws nothing here: no jitter);
    ``on_slot(t, delivered)`` is called once per slot (progress bars); ``record`` keeps
    every agent's cell at every timestep (``agvbench mapd --paths``). ``deadline``: a
    ``time.perf_counter()`` reading past which the run stops, ``failed`` with the reason in
    ``stop_reason`` (a wall-clock safety cap: the only result that depends on the clock).
    """
    wall0 = time.perf_counter()
    floor = Floor(problem.grid, starts, 0, 0, 2, rng, 0, physics="strict")
    k = len(starts)
    view = MapdView(0, floor.pos, [], [], [-1] * k, [False] * k)
    picked_at = [-1] * len(tasks)
    delivered_at = [-1] * len(tasks)
    agent_of = [-1] * len(tasks)
    positions = [list(floor.pos)] if record else None
    conflicts = done = 0
    t = 0
    stop: str | None = None
    while done < len(tasks) and t < max_timesteps:
        if deadline is not None and time.perf_counter() >= deadline:
            stop = f"wall-clock limit reached at timestep {t}"
            break
        view.t = t
        while len(view.tasks) < len(tasks) and tasks[len(view.tasks)].appear <= t:
            view.open.append(len(view.tasks))
            view.tasks.append(tasks[len(view.tasks)])
        assigned, desired = controller.decide(view)
        _assign(view, assigned, picked_at)
        for i, a in assigned.items():
            agent_of[i] = a
        conflicts += floor.step(desired).conflicts
        if positions is not None:
            positions.append(list(floor.pos))
        t += 1
        done += _arrivals(view, t, picked_at, delivered_at)
        if on_slot is not None:
            on_slot(t, done)
    metrics = _metrics(tasks, delivered_at, conflicts, t, wall0, controller)
    if stop is None and metrics["failed"]:
        stop = f"timestep cap {max_timesteps} reached"
    metrics["stop_reason"] = stop
    return MapdResult(metrics, picked_at, delivered_at, agent_of, positions)


def _assign(view: MapdView, assigned: dict[int, int], picked_at: list[int]) -> None:
    opened = set(view.open)
    for i, a in assigned.items():
        if i not in opened or view.task_of[a] >= 0:
            raise RuntimeError(f"controller assigned task {i} to agent {a}: not open or busy")
        opened.discard(i)
        view.task_of[a] = i
        if view.pos[a] == view.tasks[i].pickup:
            view.picked[a] = True
            picked_at[i] = view.t
    view.open[:] = [i for i in view.open if i in opened]


def _arrivals(view: MapdView, t: int, picked_at: list[int], delivered_at: list[int]) -> int:
    n = 0
    for a, i in enumerate(view.task_of):
        if i < 0:
            continue
        task, p = view.tasks[i], view.pos[a]
        if not view.picked[a] and p == task.pickup:
            view.picked[a] = True
            picked_at[i] = t
        elif view.picked[a] and p == task.delivery:
            delivered_at[i] = t
            view.task_of[a], view.picked[a] = -1, False
            n += 1
    return n


def _metrics(
    tasks: list[Task],
    delivered_at: list[int],
    conflicts: int,
    t_end: int,
    wall0: float,
    controller: MapdController,
) -> dict[str, Any]:
    done = [d - tk.appear for tk, d in zip(tasks, delivered_at, strict=True) if d >= 0]
    return {
        "service_time": round(float(np.mean(done)), 6) if done else None,
        "makespan": max(delivered_at) if done else None,
        "tasks_done": len(done),
        "n_tasks": len(tasks),
        "failed": len(done) < len(tasks),
        "timesteps": t_end,
        "conflicts": conflicts,
        **controller.stats(),
        "runtime_s": round(time.perf_counter() - wall0, 6),
    }
