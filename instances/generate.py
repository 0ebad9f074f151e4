"""Instance generator: the ``paper`` preset (DESIGN section 9) and a ``small`` one for exact
solving.

Randomness comes from one seed split into the named streams of :mod:`instances.streams`
(layout, tasks, fleet; never shared with an episode's streams), so the same seed with another
``agents`` gives the same floor and the same tasks: a sweep over K changes only the fleet.
AGV start cells are a prefix of one seeded permutation, so the fleet of K is nested in the
fleet of K+1.

Deadlines: the greedy plan is run on a *reference fleet* of ``deadline_ref_agents`` AGVs
(the first ones of the permutation); each task's deadline is
``release + ceil(deadline_slack * (AT_greedy - release))``. The rule does not depend on K, and
the reference greedy schedule meets every deadline with zero tardiness by construction.
"""

from __future__ import annotations

import hashlib
import math
from pathlib import Path
from typing import Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, model_validator

from instances.checks import _check_cells, _check_reachability
from instances.errors import InputError
from instances.evaluate import evaluate
from instances.greedy import greedy_plan
from instances.maps import (
    GridMap,
    check_connected,
    place_resupply,
    place_stations,
    read_station_file,
    resolve_map,
)
from instances.model import Agent, Batch, Cell, Instance, Line, Station, Task
from instances.schema import MAX_SIDE
from instances.streams import Domain, stream

Preset = Literal["paper", "small"]


class GeneratorConfig(BaseModel):
    """Every knob of the generator; each is a CLI flag of ``agvbench generate``."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    preset: Preset = Field(
        "paper", description="Preset the other defaults come from (default: paper)."
    )
    seed: int = Field(0, ge=0, description="Master seed of every random stream.")
    agents: int = Field(10, ge=1, le=1000, description="Fleet size K.")
    width: int = Field(10, ge=3, le=MAX_SIDE, description="Grid width W (cells; a map's own).")
    height: int = Field(10, ge=3, le=MAX_SIDE, description="Grid height H (cells; a map's own).")
    map: str | None = Field(
        None,
        description="MovingAI .map file of the floor (a path, or a shipped map's file name); "
        "its blocked cells are the floor's, stations go by the placement rule.",
    )
    stations_file: str | None = Field(
        None,
        description="Station layout file for a map: 'TYPE X Y' per station, 'R X Y' per "
        "resupply point (default: the placement rule of instances.maps).",
        json_schema_extra={"cli": "stations"},
    )
    lines: int = Field(60, ge=1, description="Production lines over all batches.")
    tasks_per_line: int = Field(4, ge=1, le=9, description="omega: tasks (stages) per line.")
    batches: int = Field(4, ge=1, description="Initial batch plus reconfigurations.")
    release_interval: int = Field(60, ge=0, description="Slots between batch releases.")
    stations_per_type: int = Field(
        4, ge=1, description="Stations of each type (one column per type)."
    )
    resupply_points: int = Field(2, ge=0, description="Resupply cells (in the first column).")
    blocked: int = Field(0, ge=0, description="Random blocked cells (connectivity kept).")
    t_p: tuple[int, int] = Field((5, 10), description="Processing time range U{lo..hi}.")
    d_plus: tuple[int, int] = Field((5, 10), description="Produced quantity range.")
    d_minus: tuple[int, int] = Field((5, 10), description="Raw-material demand range.")
    tau: tuple[int, int] = Field((5, 10), description="Soft delay (allowed tardiness) range.")
    capacity: int = Field(20, ge=1, description="d_star: AGV payload capacity.")
    initial_stock: tuple[int, int] = Field((5, 10), description="Initial stock range per AGV.")
    refill_time: int = Field(0, ge=0, description="Slots spent at a resupply point.")
    deadline_slack: float = Field(
        1.5, ge=1.0, description="Deadline = release + slack * greedy time (finite)."
    )
    deadline_ref_agents: int = Field(
        2, ge=1, description="Fleet size of the deadline reference run."
    )

    @model_validator(mode="after")
    def _ranges(self) -> GeneratorConfig:
        for name in ("t_p", "d_plus", "d_minus", "tau", "initial_stock"):
            lo, hi = getattr(self, name)
            if lo < 0 or hi < lo:
                raise ValueError(f"{name}: need 0 <= lo <= hi, got {lo}..{hi}")
        if self.t_p[0] < 1:
            raise ValueError("t_p: processing times must be >= 1")
        if self.d_plus[1] + self.d_minus[1] > self.capacity:
            raise ValueError("capacity: must be >= max d_plus + max d_minus")
        if self.initial_stock[1] > self.capacity:
            raise ValueError("initial_stock: must not exceed capacity")
        if self.map is not None:
            if self.blocked:
                raise ValueError("blocked: a map's floor is its own; no random blocked cells")
            return self  # the map's geometry is checked when it is read (instances.maps)
        if self.stations_file is not None:
            raise ValueError("stations_file: needs a map")
        if max(self.width, self.height) > 60:
            raise ValueError("width: the rectangle generator goes to 60 x 60; use a map beyond")
        types = self.tasks_per_line + 1
        if 2 * types > self.width:
            raise ValueError(f"width: {types} station columns need width >= {2 * types}")
        span = 2 * self.stations_per_type - 1 + _row_shift(self.width, types)
        if span > self.height:
            raise ValueError(
                f"stations_per_type: {self.stations_per_type} stations a column need "
                f"height >= {span}"
            )
        if self.resupply_points > self.height:
            raise ValueError("resupply_points: more than the first column holds")
        return self


PRESETS: dict[str, dict[str, object]] = {
    "paper": {},
    "small": dict(
        agents=2,
        width=7,
        height=5,
        lines=3,
        tasks_per_line=2,
        batches=1,
        stations_per_type=2,
        resupply_points=1,
        release_interval=0,
    ),
}


def config_for(preset: Preset, **overrides: object) -> GeneratorConfig:
    """The preset's defaults with ``overrides`` (None values ignored), validated."""
    values = {**PRESETS[preset], **{k: v for k, v in overrides.items() if v is not None}}
    if values.get("map") is not None:  # the floor's size is the map's
        gm = resolve_map(str(values["map"]))
        for key, size in (("width", gm.width), ("height", gm.height)):
            if overrides.get(key) not in (None, size):
                raise InputError(f"the map {gm.name} is {gm.width} x {gm.height}", key)
            values[key] = size
    return GeneratorConfig(preset=preset, **values)  # type: ignore[arg-type]


def _map_layout(cfg: GeneratorConfig) -> tuple[list[Station], list[Cell], set[Cell], GridMap]:
    """Stations and resupply points on ``cfg.map`` (its file, else the placement rule)."""
    assert cfg.map is not None
    gm = resolve_map(cfg.map)
    if (gm.width, gm.height) != (cfg.width, cfg.height):
        raise InputError(f"the map {gm.name} is {gm.width} x {gm.height}", "width")
    check_connected(gm)
    types = cfg.tasks_per_line + 1
    if cfg.stations_file is None:
        placed, resupply = place_stations(gm, types, cfg.stations_per_type), list[Cell]()
    else:
        placed, resupply = read_station_file(cfg.stations_file, gm)
        missing = sorted(set(range(types)) - {t for _, t in placed})
        extra = sorted({t for _, t in placed} - set(range(types)))
        if missing or extra:
            raise InputError(
                f"need stations of types 0..{types - 1}: missing {missing}, unknown {extra}",
                field="stations",
            )
    placed = sorted(placed, key=lambda ct: ct[1])  # ids grouped by type, file order within
    stations = [Station(id=i, type=t, cell=c) for i, (c, t) in enumerate(placed)]
    if not resupply:
        resupply = place_resupply(gm, cfg.resupply_points, {s.cell for s in stations})

    probe = _probe(cfg, stations, set(gm.blocked))
    try:
        _check_cells(probe)
        _check_reachability(probe)
    except InputError as exc:
        raise InputError(f"{gm.name}: {exc}", field=exc.field) from None
    return stations, resupply, set(gm.blocked), gm


def _stations_source(cfg: GeneratorConfig) -> dict[str, str]:
    if cfg.stations_file is None:
        return {"rule": "instances.maps.place_stations"}
    raw = Path(cfg.stations_file).read_bytes()
    return {"file": Path(cfg.stations_file).name, "sha256": hashlib.sha256(raw).hexdigest()}


def _uniform(rng: np.random.Generator, lohi: tuple[int, int]) -> int:
    return int(rng.integers(lohi[0], lohi[1] + 1))


def _column_gap(width: int, types: int) -> int:
    return max(2, (width - 1) // types)


def _row_shift(width: int, types: int) -> int:
    """1 when station columns are only 2 apart: odd types then sit one row lower, so stations of
    consecutive types never share an access cell (which would make their distance 0)."""
    return 1 if types > 1 and _column_gap(width, types) == 2 else 0


def _layout(
    cfg: GeneratorConfig, rng: np.random.Generator
) -> tuple[list[Station], list[tuple[int, int]], set[tuple[int, int]]]:
    """Station columns by type, spread evenly; stations every other row so columns stay
    passable; column 0 is left for the resupply points."""
    types = cfg.tasks_per_line + 1
    gap = _column_gap(cfg.width, types)
    shift = _row_shift(cfg.width, types)
    offset = (cfg.width - 2 - (types - 1) * gap) // 2
    xs = [1 + offset + t * gap for t in range(types)]
    first_y = (cfg.height - (2 * cfg.stations_per_type - 1 + shift)) // 2
    stations = [
        Station(
            id=t * cfg.stations_per_type + i,
            type=t,
            cell=(xs[t], first_y + 2 * i + shift * (t % 2)),
        )
        for t in range(types)
        for i in range(cfg.stations_per_type)
    ]
    occupied = {s.cell for s in stations}
    col0 = [(0, y) for y in range(cfg.height)]
    picks: list[float] | np.ndarray = (
        np.linspace(0, cfg.height - 1, cfg.resupply_points + 2)[1:-1] if cfg.resupply_points else []
    )
    resupply = [col0[round(y)] for y in picks]
    blocked: set[tuple[int, int]] = set()
    cand = [
        (x, y)
        for y in range(cfg.height)
        for x in range(cfg.width)
        if (x, y) not in occupied and (x, y) not in resupply
    ]
    for i in rng.permutation(len(cand)):
        if len(blocked) >= cfg.blocked:
            break
        trial = blocked | {cand[i]}
        if _connected(cfg, stations, trial):
            blocked = trial
    if len(blocked) < cfg.blocked:
        raise ValueError(
            f"blocked: cannot place {cfg.blocked} blocked cells and keep the floor connected"
        )
    return stations, resupply, blocked


def _probe(cfg: GeneratorConfig, stations: list[Station], blocked: set[Cell]) -> Instance:
    """The floor alone (no fleet, no tasks), to check its reachability."""
    return Instance(
        name="probe",
        width=cfg.width,
        height=cfg.height,
        blocked=frozenset(blocked),
        stations=tuple(stations),
        resupply=(),
        agents=(),
        batches=(),
        lines=(),
        tasks=(),
    )


def _connected(cfg: GeneratorConfig, stations: list[Station], blocked: set[Cell]) -> bool:
    try:
        _check_reachability(_probe(cfg, stations, blocked))
    except ValueError:
        return False
    return True


def _tasks(
    cfg: GeneratorConfig, rng: np.random.Generator, stations: list[Station]
) -> tuple[list[Batch], list[Line], list[Task]]:
    by_type = [[s.id for s in stations if s.type == t] for t in range(cfg.tasks_per_line + 1)]
    per_batch = np.array_split(np.arange(cfg.lines), cfg.batches)
    batches: list[Batch] = []
    lines: list[Line] = []
    tasks: list[Task] = []
    for b, line_ids in enumerate(per_batch):
        release = b * cfg.release_interval
        batches.append(Batch(id=b, release=release, lines=tuple(int(i) for i in line_ids)))
        for line_id in line_ids:
            route = [int(rng.choice(ids)) for ids in by_type]
            ids = []
            for s in range(1, cfg.tasks_per_line + 1):
                m = len(tasks)
                ids.append(m)
                tasks.append(
                    Task(
                        id=m,
                        line=int(line_id),
                        batch=b,
                        mu=s,
                        pickup=route[s - 1],
                        delivery=route[s],
                        t_p=_uniform(rng, cfg.t_p),
                        d_plus=_uniform(rng, cfg.d_plus),
                        d_minus=_uniform(rng, cfg.d_minus),
                        deadline=0,
                        tau=_uniform(rng, cfg.tau),
                        upstream=m - 1 if s > 1 else None,
                        downstream=m + 1 if s < cfg.tasks_per_line else None,
                    )
                )
            lines.append(Line(id=int(line_id), batch=b, tasks=tuple(ids)))
    return batches, lines, tasks


def _fleet(
    cfg: GeneratorConfig, rng: np.random.Generator, n: int, free: list[tuple[int, int]]
) -> tuple[Agent, ...]:
    """The first ``n`` AGVs of one seeded sequence (nested in K); cells wrap when K > free cells."""
    order = rng.permutation(len(free))
    stocks = rng.integers(cfg.initial_stock[0], cfg.initial_stock[1] + 1, size=max(n, 1000))
    return tuple(
        Agent(
            id=k, start=free[int(order[k % len(free)])], stock=int(stocks[k]), capacity=cfg.capacity
        )
        for k in range(n)
    )


def generate(cfg: GeneratorConfig) -> Instance:
    """Build the instance of ``cfg`` (deterministic in ``cfg.seed``)."""
    from dataclasses import replace

    # exclude_none: rectangle instances keep the meta they had before maps existed
    meta: dict[str, object] = {"generator": cfg.model_dump(mode="json", exclude_none=True)}
    if cfg.map is None:
        stations, resupply, blocked = _layout(cfg, stream(cfg.seed, Domain.LAYOUT))
        name = f"{cfg.preset}-s{cfg.seed}-k{cfg.agents}"
    else:
        stations, resupply, blocked, gm = _map_layout(cfg)
        name = f"{gm.name}-s{cfg.seed}-k{cfg.agents}"
        meta["map"] = {"name": gm.name, "sha256": gm.sha256, "stations": _stations_source(cfg)}
    batches, lines, tasks = _tasks(cfg, stream(cfg.seed, Domain.TASKS), stations)
    occupied = {s.cell for s in stations} | blocked
    free = [
        (x, y)
        for y in range(cfg.height)
        for x in range(cfg.width)
        if (x, y) not in occupied and (x, y) not in resupply
    ]

    def build(agents: tuple[Agent, ...], tasks: tuple[Task, ...]) -> Instance:
        return Instance(
            name=name,
            width=cfg.width,
            height=cfg.height,
            blocked=frozenset(blocked),
            stations=tuple(stations),
            resupply=tuple(resupply),
            agents=agents,
            batches=tuple(batches),
            lines=tuple(lines),
            tasks=tasks,
            refill_time=cfg.refill_time,
            meta=meta,
        )

    ref_fleet = _fleet(cfg, stream(cfg.seed, Domain.FLEET), cfg.deadline_ref_agents, free)
    ref = build(ref_fleet, tuple(replace(t, deadline=10**9) for t in tasks))
    sched = evaluate(ref, greedy_plan(ref))
    rel = ref.release
    slack = cfg.deadline_slack
    dated = tuple(
        replace(
            t, deadline=rel[t.id] + math.ceil(slack * (sched.times[t.id].delivered - rel[t.id]))
        )
        for t in tasks
    )
    return build(_fleet(cfg, stream(cfg.seed, Domain.FLEET), cfg.agents, free), dated).checked()
