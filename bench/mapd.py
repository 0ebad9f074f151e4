"""The MAPD benchmark (``agvbench mapd``): a map and its ``.pd`` marks, methods run on the
same task streams seed by seed, and their summary (mean and 95% CI over seeds).

Each seed draws its task stream and start cells from their own named streams
(``instances.streams``), so every method of one call sees exactly the same tasks, and runs
interleave method by method inside a seed: runtime ratios come from one process on one
machine state.
"""

from __future__ import annotations

import time
import typing
from collections.abc import Callable, Mapping
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from bench import plugins
from bench.registry import MAPD_METHODS
from instances.errors import InputError
from instances.maps import load_map
from instances.pd import load_pd
from instances.streams import Domain, stream
from sim.floor import illegal_move
from sim.mapd import (
    MapdController,
    MapdProblem,
    MapdResult,
    MapdView,
    Task,
    run_mapd,
    start_cells,
    task_stream,
)

METHODS: tuple[str, ...] = tuple(MAPD_METHODS.names())  # registered (bench.registry), plugins
SUMMARY_METRICS: tuple[str, ...] = ("service_time", "makespan", "runtime_s", "conflicts")


def resolve(arg: str, field: str) -> Path:
    """A file path, else the name of a file shipped in ``instances/maps/``."""
    p = Path(arg)
    if p.is_file():
        return p
    shipped = resources.files("instances").joinpath("maps", arg)
    if shipped.is_file():
        return Path(str(shipped))
    raise InputError(f"no such file (nor a shipped map) {arg!r}", field=field)


def load_problem(map_arg: str, pd_arg: str) -> MapdProblem:
    gm = load_map(resolve(map_arg, "MAP"))
    return MapdProblem.of(gm, load_pd(resolve(pd_arg, "--pd"), gm))


def make_controller(
    method: str, problem: MapdProblem, starts: list[int], seed: int
) -> MapdController:
    """The controller of the MAPD method registered as ``method`` (bench.registry), or of a
    plugin's ``package.module:attr`` factory."""
    make = MAPD_METHODS.get(method, "--method")
    if method in MAPD_METHODS._entries:  # a built-in: its faults are agvbench's
        return typing.cast(MapdController, make(problem, starts, seed))
    what = "make(problem, starts, seed)"
    controller = plugins.call(method, what, make, problem, starts, seed, field="--method")
    if not plugins.has_methods(controller, "decide", "stats"):
        raise plugins.PluginError(
            f"plugin {method!r}: {what} returned {plugins.describe(controller)}, not a MAPD "
            "controller (decide(view), stats())",
            field="--method",
        )
    return GuardedController(method, controller, problem)


def _is_int(x: Any) -> bool:
    return isinstance(x, int | np.integer) and not isinstance(x, bool)


class GuardedController:
    """A plugin's MAPD controller: ``decide(view)`` must give new assignments (open tasks
    to free agents) and one legal next cell per agent, ``stats()`` a mapping of names."""

    def __init__(self, name: str, inner: Any, problem: MapdProblem) -> None:
        self.name, self.inner, self.grid = name, inner, problem.grid

    def decide(self, view: MapdView) -> tuple[dict[int, int], list[int]]:
        what = "decide(view)"
        out = plugins.call(self.name, what, self.inner.decide, view, field="--method")
        if (why := self._wrong(view, out)) is not None:
            raise plugins.PluginError(
                f"plugin {self.name!r}: {what} returned {plugins.describe(out)} at timestep "
                f"{view.t}, {why}",
                field="--method",
            )
        assigned, desired = out
        return {int(i): int(a) for i, a in assigned.items()}, [int(c) for c in desired]

    def _wrong(self, view: MapdView, out: Any) -> str | None:
        k = len(view.pos)
        if not (isinstance(out, tuple | list) and len(out) == 2):
            return "not (assignments {task: agent}, next cells)"
        assigned, desired = out
        if not isinstance(desired, list | tuple) or len(desired) != k:
            return f"not {k} next cells (one per agent)"
        if not isinstance(assigned, Mapping) or not all(map(_is_int, desired)):
            return "not (assignments {task: agent}, next cells)"
        free, opened = {a for a in range(k) if view.task_of[a] < 0}, set(view.open)
        for i, a in assigned.items():
            if not (_is_int(i) and _is_int(a) and i in opened and a in free):
                return f"task {i!r} to agent {a!r}: not an open task to a free agent"
            free.discard(a)
        return illegal_move(self.grid, view.pos, [int(c) for c in desired])

    def stats(self) -> dict[str, Any]:
        out = plugins.call(self.name, "stats()", self.inner.stats, field="--method")
        if not isinstance(out, Mapping) or not all(isinstance(key, str) for key in out):
            raise plugins.PluginError(
                f"plugin {self.name!r}: stats() returned {plugins.describe(out)}, not a "
                "mapping of names to values",
                field="--method",
            )
        return dict(out)


def run_one(
    problem: MapdProblem,
    method: str,
    agents: int,
    n_tasks: int,
    frequency: float,
    seed: int,
    max_timesteps: int = 3000,
    on_slot: Callable[[int, int], None] | None = None,
    time_limit: float | None = None,
) -> dict[str, Any]:
    """One method on seed ``seed``'s task stream; flat metrics."""
    _, res = run_episode(problem, method, agents, n_tasks, frequency, seed, max_timesteps,
                         on_slot, time_limit=time_limit)  # fmt: skip
    return {"method": method, "seed": seed, "agents": agents, **res.metrics}


def run_episode(
    problem: MapdProblem,
    method: str,
    agents: int,
    n_tasks: int,
    frequency: float,
    seed: int,
    max_timesteps: int = 3000,
    on_slot: Callable[[int, int], None] | None = None,
    record: bool = False,
    time_limit: float | None = None,
) -> tuple[list[Task], MapdResult]:
    """One method on seed ``seed``'s task stream: the tasks and the whole result (with every
    agent's cell per timestep when ``record``). ``time_limit``: a wall-clock safety cap (s)
    of the run, counted from here (the controller's set-up included)."""
    deadline = None if time_limit is None else time.perf_counter() + time_limit
    tasks = task_stream(problem, n_tasks, frequency, stream(seed, Domain.MAPD_TASKS))
    starts = start_cells(problem, agents, stream(seed, Domain.MAPD_STARTS))
    controller = make_controller(method, problem, starts, seed)
    floor_rng = stream(seed, Domain.JITTER)
    res = run_mapd(problem, tasks, starts, controller, floor_rng, max_timesteps, on_slot, record,
                   deadline)  # fmt: skip
    return tasks, res


def summarize(rows: list[dict[str, Any]], ci95: Callable[[np.ndarray], float]) -> dict[str, Any]:
    """Per method: mean and CI half-width of each summary metric over its seeds; and the
    ratios of the means of service time and runtime to those of the first method."""
    methods = list(dict.fromkeys(r["method"] for r in rows))
    out: dict[str, Any] = {}
    for m in methods:
        mine = [r for r in rows if r["method"] == m]
        entry: dict[str, Any] = {"runs": len(mine), "failed": sum(bool(r["failed"]) for r in mine)}
        for key in SUMMARY_METRICS:
            v = np.array([np.nan if r[key] is None else r[key] for r in mine], dtype=float)
            entry[key] = {"mean": round(float(np.nanmean(v)), 4), "ci95": round(ci95(v), 4)}
        out[m] = entry
    first = methods[0]
    for m in methods[1:]:
        out[m]["ratio_to_" + first] = {
            key: round(out[m][key]["mean"] / out[first][key]["mean"], 4)
            for key in ("service_time", "runtime_s")
            if out[first][key]["mean"]
        }
    return out
