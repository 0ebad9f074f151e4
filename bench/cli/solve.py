"""``agvbench solve``: run one solver (greedy, CP-SAT, MILP, SA) on an instance file."""

from __future__ import annotations

import importlib
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Annotated, Any

import numpy as np
import typer
from pydantic import BaseModel, ConfigDict, Field
from rich.table import Table

from bench.cli.common import check_output, console, emit_json, fail, one_line_errors, wrote
from bench.cli.instances import say
from bench.cli.model_options import OldFlag, Section, model_command
from bench.cli.watchdog import (
    Watchdog,
    command_age,
    exit_margin,
    fast_exit,
    is_program,
    solver_margin,
)
from bench.config_file import validate
from bench.methods import Method
from bench.registry import method as get_method
from instances.evaluate import evaluate
from instances.greedy import solve_greedy
from instances.io import load_instance, load_plan, save_plan
from instances.limits import INT64_MAX
from instances.model import Instance
from instances.result import Result


class SolveConfig(BaseModel):
    """What ``agvbench solve`` runs (a config file's keys): a method, its own parameters
    (checked by the method's parameter model, as in the simulator) and the seed."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    method: str = Field(
        "greedy",
        min_length=1,
        description="A method of `agvbench methods` (greedy, cpsat, milp, sa) or a plugin's "
        "package.module:attr.",
    )
    params: dict[str, Any] = Field(
        default_factory=dict,
        description="The method's own parameters (`agvbench methods --params` lists them): "
        "e.g. time_limit=5 (a wall-clock safety cap: the deterministic budget decides, and a "
        "result the cap cut says stopped_by: wall_clock), work=10 (cpsat, milp), "
        "warm_start=PLAN.json (cpsat, milp), iterations=5000 (sa).",
        json_schema_extra={"cli": "param"},
    )
    seed: int = Field(0, ge=0, le=INT64_MAX, description="Seed of the method's random stream.")


def _old(flag: str, key: str, switch: bool = False, value: Any = None) -> OldFlag:
    new = f"give --param {key}={'VALUE' if not switch else str(value).lower()}"
    return OldFlag(flag, f"params.{key}", new, switch, value)


# the flags of earlier releases, each a spelling of one method parameter (one more release)
OLD_FLAGS = (
    *(
        _old(f"--{key.replace('_', '-')}", key)
        for key in ("time_limit", "work", "threads", "warm_start", "alpha", "t0", "t_end")
    ),
    _old("--iterations", "iterations"),
    _old("--log", "log", switch=True, value=True),
    _old("--no-sa-start", "sa_start", switch=True, value=False),
)

Finish = Callable[[Result], int]
BUILTINS = ("greedy", "cpsat", "milp", "sa")
# what a built-in imports when it runs (lazily, inside Method.run): imported before the
# command's time_limit is turned into the solver's cap, so that the cap counts them
_HYBRID = ("bench.hybrid", "heuristics.sa", "models.cpsat", "models.timeidx")
PRELOAD = {"cpsat": _HYBRID, "milp": (*_HYBRID, "models.milp"), "sa": ("heuristics.sa",)}


def checked(inst: Instance, cfg: SolveConfig) -> tuple[Method, dict[str, Any]]:
    """The registered method (or plugin) and its parameters, a plan file read against the
    instance; a wrong key or value fails here, before anything runs."""
    try:
        method = get_method(cfg.method)
        values = dict(cfg.params)
        plan = values.get("warm_start") if method.accepts("warm_start") else None
        if isinstance(plan, str):  # a plan file, read against the instance
            values["warm_start"] = load_plan(Path(plan), inst)
        method.make_params(values)  # imports the parameter model (the method's module)
    except ImportError as e:
        fail(f"method {cfg.method} is not available: {e}")
    return method, values


def run_method(inst: Instance, cfg: SolveConfig) -> Result:
    """Solve with a registered method (or a plugin); its modules are imported only now."""
    method, values = checked(inst, cfg)
    try:
        if "time_limit" in values:  # the cap is the command's: what start-up used is gone
            cap = float(values["time_limit"])
            for mod in PRELOAD.get(cfg.method, ()):  # the solver's own (lazy) imports count too
                importlib.import_module(mod)
            values["time_limit"] = max(0.05, cap - command_age() - solver_margin(cap))
        return method.run(inst, values, np.random.default_rng(cfg.seed))
    except ImportError as e:
        fail(f"method {cfg.method} is not available: {e}")
        raise AssertionError("unreachable") from None


def guard(inst: Instance, cfg: SolveConfig, finish: Finish) -> Watchdog | None:
    """As the program with a ``time_limit``: the watchdog that holds the cap, its fallback
    the greedy plan (bench/cli/watchdog.py)."""
    if "time_limit" not in cfg.params or not is_program():
        return None
    checked(inst, cfg)  # bad parameters fail before anything runs
    cap = float(cfg.params["time_limit"])
    at = time.monotonic() + cap - command_age() - exit_margin(cap)
    dog = Watchdog(at, finish).start()
    dog.offer(solve_greedy(inst), cfg.method)
    return dog


def result_json(inst: Instance, res: Result) -> dict[str, Any]:
    """``Result.to_json`` plus what a user of the CLI wants alongside it."""
    out = res.to_json()
    out.update(instance=inst.name, agents=inst.n_agents, tasks=inst.n_tasks)
    if res.stats.iterations is not None:
        out["iterations"] = res.stats.iterations
    if res.schedule is not None:
        out["feasible"] = res.schedule.feasible
        out["total_tardiness"] = res.schedule.total_tardiness
    return out


def print_summary(inst: Instance, res: Result) -> None:
    table = Table(title=f"{res.method} on {inst.name} ({inst.n_agents} AGVs, {inst.n_tasks} tasks)")
    table.add_column("field")
    table.add_column("value", justify="right")
    gap = f"{100 * res.gap:.2f}%" if res.gap is not None else "-"
    rows: list[tuple[str, Any]] = [
        ("status", res.status),
        ("makespan", res.makespan),
        ("bound", "-" if res.bound is None else f"{res.bound:g}"),
        ("gap", gap),
        ("runtime_s", f"{res.runtime_s:.3f}"),
    ]
    if res.schedule is not None:
        rows += [
            ("total tardiness", res.schedule.total_tardiness),
            ("total wait", res.schedule.total_wait),
        ]
    rows += [(k, v) for k, v in res.stats.as_dict().items() if v is not None]
    for k, v in rows:
        table.add_row(k, str(v))
    console.print(table)
    if res.message:
        say(res.message)


@model_command("solve", Section(SolveConfig), old=OLD_FLAGS)
def solve_cmd(
    instance: Annotated[Path, typer.Argument(help="Instance file.")],
    as_json: Annotated[bool, typer.Option("--json", help="Print one JSON object.")] = False,
    output: Annotated[
        Path | None,
        typer.Option(
            "-o",
            "--output",
            help="Write the plan (with times) here; only an optimal or feasible one (exit 0): "
            "on exit 1 nothing is written.",
        ),
    ] = None,
    *,
    tree: dict[str, Any],
) -> int:
    """Solve an instance; exit 0 with a plan (optimal/feasible), 1 without one."""
    cfg = validate(SolveConfig, tree)
    warm = cfg.params.get("warm_start")
    inputs = (instance, warm) if isinstance(warm, str) else (instance,)
    check_output(output, "--output", inputs=inputs, kind="agvbench-plan")
    inst = load_instance(instance)

    def finish(res: Result) -> int:
        return report(inst, res, output, as_json)

    dog = guard(inst, cfg, finish)
    res = run_method(inst, cfg)
    if dog is None:
        return finish(res)
    fast_exit(dog.finish(res))  # as the program: no teardown (seconds under load)
    raise AssertionError("unreachable")


def report(inst: Instance, res: Result, output: Path | None, as_json: bool) -> int:
    """Write the plan (``-o``), print the result; the exit code: 0 with a plan, else 1."""
    produced = res.status in ("optimal", "feasible")
    if output is not None and produced:
        assert res.plan is not None  # Result guarantees a plan for these statuses
        sched = res.schedule if res.schedule is not None else evaluate(inst, res.plan)
        save_plan(
            output,
            res.plan,
            sched,
            {"method": res.method, "instance": inst.name, "status": res.status, "bound": res.bound},
        )
    if as_json:
        emit_json(result_json(inst, res))
    else:
        print_summary(inst, res)
    if output is not None:
        if produced:
            wrote(output, f"{res.status} plan with its evaluated times")
        else:
            print(f"note: {output} not written: status {res.status}, no plan", file=sys.stderr)
    return 0 if produced else 1


def register(app: typer.Typer) -> None:
    """Add ``solve``."""
    app.command("solve")(one_line_errors(solve_cmd))
