"""Instance and plan files: versioned, human-readable JSON with deterministic bytes.

Instance file (``"format": "agvbench-instance", "version": 1``): the floor as ASCII rows
(``.`` free, ``#`` blocked, ``R`` resupply point, a digit = a station of that type, ``S`` a
station of type >= 10), plus the explicit station and resupply lists (their order fixes the
node indices), the fleet, and batches -> lines -> tasks. A task's line, batch, upstream and
downstream come from where it sits in that nesting.

Plan file (``"format": "agvbench-plan", "version": 1``): per-AGV task sequences, optional
resupply visits and station orders, optional per-task times of a schedule.

Every problem with a file becomes :class:`InputError` with ``field`` the dotted path in the
file (``batches[0].lines[2].tasks[1].t_p``) and ``source`` the file name.
"""

from __future__ import annotations

import json
import math
import os
import re
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from instances.errors import InputError
from instances.evaluate import check_plan
from instances.limits import (
    INSTANCE_LIMITS,
    PLAN_LIMIT,
    check_input_file,
    check_numbers,
    unique_keys,
)
from instances.model import Agent, Batch, Instance, Line, Station, Task
from instances.plan import Plan, Schedule, TaskTimes
from instances.schema import (
    INSTANCE_FORMAT,
    MAX_TASKS,
    PLAN_FORMAT,
    VERSION,
    VERSIONS,
    InstanceFile,
    PlanFile,
    TaskIn,
)

# the one atomic writer (fsynced, the user's umask, cleaned up on every exit path), re-exported
# for the callers that write instances and plans through this module
from instances.writers import write_atomic as write_atomic

PathLike = str | os.PathLike[str]
FREE, BLOCKED, RESUPPLY, BIG_TYPE = ".", "#", "R", "S"
LAYOUT_CHARS = frozenset(".#R0123456789S")


# ====================================================================== JSON plumbing
def dumps(obj: Any, width: int = 110, split: frozenset[str] = frozenset({"layout"})) -> str:
    """Deterministic JSON: records and containers that fit in ``width`` stay on one line.

    Keys listed in ``split`` always put one item per line (the ASCII layout reads as a block).
    """
    return _dump(obj, 0, width, split, force=False) + "\n"


def _dump(obj: Any, indent: int, width: int, split: frozenset[str], force: bool) -> str:
    flat = json.dumps(obj, ensure_ascii=False, allow_nan=False, separators=(", ", ": "))
    fits = indent + len(flat) <= width or _is_record(obj)
    if not isinstance(obj, dict | list) or not obj or (not force and fits):
        return flat
    pad = " " * (indent + 2)
    if isinstance(obj, list):
        body = ",\n".join(pad + _dump(v, indent + 2, width, split, False) for v in obj)
        return "[\n" + body + "\n" + " " * indent + "]"
    items = []
    for k, v in obj.items():
        key = json.dumps(str(k), ensure_ascii=False)
        items.append(f"{pad}{key}: " + _dump(v, indent + 2, width, split, str(k) in split))
    return "{\n" + ",\n".join(items) + "\n" + " " * indent + "}"


def _is_record(obj: Any) -> bool:
    """A list of scalars, or a dict of scalars / lists of scalars (one task, agent, station):
    kept on one line whatever its length."""
    if isinstance(obj, list):
        return all(not isinstance(x, dict | list) for x in obj)
    return isinstance(obj, dict) and all(
        not isinstance(v, dict)
        and not (isinstance(v, list) and any(isinstance(x, dict | list) for x in v))
        for v in obj.values()
    )


def _reject_constant(name: str) -> Any:
    raise ValueError(f"{name} is not a number JSON allows")


def read_json(path: PathLike) -> Any:
    """Parse a JSON file; any failure (missing, not UTF-8, not JSON, NaN) is an InputError."""
    src = str(path)
    check_input_file(path)
    try:
        text = Path(path).read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError("no such file", source=src) from None
    except IsADirectoryError:
        raise InputError("is a directory, not a file", source=src) from None
    except UnicodeDecodeError as e:
        raise InputError(f"not UTF-8 text ({e.reason} at byte {e.start})", source=src) from None
    except OSError as e:
        raise InputError(e.strerror or str(e), source=src) from None
    try:
        return json.loads(text, parse_constant=_reject_constant, object_pairs_hook=unique_keys)
    except json.JSONDecodeError as e:
        raise InputError(
            f"not JSON: {e.msg} at line {e.lineno} column {e.colno}", source=src
        ) from None
    except (ValueError, RecursionError) as e:
        raise InputError(f"not valid JSON: {e}", source=src) from None


def _loc(loc: tuple[int | str, ...]) -> str:
    return "".join(f"[{p}]" if isinstance(p, int) else f".{p}" for p in loc).lstrip(".")


def _from_pydantic(exc: ValidationError, source: str | None) -> InputError:
    e = exc.errors(include_url=False)[0]
    msg = str(e["msg"])
    if e["type"] == "missing":
        msg = "missing field"
    elif e["type"] == "extra_forbidden":
        msg = "unknown field"
    elif e["type"] in ("greater_than_equal", "less_than_equal") and "ctx" in e:
        op, bound = (">=", e["ctx"].get("ge")) if "ge" in e["ctx"] else ("<=", e["ctx"].get("le"))
        msg = f"must be {op} {bound}, got {e.get('input')!r}"
    elif e["type"] in ("int_type", "int_from_float", "int_parsing") or "valid integer" in msg:
        msg = f"must be an integer, got {e.get('input')!r}"[:160]
    return InputError(msg, field=_loc(tuple(e["loc"])) or None, source=source)


def _check_header(d: Any, fmt: str, source: str | None) -> None:
    if not isinstance(d, dict):
        raise InputError(f"top level must be a JSON object, got {type(d).__name__}", source=source)
    if d.get("format") != fmt:
        got = d.get("format", "<missing>")
        raise InputError(f"expected {fmt!r}, got {got!r}", field="format", source=source)
    if d.get("version") not in VERSIONS or isinstance(d.get("version"), bool):
        got = d.get("version", "<missing>")
        raise InputError(
            f"unsupported version {got!r} (this build reads {', '.join(map(str, VERSIONS))})",
            field="version",
            source=source,
        )


# ====================================================================== instances
def _layout_rows(inst: Instance) -> list[str]:
    rows = [[FREE] * inst.width for _ in range(inst.height)]
    for x, y in inst.blocked:
        rows[y][x] = BLOCKED
    for x, y in inst.resupply:
        rows[y][x] = RESUPPLY
    for s in inst.stations:
        rows[s.cell[1]][s.cell[0]] = str(s.type) if s.type < 10 else BIG_TYPE
    return ["".join(r) for r in rows]


def _task_out(t: Task) -> dict[str, int]:
    out = {
        "id": t.id,
        "mu": t.mu,
        "pickup": t.pickup,
        "delivery": t.delivery,
        "t_p": t.t_p,
        "d_plus": t.d_plus,
        "d_minus": t.d_minus,
        "deadline": t.deadline,
        "tau": t.tau,
    }
    if t.t_final:
        out["t_final"] = t.t_final
    return out


def _needs_v2(inst: Instance) -> bool:
    """Whether ``inst`` uses a version-2 feature (a file without any is written as v1)."""
    return inst.is_matrix or inst.has_final


def instance_to_dict(inst: Instance) -> dict[str, Any]:
    """The file contents of ``inst`` as plain JSON data (fixed key order)."""
    lines = {ln.id: ln for ln in inst.lines}
    batches = [
        {
            "id": b.id,
            "release": b.release,
            "lines": [
                {"id": li, "tasks": [_task_out(inst.tasks[m]) for m in lines[li].tasks]}
                for li in b.lines
            ],
        }
        for b in inst.batches
    ]
    head: dict[str, Any] = {
        "format": INSTANCE_FORMAT,
        "version": VERSION if _needs_v2(inst) else 1,
        "name": inst.name,
    }
    if inst.travel is not None:
        floor: dict[str, Any] = {
            "travel": [list(r) for r in inst.travel],
            "stations": [{"id": s.id, "type": s.type} for s in inst.stations],
            "resupply": [],
            "agents": [
                {
                    "id": a.id,
                    "start_station": a.start_station,
                    "stock": a.stock,
                    "capacity": a.capacity,
                }
                for a in inst.agents
            ],
        }
    else:
        floor = {
            "width": inst.width,
            "height": inst.height,
            "layout": _layout_rows(inst),
            "stations": [{"id": s.id, "type": s.type, "cell": list(s.cell)} for s in inst.stations],
            "resupply": [list(c) for c in inst.resupply],
            "agents": [
                {"id": a.id, "start": list(a.start), "stock": a.stock, "capacity": a.capacity}
                for a in inst.agents
            ],
        }
    return {
        **head,
        **floor,
        "batches": batches,
        "params": {"refill_time": inst.refill_time},
        "meta": _sorted(inst.meta),
    }


def _sorted(obj: Any) -> Any:
    if isinstance(obj, dict):
        return {str(k): _sorted(obj[k]) for k in sorted(obj, key=str)}
    if isinstance(obj, list | tuple):
        return [_sorted(v) for v in obj]
    if isinstance(obj, float) and not math.isfinite(obj):
        return str(obj)
    return obj


def _parse_layout(f: InstanceFile) -> tuple[set[tuple[int, int]], dict[tuple[int, int], str]]:
    """Blocked cells and the marked (R / station) cells of the ASCII layout, checked."""
    for name in ("width", "height", "layout"):
        if getattr(f, name) is None:
            raise InputError("missing field (a grid floor needs it; or give travel)", field=name)
    for i, s in enumerate(f.stations):
        if s.cell is None:
            raise InputError("missing field", field=f"stations[{i}].cell")
    for i, a in enumerate(f.agents):
        if a.start is None:
            raise InputError("missing field", field=f"agents[{i}].start")
        if a.start_station is not None:
            raise InputError("only a matrix floor has start stations", field=f"agents[{i}]")
    assert f.layout is not None and f.width is not None and f.height is not None
    if len(f.layout) != f.height:
        raise InputError(f"has {len(f.layout)} rows but height is {f.height}", field="layout")
    blocked: set[tuple[int, int]] = set()
    marks: dict[tuple[int, int], str] = {}
    for y, row in enumerate(f.layout):
        if len(row) != f.width:
            raise InputError(
                f"row has {len(row)} cells but width is {f.width}", field=f"layout[{y}]"
            )
        for x, ch in enumerate(row):
            if ch not in LAYOUT_CHARS:
                raise InputError(f"unknown cell character {ch!r} at x={x}", field=f"layout[{y}]")
            if ch == BLOCKED:
                blocked.add((x, y))
            elif ch != FREE:
                marks[(x, y)] = ch
    return blocked, marks


def _check_layout_agrees(f: InstanceFile, marks: dict[tuple[int, int], str]) -> None:
    """The station and resupply lists must say exactly what the ASCII layout shows."""
    assert f.width is not None and f.height is not None
    listed: dict[tuple[int, int], tuple[str, str]] = {}
    for i, s in enumerate(f.stations):
        assert s.cell is not None
        want = str(s.type) if s.type < 10 else BIG_TYPE
        listed[(s.cell[0], s.cell[1])] = (want, f"stations[{i}].cell")
    for i, c in enumerate(f.resupply):
        cell = (c[0], c[1])
        if cell in listed:
            raise InputError(f"{list(cell)} is also {listed[cell][1]}", field=f"resupply[{i}]")
        listed[cell] = (RESUPPLY, f"resupply[{i}]")
    for cell, (want, where) in listed.items():
        got = marks.get(cell, FREE if cell[0] < f.width and cell[1] < f.height else None)
        if got is None:
            raise InputError(
                f"{list(cell)} is outside the {f.width} x {f.height} grid", field=where
            )
        if got != want:
            raise InputError(
                f"layout shows {got!r} at {list(cell)} but the list says {want!r}", field=where
            )
    for cell, ch in marks.items():
        if cell not in listed:
            raise InputError(
                f"{ch!r} at x={cell[0]} is in no station/resupply list", field=f"layout[{cell[1]}]"
            )


def _build_tasks(f: InstanceFile) -> tuple[list[Batch], list[Line], list[Task], dict[int, str]]:
    """Flatten batches -> lines -> tasks; chain links come from the nesting."""
    by_id: dict[int, Task] = {}
    paths: dict[int, str] = {}
    lines: dict[int, Line] = {}
    batches: list[Batch] = []
    for b_i, b in enumerate(f.batches):
        for l_i, ln in enumerate(b.lines):
            lpath = f"batches[{b_i}].lines[{l_i}]"
            if ln.id in lines:
                raise InputError(f"line id {ln.id} is used twice", field=f"{lpath}.id")
            ids = [t.id for t in ln.tasks]
            for pos, t in enumerate(ln.tasks):
                path = f"{lpath}.tasks[{pos}]"
                if t.id in by_id:
                    raise InputError(f"task id {t.id} is used twice", field=f"{path}.id")
                if t.mu != pos + 1:
                    raise InputError(
                        f"must be {pos + 1} (its stage in the line), got {t.mu}", field=f"{path}.mu"
                    )
                by_id[t.id] = _task(t, ln.id, b.id, ids, pos)
                paths[t.id] = path
            lines[ln.id] = Line(id=ln.id, batch=b.id, tasks=tuple(ids))
        batches.append(Batch(id=b.id, release=b.release, lines=tuple(ln.id for ln in b.lines)))
    for name, ids_seen in (("task", by_id), ("line", lines)):
        missing = sorted(set(range(len(ids_seen))) - set(ids_seen))
        if missing:
            raise InputError(
                f"{name} ids must be 0..{len(ids_seen) - 1}; {missing[0]} is missing",
                field="batches",
            )
    return (
        batches,
        [lines[i] for i in range(len(lines))],
        [by_id[i] for i in range(len(by_id))],
        paths,
    )


def _task(t: TaskIn, line: int, batch: int, ids: list[int], pos: int) -> Task:
    return Task(
        id=t.id,
        line=line,
        batch=batch,
        mu=t.mu,
        pickup=t.pickup,
        delivery=t.delivery,
        t_p=t.t_p,
        d_plus=t.d_plus,
        d_minus=t.d_minus,
        deadline=t.deadline,
        tau=t.tau,
        upstream=ids[pos - 1] if pos > 0 else None,
        downstream=ids[pos + 1] if pos + 1 < len(ids) else None,
        t_final=t.t_final,
    )


_TASK_FIELD = re.compile(r"^tasks\[(\d+)\]")


def _check_task_count(d: dict[str, Any], source: str | None) -> None:
    """Refuse an instance of more than ``MAX_TASKS`` tasks before validating it (a cheap
    count: pydantic alone would take a minute on a few hundred thousand tasks)."""
    batches = d.get("batches")
    lines = [  # only the well-formed parts count here; validation names the others
        ln
        for b in (batches if isinstance(batches, list) else [])
        if isinstance(b, dict) and isinstance(b.get("lines"), list)
        for ln in b["lines"]
    ]
    n = sum(
        len(ln["tasks"])
        for ln in lines
        if isinstance(ln, dict) and isinstance(ln.get("tasks"), list)
    )
    if n > MAX_TASKS:
        raise InputError(
            f"{n} tasks exceed the limit of {MAX_TASKS:,} tasks per instance",
            field="batches",
            source=source,
        )


def instance_from_dict(d: Any, source: str | None = None) -> Instance:
    """Parse and check instance file data; every problem is an InputError naming its field."""
    _check_header(d, INSTANCE_FORMAT, source)
    _check_task_count(d, source)
    check_numbers(d, INSTANCE_LIMITS, source=source)
    try:
        f = InstanceFile.model_validate(d)
    except ValidationError as e:
        raise _from_pydantic(e, source) from None
    paths: dict[int, str] = {}
    try:
        _check_v2_fields(d, f)
        floor = _matrix_floor(f) if f.travel is not None else _grid_floor(f)
        batches, lines, tasks, paths = _build_tasks(f)
        return Instance.create(
            name=f.name,
            **floor,
            batches=tuple(batches),
            lines=tuple(lines),
            tasks=tuple(tasks),
            refill_time=f.params.refill_time,
            meta=dict(f.meta),
        )
    except InputError as e:
        fld = e.field
        if fld is not None:  # checks.py names flat task indices; point into the nesting
            m = _TASK_FIELD.match(fld)
            if m and int(m.group(1)) in paths:
                fld = paths[int(m.group(1))] + fld[m.end() :]
            elif fld == "blocked":
                fld = "layout"
        raise InputError(str(e), field=fld, source=source) from None


def _check_v2_fields(d: dict[str, Any], f: InstanceFile) -> None:
    """A version-1 file may use none of the version-2 fields."""
    if f.version >= 2:
        return
    if f.travel is not None:
        raise InputError("a matrix floor needs version 2", field="travel")
    for b_i, b in enumerate(d.get("batches", [])):
        for l_i, ln in enumerate(b.get("lines", [])):
            for t_i, t in enumerate(ln.get("tasks", [])):
                if "t_final" in t:
                    where = f"batches[{b_i}].lines[{l_i}].tasks[{t_i}].t_final"
                    raise InputError("a final operation needs version 2", field=where)


def _grid_floor(f: InstanceFile) -> dict[str, Any]:
    blocked, marks = _parse_layout(f)
    _check_layout_agrees(f, marks)
    return {
        "width": f.width,
        "height": f.height,
        "blocked": frozenset(blocked),
        "stations": tuple(
            Station(id=s.id, type=s.type, cell=(s.cell[0], s.cell[1]))
            for s in f.stations
            if s.cell is not None
        ),
        "resupply": tuple((c[0], c[1]) for c in f.resupply),
        "agents": tuple(
            Agent(id=a.id, start=(a.start[0], a.start[1]), stock=a.stock, capacity=a.capacity)
            for a in f.agents
            if a.start is not None
        ),
    }


MATRIX_CELL = (-1, -1)  # the (unused) cell of a station or start on a matrix floor


def _matrix_floor(f: InstanceFile) -> dict[str, Any]:
    """A matrix floor: no grid fields, stations without cells, AGVs at start stations."""
    assert f.travel is not None
    for name in ("width", "height", "layout"):
        if getattr(f, name) is not None:
            raise InputError("a matrix floor (travel) has no grid", field=name)
    for i, s in enumerate(f.stations):
        if s.cell is not None:
            raise InputError("a matrix floor's stations have no cell", field=f"stations[{i}].cell")
    for i, a in enumerate(f.agents):
        if a.start is not None:
            raise InputError("a matrix floor's AGVs start at a station", field=f"agents[{i}].start")
        if a.start_station is None:
            raise InputError("missing field", field=f"agents[{i}].start_station")
    if f.resupply:
        raise InputError("a matrix floor has no resupply points", field="resupply")
    return {
        "width": 0,
        "height": 0,
        "blocked": frozenset(),
        "stations": tuple(Station(id=s.id, type=s.type, cell=MATRIX_CELL) for s in f.stations),
        "resupply": (),
        "agents": tuple(
            Agent(
                id=a.id,
                start=MATRIX_CELL,
                stock=a.stock,
                capacity=a.capacity,
                start_station=a.start_station if a.start_station is not None else -1,
            )
            for a in f.agents
        ),
        "travel": tuple(tuple(r) for r in f.travel),
    }


def load_instance(path: PathLike) -> Instance:
    """Read and check an instance file."""
    return instance_from_dict(read_json(path), source=str(path))


def instance_to_json(inst: Instance) -> str:
    """The exact bytes :func:`save_instance` writes (as text)."""
    return dumps(instance_to_dict(inst))


def save_instance(inst: Instance, path: PathLike) -> None:
    """Write ``inst`` atomically; the same instance always gives the same bytes."""
    write_atomic(path, instance_to_json(inst))


# ====================================================================== plans
@dataclass(frozen=True)
class PlanData:
    """Everything a plan file holds: the plan, and what was saved alongside it."""

    plan: Plan
    times: tuple[TaskTimes, ...] | None = None
    method: str | None = None
    makespan: int | None = None
    feasible: bool | None = None
    instance: str | None = None
    meta: dict[str, Any] = field(default_factory=dict)

    def schedule(self) -> Schedule | None:
        """The saved schedule (times as written; not re-evaluated), or None without times."""
        if self.times is None:
            return None
        last = max((t.delivered for t in self.times), default=0)
        mk = self.makespan if self.makespan is not None else last
        return Schedule(
            plan=self.plan,
            times=self.times,
            makespan=mk,
            feasible=bool(self.feasible) if self.feasible is not None else True,
        )


def plan_to_dict(
    plan: Plan, schedule: Schedule | None = None, meta: dict[str, Any] | None = None
) -> dict[str, Any]:
    """Plan file contents. ``meta`` may carry ``method``/``instance``; the rest stays in meta."""
    extra = dict(meta or {})
    finals = schedule is not None and any(t.final_end >= 0 for t in schedule.times)
    out: dict[str, Any] = {
        "format": PLAN_FORMAT,
        "version": VERSION if finals else 1,
        "instance": extra.pop("instance", None),
        "method": extra.pop("method", None),
        "makespan": schedule.makespan if schedule else extra.pop("makespan", None),
        "feasible": schedule.feasible if schedule else None,
        "sequences": [list(s) for s in plan.sequences],
    }
    extra.pop("makespan", None)
    out["resupply"] = (
        None if plan.resupply is None else {str(t): plan.resupply[t] for t in sorted(plan.resupply)}
    )
    out["station_orders"] = (
        None
        if plan.station_orders is None
        else {str(s): list(plan.station_orders[s]) for s in sorted(plan.station_orders)}
    )
    out["times"] = None if schedule is None else [_times_out(t) for t in schedule.times]
    out["meta"] = _sorted(extra)
    return out


def _times_out(t: TaskTimes) -> dict[str, int]:
    """A task's times; the final operation's only when it has one (v1 files stay v1)."""
    out = asdict(t)
    if t.final_start < 0 and t.final_end < 0:
        del out["final_start"], out["final_end"]
    return out


def save_plan(
    path: PathLike, plan: Plan, schedule: Schedule | None = None, meta: dict[str, Any] | None = None
) -> None:
    """Write a plan file atomically (``meta`` keys ``method``/``instance`` become fields)."""
    write_atomic(path, dumps(plan_to_dict(plan, schedule, meta), split=frozenset()))


def _int_key(key: str, where: str, source: str | None) -> int:
    if not re.fullmatch(r"[0-9]+", key):
        raise InputError(
            f"key {key!r} is not a non-negative integer id", field=where, source=source
        )
    return int(key)


def plan_from_dict(d: Any, inst: Instance, source: str | None = None) -> PlanData:
    """Parse plan file data and check it against ``inst`` (unknown tasks/AGVs rejected)."""
    _check_header(d, PLAN_FORMAT, source)
    check_numbers(d, {}, PLAN_LIMIT, source=source)
    try:
        f = PlanFile.model_validate(d)
    except ValidationError as e:
        raise _from_pydantic(e, source) from None
    resupply = (
        None
        if f.resupply is None
        else {_int_key(k, "resupply", source): v for k, v in f.resupply.items()}
    )
    orders = (
        None
        if f.station_orders is None
        else {_int_key(k, "station_orders", source): tuple(v) for k, v in f.station_orders.items()}
    )
    plan = Plan(tuple(tuple(s) for s in f.sequences), resupply=resupply, station_orders=orders)
    try:
        check_plan(inst, plan)
    except InputError as e:
        raise InputError(str(e), field=e.field, source=source) from None
    times = None if f.times is None else _times(f, plan, inst, source)
    return PlanData(
        plan=plan,
        times=times,
        method=f.method,
        makespan=f.makespan,
        feasible=f.feasible,
        instance=f.instance,
        meta=dict(f.meta),
    )


def _times(f: PlanFile, plan: Plan, inst: Instance, source: str | None) -> tuple[TaskTimes, ...]:
    assert f.times is not None
    owner = plan.agent_of()
    seen: set[int] = set()
    out = []
    for i, t in enumerate(f.times):
        where = f"times[{i}]"
        if t.task >= inst.n_tasks or t.task in seen:
            raise InputError(
                f"task {t.task} is unknown or listed twice", field=f"{where}.task", source=source
            )
        if owner.get(t.task) != t.agent:
            raise InputError(
                f"task {t.task} is in AGV {owner.get(t.task)}'s sequence, not AGV {t.agent}'s",
                field=f"{where}.agent",
                source=source,
            )
        seen.add(t.task)
        out.append(TaskTimes(**t.model_dump()))
    if len(seen) != inst.n_tasks:
        missing = sorted(set(range(inst.n_tasks)) - seen)[:5]
        raise InputError(f"no times for tasks {missing}", field="times", source=source)
    return tuple(sorted(out, key=lambda t: t.task))


def read_plan_file(path: PathLike, inst: Instance) -> PlanData:
    """Read a plan file with everything saved in it (times, method, makespan)."""
    return plan_from_dict(read_json(path), inst, source=str(path))


def load_plan(path: PathLike, inst: Instance) -> Plan:
    """Read a plan file and check it against ``inst``."""
    return read_plan_file(path, inst).plan
