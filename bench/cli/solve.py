"""``agvbench solve``: run one solver (greedy, CP-SAT, MILP, SA) on an instance file."""

from __future__ import annotations

import importlib
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any

import numpy as np
import typer
from rich.table import Table

from bench.cli.common import check_output, console, emit_json, fail, one_line_errors, wrote
from bench.cli.instances import say
from bench.cli.watchdog import (
    Watchdog,
    command_age,
    exit_margin,
    fast_exit,
    is_program,
    solver_margin,
)
from bench.methods import Method
from bench.registry import method as get_method
from instances.errors import InputError
from instances.evaluate import evaluate
from instances.greedy import solve_greedy
from instances.io import load_instance, load_plan, save_plan
from instances.model import Instance
from instances.result import Result


@dataclass(frozen=True)
class SolveOptions:
    """Every solver knob the CLI offers; ``None`` means the solver's own default."""

    time_limit: float | None = None
    work: float | None = None
    threads: int | None = None
    warm_start: Path | None = None
    log: bool = False
    seed: int = 0
    alpha: float | None = None
    t0: float | None = None
    t_end: float | None = None
    iterations: int | None = None
    sa_start: bool = True

    def given(self) -> dict[str, Any]:
        """The parameter fields the user set (the switches only when not at their default)."""
        vals = {k: getattr(self, k) for k in _FLAGS}
        vals["log"] = True if self.log else None
        vals["sa_start"] = False if not self.sa_start else None
        return {k: v for k, v in vals.items() if v is not None}


# parameter field -> the flag that sets it
_FLAGS = {
    "time_limit": "--time-limit",
    "work": "--work",
    "threads": "--threads",
    "warm_start": "--warm-start",
    "log": "--log",
    "alpha": "--alpha",
    "t0": "--t0",
    "t_end": "--t-end",
    "iterations": "--iterations",
    "sa_start": "--no-sa-start",
}


def _misused(method: Method, opts: SolveOptions) -> None:
    """Reject a flag that the chosen method would silently ignore, and bad common values."""
    for field in opts.given():
        if not method.accepts(field):
            users = [n for n in BUILTINS if get_method(n).accepts(field)]
            fail(f"{_FLAGS[field]}: applies to --method {' or '.join(users)}, not {method.name}")
    if opts.time_limit is not None and not opts.time_limit > 0:
        fail(f"--time-limit: must be > 0, got {opts.time_limit}")
    if opts.work is not None and not opts.work > 0:
        fail(f"--work: must be > 0, got {opts.work}")
    if opts.threads is not None and opts.threads < 1:
        fail(f"--threads: must be >= 1, got {opts.threads}")
    if opts.seed < 0:
        fail(f"--seed: must be >= 0, got {opts.seed}")


Finish = Callable[[Result], int]
BUILTINS = ("greedy", "cpsat", "milp", "sa")
# what a built-in imports when it runs (lazily, inside Method.run): imported before the
# command's --time-limit is turned into the solver's cap, so that the cap counts them
_HYBRID = ("bench.hybrid", "heuristics.sa", "models.cpsat", "models.timeidx")
PRELOAD = {"cpsat": _HYBRID, "milp": (*_HYBRID, "models.milp"), "sa": ("heuristics.sa",)}


def checked(name: str, opts: SolveOptions) -> Method:
    """The registered method (or plugin) ``name``, with the flags it would ignore refused."""
    try:
        method = get_method(name)
    except ImportError as e:
        fail(f"method {name} is not available: {e}")
    _misused(method, opts)
    return method


def run_method(inst: Instance, name: str, opts: SolveOptions) -> Result:
    """Solve with a registered method (or a plugin); its modules are imported only now."""
    method = checked(name, opts)
    try:
        values = opts.given()
        if "time_limit" in values:  # the cap is the command's: what start-up used is gone
            cap = values["time_limit"]
            for mod in PRELOAD.get(name, ()):  # the solver's own (lazy) imports count too
                importlib.import_module(mod)
            values["time_limit"] = max(0.05, cap - command_age() - solver_margin(cap))
        if "warm_start" in values:
            values["warm_start"] = load_plan(values["warm_start"], inst)
        try:
            return method.run(inst, values, np.random.default_rng(opts.seed))
        except InputError as e:
            raise _as_flag(e) from None
    except ImportError as e:
        fail(f"method {name} is not available: {e}")
        raise AssertionError("unreachable") from None


def guard(inst: Instance, name: str, opts: SolveOptions, finish: Finish) -> Watchdog | None:
    """As the program with ``--time-limit``: the watchdog that holds the cap, its fallback
    the greedy plan (bench/cli/watchdog.py)."""
    if opts.time_limit is None or not is_program():
        return None
    checked(name, opts)  # bad flags fail before anything runs
    cap = opts.time_limit
    at = time.monotonic() + cap - command_age() - exit_margin(cap)
    dog = Watchdog(at, finish).start()
    dog.offer(solve_greedy(inst), name)
    return dog


def _as_flag(e: InputError) -> InputError:
    """A parameter object's error, re-labelled with the CLI flag that set the field."""
    field = f"--{e.field.replace('_', '-')}" if e.field and e.field.isidentifier() else e.field
    text = str(e)
    if e.field and text.startswith(f"{e.field} "):
        text = text[len(e.field) + 1 :]
    return InputError(text, field=field)


def result_json(inst: Instance, res: Result) -> dict[str, Any]:
    """``Result.to_json`` plus what a user of the CLI wants alongside it."""
    out = res.to_json()
    out.update(instance=inst.name, agents=inst.n_agents, tasks=inst.n_tasks)
    if "iterations" in res.stats:
        out["iterations"] = res.stats["iterations"]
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
    rows += [(k, v) for k, v in res.stats.items() if isinstance(v, int | float | str | bool)]
    for k, v in rows:
        table.add_row(k, str(v))
    console.print(table)
    if res.message:
        say(res.message)


def solve_cmd(
    instance: Annotated[Path, typer.Argument(help="Instance file.")],
    method: Annotated[
        str,
        typer.Option(
            help="A method of `agvbench methods` (greedy, cpsat, milp, sa) or a plugin's "
            "package.module:attr."
        ),
    ] = "greedy",
    time_limit: Annotated[
        float | None,
        typer.Option(
            help="Wall-clock safety cap in seconds (cpsat, milp, sa); the deterministic "
            "budget decides, and a result the cap cut says stopped_by: wall_clock."
        ),
    ] = None,
    work: Annotated[
        float | None,
        typer.Option(
            help="Deterministic budget (cpsat, milp): CP-SAT deterministic seconds for the "
            "whole call (docs/model.md, Budgets)."
        ),
    ] = None,
    threads: Annotated[int | None, typer.Option(help="Solver threads (cpsat, milp).")] = None,
    warm_start: Annotated[
        Path | None, typer.Option(help="Plan file to start from (cpsat, milp).")
    ] = None,
    log: Annotated[bool, typer.Option(help="Show the solver's own log.")] = False,
    sa_start: Annotated[
        bool,
        typer.Option(
            help="cpsat/milp without --warm-start: start from an SA/LNS plan made within "
            "the same --time-limit (bench/hybrid.py)."
        ),
    ] = True,
    seed: Annotated[int, typer.Option(help="Seed of the SA random stream.")] = 0,
    alpha: Annotated[float | None, typer.Option(help="SA cooling factor.")] = None,
    t0: Annotated[float | None, typer.Option(help="SA initial temperature.")] = None,
    t_end: Annotated[float | None, typer.Option(help="SA final temperature.")] = None,
    iterations: Annotated[int | None, typer.Option(help="SA iteration budget.")] = None,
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
) -> int:
    """Solve an instance; exit 0 with a plan (optimal/feasible), 1 without one."""
    inputs = (instance, warm_start) if warm_start is not None else (instance,)
    check_output(output, "--output", inputs=inputs, kind="agvbench-plan")
    inst = load_instance(instance)
    opts = SolveOptions(
        time_limit=time_limit,
        work=work,
        threads=threads,
        warm_start=warm_start,
        log=log,
        seed=seed,
        alpha=alpha,
        t0=t0,
        t_end=t_end,
        iterations=iterations,
        sa_start=sa_start,
    )

    def finish(res: Result) -> int:
        return report(inst, res, output, as_json)

    dog = guard(inst, method, opts, finish)
    res = run_method(inst, method, opts)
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
