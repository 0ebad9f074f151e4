"""The Bilge & Ulusoy (1995) machines-and-AGVs benchmark as agvbench instances.

Source data (``bu.json``, see ``../shared/bu/README.md``): ten job sets (jobs as ordered
``[machine 1..4, processing time]`` lists) and four layouts (``travel[a][b]``, index 0 the
load/unload station L/U, 1..4 the machines; asymmetric). Instance ``EX<job set><layout>``.

The mapping onto this project's semantics (docs/model.md, "Matrix floors and final
operations"):

- stations: 0 = L/U (type 0), 1..4 = machines M1..M4 (type = machine number); the floor is
  the layout's matrix; two AGVs, both starting at L/U; no payload (stock, ``d_plus``,
  ``d_minus`` 0);
- job j is line j; its operation i needs one trip, task i of the line, from where the job is
  (L/U for i = 0, else the machine of operation i - 1) to the machine of operation i. The
  task's ``t_p`` is the processing of operation i - 1 at its pickup (0 at L/U), and the last
  task's ``t_final`` is the last operation's processing at its delivery machine: the
  makespan ends with it, and there is no trip back to L/U;
- deadlines: one value no schedule the evaluator can time exceeds (all processing plus two
  longest legs per trip: a schedule timed as early as possible has no moment without a
  running job or a moving AGV), ``tau`` 0, so the tardiness limit never binds.

t/p < 0.25 variants (``tp_variants`` of bu.json): suffix 0 doubles, suffix 1 triples every
processing time, and both halve every travel time.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from typing import Any

from instances.errors import InputError
from instances.io import dumps, instance_to_json, write_atomic
from instances.model import Agent, Batch, Instance, Line, Station, Task

N_MACHINES = 4
N_AGVS = 2
MATRIX_CELL = (-1, -1)
# the variants bu.json's tp_variants names (suffix per job set for layout 4; layouts 1-3
# carry suffix 0 for every job set); job sets 3, 6 and 10 on layout 4 are not known
VARIANTS_LAYOUT4: dict[int, tuple[int, ...]] = {
    1: (0,),
    2: (1,),
    4: (1,),
    5: (1,),
    7: (0, 1),
    8: (0,),
    9: (0,),
}
FACTOR = {0: 2, 1: 3}  # processing multiplier of each suffix (travel is halved for both)


@dataclass(frozen=True)
class Spec:
    """One instance to build: job set, layout, and the t/p suffix (None: the original)."""

    job_set: int
    layout: int
    suffix: int | None = None

    @property
    def name(self) -> str:
        tail = "" if self.suffix is None else str(self.suffix)
        return f"EX{self.job_set}{self.layout}{tail}"


def specs() -> Iterator[Spec]:
    """The 40 originals (EX11 ... EX104), then the t/p variants bu.json defines."""
    for js in range(1, 11):
        for lay in range(1, 5):
            yield Spec(js, lay)
    for js in range(1, 11):
        for lay in range(1, 4):
            yield Spec(js, lay, 0)
        for suf in VARIANTS_LAYOUT4.get(js, ()):
            yield Spec(js, 4, suf)


def _int(v: Any, where: str, lo: int = 0) -> int:
    if isinstance(v, bool) or not isinstance(v, int):
        raise InputError(f"must be an integer, got {v!r}"[:120], field=where)
    if v < lo:
        raise InputError(f"must be >= {lo}, got {v}", field=where)
    return v


def _obj(d: Any, key: str, where: str) -> Any:
    if not isinstance(d, Mapping) or key not in d:
        raise InputError("missing field", field=f"{where}.{key}" if where else key)
    return d[key]


def parse_jobs(data: Any, js: int) -> list[list[tuple[int, int]]]:
    """Job set ``js``: each job a non-empty list of (machine 1..4, processing >= 1), checked."""
    where = f'job_sets["{js}"].jobs'
    jobs = _obj(_obj(data, "job_sets", ""), str(js), "job_sets")
    raw = _obj(jobs, "jobs", f'job_sets["{js}"]')
    if not isinstance(raw, list) or not raw:
        raise InputError("must be a non-empty list of jobs", field=where)
    out: list[list[tuple[int, int]]] = []
    for j, job in enumerate(raw):
        if not isinstance(job, list) or not job:
            raise InputError(
                "a job must be a non-empty list of [machine, time]", field=f"{where}[{j}]"
            )
        ops: list[tuple[int, int]] = []
        for i, op in enumerate(job):
            w = f"{where}[{j}][{i}]"
            if not isinstance(op, list) or len(op) != 2:
                raise InputError("an operation must be [machine, processing time]", field=w)
            mach = _int(op[0], f"{w}[0]", 1)
            if mach > N_MACHINES:
                raise InputError(
                    f"machine {mach} does not exist (machines 1..{N_MACHINES})", field=f"{w}[0]"
                )
            if ops and ops[-1][0] == mach:
                raise InputError("the same machine twice in a row needs no trip", field=f"{w}[0]")
            ops.append((mach, _int(op[1], f"{w}[1]", 1)))
        out.append(ops)
    return out


def parse_travel(data: Any, layout: int) -> list[list[int]]:
    """Layout ``layout``: a square (1 + machines) matrix of travel times >= 0, zero diagonal."""
    where = f'layouts["{layout}"].travel'
    lay = _obj(_obj(data, "layouts", ""), str(layout), "layouts")
    travel = _obj(lay, "travel", f'layouts["{layout}"]')
    n = N_MACHINES + 1
    if not isinstance(travel, list) or len(travel) != n:
        got = len(travel) if isinstance(travel, list) else type(travel).__name__
        raise InputError(
            f"must have {n} rows (L/U and {N_MACHINES} machines), got {got}", field=where
        )
    out = []
    for a, row in enumerate(travel):
        if not isinstance(row, list) or len(row) != n:
            got = len(row) if isinstance(row, list) else type(row).__name__
            raise InputError(
                f"the matrix must be square ({n} x {n}); this row has {got}", field=f"{where}[{a}]"
            )
        vals = [_int(v, f"{where}[{a}][{b}]") for b, v in enumerate(row)]
        if vals[a] != 0:
            raise InputError(
                f"a location's own entry must be 0, got {vals[a]}", field=f"{where}[{a}][{a}]"
            )
        out.append(vals)
    return out


def build(data: Any, spec: Spec) -> Instance:
    """The instance of ``spec`` from bu.json data (checked; errors name the bu.json field)."""
    jobs = parse_jobs(data, spec.job_set)
    travel = parse_travel(data, spec.layout)
    if spec.suffix is not None:
        f = FACTOR[spec.suffix]
        jobs = [[(m, p * f) for m, p in job] for job in jobs]
        odd = [(a, b) for a, r in enumerate(travel) for b, v in enumerate(r) if v % 2]
        if odd:
            a, b = odd[0]
            where = f'layouts["{spec.layout}"].travel[{a}][{b}]'
            raise InputError("is odd: the t/p variants halve every travel time", field=where)
        travel = [[v // 2 for v in r] for r in travel]
    longest = max(max(r) for r in travel)
    n_trips = sum(len(j) for j in jobs)
    deadline = sum(p for j in jobs for _, p in j) + 2 * longest * n_trips
    tasks: list[Task] = []
    lines: list[Line] = []
    for li, job in enumerate(jobs):
        ids = list(range(len(tasks), len(tasks) + len(job)))
        for i, (mach, proc) in enumerate(job):
            last = i == len(job) - 1
            tasks.append(
                Task(
                    id=ids[i],
                    line=li,
                    batch=0,
                    mu=i + 1,
                    pickup=0 if i == 0 else job[i - 1][0],
                    delivery=mach,
                    t_p=0 if i == 0 else job[i - 1][1],
                    d_plus=0,
                    d_minus=0,
                    deadline=deadline,
                    tau=0,
                    upstream=ids[i - 1] if i else None,
                    downstream=None if last else ids[i + 1],
                    t_final=proc if last else 0,
                )
            )
        lines.append(Line(id=li, batch=0, tasks=tuple(ids)))
    return Instance.create(
        name=spec.name,
        width=0,
        height=0,
        blocked=frozenset(),
        stations=tuple(Station(id=s, type=s, cell=MATRIX_CELL) for s in range(N_MACHINES + 1)),
        resupply=(),
        agents=tuple(
            Agent(id=k, start=MATRIX_CELL, stock=0, capacity=1, start_station=0)
            for k in range(N_AGVS)
        ),
        batches=(Batch(id=0, release=0, lines=tuple(range(len(lines)))),),
        lines=tuple(lines),
        tasks=tuple(tasks),
        travel=tuple(tuple(r) for r in travel),
        meta={
            "source": "Bilge & Ulusoy (1995), Operations Research 43(6):1058-1070",
            "job_set": spec.job_set,
            "layout": spec.layout,
            "tp_variant": spec.suffix,
            "nodes": ["LU", "M1", "M2", "M3", "M4"],
        },
    )


SET_COMMAND = "agvbench import bilge-ulusoy ../shared/bu/bu.json -o instances/sets/bu"


def _sources(data: Any) -> dict[str, Any]:
    """Where bu.json says each job set and layout was read from (as given there)."""
    out: dict[str, Any] = {}
    for key in ("job_sets", "layouts"):
        part = data.get(key, {}) if isinstance(data, Mapping) else {}
        out[key] = {
            k: {f: v[f] for f in ("source", "cross_checks") if f in v}
            for k, v in part.items()
            if isinstance(v, Mapping)
        }
    return out


def set_manifest(data: Any, rows: list[dict[str, Any]]) -> dict[str, Any]:
    """The manifest of the imported set: the data's source and one row per file."""
    ref = data.get("reference") if isinstance(data, Mapping) else None
    tp = data.get("tp_variants", {}) if isinstance(data, Mapping) else {}
    return {
        "format": "agvbench-set-manifest",
        "version": 1,
        "set": "bu",
        "description": (
            "Bilge & Ulusoy (1995) machines-and-AGVs benchmark: 10 job sets x 4 layouts "
            "(EX11 ... EX104), 2 AGVs at L/U, no return trip, makespan = end of the last "
            "operation; then the t/p < 0.25 variants bu.json defines (suffix 0: processing "
            "x2, suffix 1: x3, travel /2). Mapping: instances/bilge_ulusoy.py."
        ),
        "command": SET_COMMAND,
        "source": {
            "reference": ref,
            "doi": "10.1287/opre.43.6.1058",
            "data": _sources(data),
            "tp_variants": tp.get("definition") if isinstance(tp, Mapping) else None,
            "tp_variants_not_written": "job sets 3, 6 and 10 on layout 4: bu.json does not "
            "know which suffix they use",
        },
        "files": rows,
    }


def write_set(data: Any, out: Any) -> list[dict[str, Any]]:
    """Write every instance of :func:`specs` and the manifest into folder ``out``."""
    import hashlib
    from pathlib import Path

    folder = Path(out)
    insts = [build(data, s) for s in specs()]  # all checked before anything is written
    rows = []
    for spec, inst in zip(specs(), insts, strict=True):
        text = instance_to_json(inst)
        write_atomic(folder / f"{spec.name}.json", text)
        rows.append(
            {
                "file": f"{spec.name}.json",
                "agents": inst.n_agents,
                "tasks": inst.n_tasks,
                "job_set": spec.job_set,
                "layout": spec.layout,
                "tp_variant": spec.suffix,
                "sha256": hashlib.sha256(text.encode("utf-8")).hexdigest(),
            }
        )
    write_atomic(folder / "manifest.json", dumps(set_manifest(data, rows)))
    return rows
