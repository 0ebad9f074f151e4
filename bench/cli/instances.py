"""``agvbench generate | generate-set | validate | inspect | evaluate``: instance files."""

from __future__ import annotations

import re
from dataclasses import asdict, replace
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer
from pydantic import ValidationError

from bench.cli.common import check_output, console, emit_json, fail, one_line_errors
from bench.cli.model_options import Section, model_command
from instances import build_sets
from instances.errors import InputError
from instances.evaluate import evaluate
from instances.generate import GeneratorConfig, config_for, generate
from instances.io import (
    _layout_rows,
    instance_to_dict,
    instance_to_json,
    load_instance,
    read_plan_file,
    write_atomic,
)
from instances.limits import INSTANCE_LIMITS, MAX_NAME, check_numbers
from instances.model import Instance
from instances.plan import Schedule
from instances.schema import MAX_TASKS
from instances.validate import validate_schedule

if TYPE_CHECKING:
    from rich.table import Table

RANGE_FIELDS = ("t_p", "d_plus", "d_minus", "tau", "initial_stock")


def say(text: str) -> None:
    """A plain line on stdout: no rich markup, no wrapping of long paths."""
    print(text, flush=True)


def flag(name: str) -> str:
    return "--" + name.replace("_", "-")


def parse_range(text: str, name: str) -> tuple[int, int]:
    """``"5:10"`` -> (5, 10); ``"7"`` -> (7, 7); anything else is an InputError on the flag."""
    m = re.fullmatch(r"\s*(-?[0-9]+)\s*(?::\s*(-?[0-9]+)\s*)?", text)
    if not m:
        raise InputError(f"expected LO:HI with integers, got {text!r}", field=flag(name))
    lo = int(m.group(1))
    hi = int(m.group(2)) if m.group(2) is not None else lo
    return lo, hi


def config_error(exc: ValidationError) -> InputError:
    """A GeneratorConfig ValidationError as a one-line error naming the flag."""
    e = exc.errors(include_url=False)[0]
    msg = str(e["msg"]).removeprefix("Value error, ")
    if e["loc"]:
        name = str(e["loc"][0])
        if e["type"] in ("greater_than_equal", "less_than_equal") and "ctx" in e:
            op, b = (">=", e["ctx"].get("ge")) if "ge" in e["ctx"] else ("<=", e["ctx"].get("le"))
            msg = f"must be {op} {b}, got {e.get('input')!r}"
        return InputError(msg, field=flag(name))
    m = re.match(r"(\w+): (.*)", msg)  # model validator: "width: need ..."
    if m and m.group(1) in GeneratorConfig.model_fields:
        return InputError(m.group(2), field=flag(m.group(1)))
    return InputError(msg, field="generator")


MAX_FLAG_INT = 1_000_000_000
MAX_REF_AGENTS = 1000  # as the fleet size itself
MAX_SLACK = 1000.0  # deadline = release + slack x greedy time: past this, past MAX_TIME


def build_config(preset: str, values: dict[str, Any]) -> GeneratorConfig:
    if preset not in ("paper", "small"):
        raise InputError(f"unknown preset {preset!r} (choose paper or small)", field="--preset")
    for name in RANGE_FIELDS:
        if isinstance(values.get(name), str):
            values[name] = parse_range(values[name], name)
    for name, v in (
        (k, x) for k, x in values.items() if k != "seed"
    ):  # beyond this the generator's int64 arrays overflow
        if any(
            isinstance(x, int) and abs(x) > MAX_FLAG_INT
            for x in (v if isinstance(v, tuple) else (v,))
        ):
            raise InputError(f"must be at most {MAX_FLAG_INT:,} in size, got {v}", field=flag(name))
    try:
        cfg = config_for(preset, **values)  # type: ignore[arg-type]
    except ValidationError as e:
        raise config_error(e) from None
    if not cfg.deadline_slack <= MAX_SLACK:
        raise InputError(
            f"must be at most {MAX_SLACK:g}, got {cfg.deadline_slack}", "--deadline-slack"
        )
    if cfg.batches > cfg.lines:
        raise InputError(f"{cfg.batches} batches but {cfg.lines} lines", field="--batches")
    if cfg.deadline_ref_agents > MAX_REF_AGENTS:  # the reference run allocates per AGV
        raise InputError(f"must be at most {MAX_REF_AGENTS}", field="--deadline-ref-agents")
    if cfg.lines * cfg.tasks_per_line > MAX_TASKS:  # the loader would refuse the file
        raise InputError(
            f"{cfg.lines} lines x {cfg.tasks_per_line} tasks exceed the limit of "
            f"{MAX_TASKS:,} tasks per instance",
            field="--lines",
        )
    return cfg


def make_instance(cfg: GeneratorConfig, name: str | None = None) -> Instance:
    try:
        inst = generate(cfg)
    except InputError:
        raise
    except ValueError as e:  # e.g. "blocked: cannot place ..."
        m = re.match(r"(\w+): (.*)", str(e))
        if m and m.group(1) in GeneratorConfig.model_fields:
            raise InputError(m.group(2), field=flag(m.group(1))) from None
        raise InputError(str(e), field="generator") from None

    try:  # a file the loader would refuse is never written (deadline = slack x greedy time)
        check_numbers(instance_to_dict(inst), INSTANCE_LIMITS)
    except InputError as e:
        raise InputError(f"the generated instance: {e.field}: {e}", field="generator") from None
    return replace(inst, name=name) if name else inst


@model_command("generate", Section(GeneratorConfig, defaults=False))
def generate_cmd(
    output: Annotated[
        Path | None, typer.Option("-o", "--output", help="Write here (default: stdout).")
    ] = None,
    name: Annotated[
        str | None, typer.Option(help="Instance name (default preset-sSEED-kK, MAP-sSEED-kK).")
    ] = None,
    *,
    tree: dict[str, Any],
) -> None:
    """Generate an instance file (the same flags always give the same bytes)."""
    check_output(output, "--output", kind="agvbench-instance")
    for key in tree:  # a config file: the generator's fields, the preset and the name
        if key not in GeneratorConfig.model_fields and key != "name":
            raise InputError("unknown key (the generator's fields, name)", field=key)
    merged = {k: _from_file(v) for k, v in tree.items()}
    preset = merged.pop("preset", "paper")
    name = name if name is not None else merged.pop("name", None)
    if name is not None and not 1 <= len(name) <= MAX_NAME:  # the instance file's own limit
        raise InputError(f"must be 1 to {MAX_NAME} characters, got {len(name)}", field="--name")
    values = {k: v for k, v in merged.items() if k in GeneratorConfig.model_fields}
    inst = make_instance(build_config(preset, values), name)
    text = instance_to_json(inst)
    if output is None:
        print(text, end="")
        return
    write_atomic(output, text)
    say(
        f"wrote {output}: {inst.n_agents} AGVs, {inst.n_tasks} tasks, "
        f"{len(inst.batches)} batches, {floor_size(inst)}"
    )


def _from_file(value: Any) -> Any:
    """A config file's ``t_p = [5, 10]`` as the flag's ``"5:10"``."""
    if isinstance(value, list) and len(value) == 2 and all(isinstance(v, int) for v in value):
        return f"{value[0]}:{value[1]}"
    return value


def generate_set_cmd(
    which: Annotated[str, typer.Option("--set", help="small, medium, paper, maps or all.")] = "all",
    root: Annotated[
        Path | None, typer.Option(help="Directory of the sets (default: shipped).")
    ] = None,
    check: Annotated[
        bool, typer.Option(help="Verify files and manifests instead of writing.")
    ] = False,
) -> int:
    """Rebuild (or --check) the shipped instance sets and their manifests."""
    if which not in (*build_sets.SETS, "all"):
        fail(f"--set: unknown set {which!r} (choose {', '.join(build_sets.SETS)} or all)")
    if root is not None and check and not root.is_dir():  # nothing to check: not a failed check
        fail(f"--root: {root}: no such directory")
    names = list(build_sets.SETS) if which == "all" else [which]
    return build_sets.build_or_check(names, root or build_sets.SETS_DIR, verify=check)


def floor_size(inst: Instance) -> str:
    """``WxH``, or ``matrix floor`` for an instance with a travel matrix."""
    return "matrix floor" if inst.is_matrix else f"{inst.width}x{inst.height}"


def summary(inst: Instance) -> dict[str, Any]:
    """The facts ``inspect --json`` reports."""
    types = sorted({s.type for s in inst.stations})
    return {
        "name": inst.name,
        "agents": inst.n_agents,
        "tasks": inst.n_tasks,
        "lines": len(inst.lines),
        "batches": len(inst.batches),
        "width": inst.width,
        "height": inst.height,
        "stations": inst.n_stations,
        "station_types": len(types),
        "resupply": inst.n_resupply,
        "blocked": len(inst.blocked),
        "omega": inst.omega,
        "releases": [b.release for b in inst.batches],
        "capacity": sorted({a.capacity for a in inst.agents}),
        "initial_stock": sum(a.stock for a in inst.agents),
        "demand": sum(t.d_minus for t in inst.tasks),
        "refill_time": inst.refill_time,
        "deadline_max": max((t.deadline for t in inst.tasks), default=0),
        "generator": inst.meta.get("generator"),
        **(
            {"floor": "matrix", "final_operations": sum(t.t_final > 0 for t in inst.tasks)}
            if inst.is_matrix or inst.has_final
            else {}
        ),
    }


def floor_ascii(inst: Instance) -> list[str]:
    """Layout rows with AGV start cells shown as ``a`` (several AGVs may share one)."""
    rows = [list(r) for r in _layout_rows(inst)]
    for a in inst.agents:
        rows[a.start[1]][a.start[0]] = "a"
    return ["".join(r) for r in rows]


def inspect_cmd(
    file: Annotated[Path, typer.Argument(help="Instance file.")],
    as_json: Annotated[bool, typer.Option("--json", help="Print one JSON object.")] = False,
) -> None:
    """Show an instance: sizes, stations, fleet, batches, and the floor."""
    inst = load_instance(file)
    info = summary(inst)
    if as_json:
        emit_json(info)
        return
    from rich.table import Table

    table = Table(title=f"{inst.name} ({file})")
    table.add_column("field")
    table.add_column("value", justify="right")
    for k, v in info.items():
        if k != "generator":
            table.add_row(k, str(v))
    console.print(table)
    if inst.travel is not None:
        starts = sorted({a.start_station for a in inst.agents})
        console.print(f"travel matrix (row: from station, column: to; AGVs start at {starts}):")
        for trow in inst.travel:
            console.print("  " + " ".join(f"{v:4d}" for v in trow), markup=False, highlight=False)
        return
    console.print("floor ('.' free, '#' blocked, 'R' resupply, digit = station type, 'a' AGV):")
    for row in floor_ascii(inst):
        console.print("  " + row, markup=False, highlight=False)


def validate_cmd(
    file: Annotated[Path, typer.Argument(help="Instance file.")],
    plan: Annotated[Path | None, typer.Option(help="Also check this plan file against it.")] = None,
) -> int:
    """Check an instance file (exit 0 when valid, 2 when not); with --plan also a plan.

    The plan's saved times are checked by the independent validator when present; a plan
    without times is evaluated first. A plan with violations exits 1.
    """
    inst = load_instance(file)
    say(f"{file}: valid instance ({inst.n_agents} AGVs, {inst.n_tasks} tasks, {floor_size(inst)})")
    if plan is None:
        return 0

    data = read_plan_file(plan, inst)
    sched = data.schedule()
    source = "saved times"
    if sched is None:
        sched, source = evaluate(inst, data.plan), "evaluated times"
    problems = validate_schedule(inst, sched)
    if not problems:
        say(f"{plan}: valid plan ({source}), makespan {sched.makespan}")
        return 0
    say(f"{plan}: {len(problems)} violation(s) ({source}):")
    for p in problems:
        say(f"  {p}")
    return 1


def evaluate_cmd(
    instance: Annotated[Path, typer.Argument(help="Instance file.")],
    plan: Annotated[Path, typer.Argument(help="Plan file.")],
    as_json: Annotated[bool, typer.Option("--json", help="Print one JSON object.")] = False,
) -> int:
    """Estimated times of a plan (shortest paths, no interference): makespan, feasibility.

    Exits 1 when the plan is infeasible; a deadlocked plan has no makespan, and the cycle of
    waits is named.
    """
    inst = load_instance(instance)
    sched = evaluate(inst, read_plan_file(plan, inst).plan)
    if as_json:
        emit_json(_schedule_json(sched))
    else:
        console.print(_schedule_table(f"{plan} on {inst.name}", sched, inst.arrays.deadline))
        if len(sched.times) > 40:
            console.print(f"... {len(sched.times) - 40} more tasks (use --json for all)")
        _say_verdict(sched)
    return 0 if sched.feasible else 1


def _schedule_json(sched: Schedule) -> dict[str, Any]:
    """``evaluate --json``: a deadlocked plan has no makespan, tardiness or wait."""
    stuck = bool(sched.deadlock)
    return {
        "makespan": None if stuck else sched.makespan,
        "feasible": sched.feasible,
        "violations": list(sched.violations),
        "deadlock": list(sched.deadlock),
        "undelivered": sched.undelivered,
        "total_tardiness": None if stuck else sched.total_tardiness,
        "total_wait": None if stuck else sched.total_wait,
        "tasks": [asdict(t) for t in sched.times],
    }


def _schedule_table(title: str, sched: Schedule, deadline: Any, rows: int = 40) -> Table:
    """The first ``rows`` tasks' times; "-" where a time was never reached (deadlock)."""
    from rich.table import Table

    table = Table(title=title)
    cols = ("task", "agv", "arr", "start", "ready", "dep", "AT", "ddl", "tardy", "res")
    for col in cols:
        table.add_column(col, justify="right")
    for t in sched.times[:rows]:
        times = (t.arrive_pickup, t.start_processing, t.ready, t.depart_pickup, t.delivered)
        table.add_row(
            str(t.task),
            str(t.agent),
            *(str(v) if v >= 0 else "-" for v in times),
            str(deadline[t.task]),
            str(t.tardiness) if t.tardiness >= 0 else "-",
            str(t.resupply) if t.resupply >= 0 else "",
        )
    return table


def _say_verdict(sched: Schedule) -> None:
    if sched.deadlock:
        say(
            f"INFEASIBLE: the plan deadlocks, no makespan ({sched.undelivered} of "
            f"{len(sched.times)} tasks never delivered)"
        )
    else:
        verdict = "feasible" if sched.feasible else "INFEASIBLE"
        say(
            f"makespan {sched.makespan}, {verdict}, total tardiness "
            f"{sched.total_tardiness}, total wait {sched.total_wait}"
        )
    for v in (*sched.deadlock, *sched.violations):
        say(f"  {v}")


def register(app: typer.Typer) -> None:
    """Add generate, generate-set, validate, inspect and evaluate."""
    app.command("generate")(one_line_errors(generate_cmd))
    app.command("generate-set")(one_line_errors(generate_set_cmd))
    app.command("validate")(one_line_errors(validate_cmd))
    app.command("inspect")(one_line_errors(inspect_cmd))
    app.command("evaluate")(one_line_errors(evaluate_cmd))
