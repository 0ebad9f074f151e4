"""``agvbench solve``: run one solver (greedy, CP-SAT, MILP, SA) on an instance file."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
import typer
from rich.table import Table

from bench.cli.common import console, emit_json, fail, one_line_errors
from bench.cli.instances import say
from instances.errors import InputError
from instances.evaluate import evaluate
from instances.io import load_instance, load_plan, save_plan
from instances.model import Instance
from instances.result import Result

METHODS = ("greedy", "cpsat", "milp", "sa")


@dataclass(frozen=True)
class SolveOptions:
    """Every solver knob the CLI offers; ``None`` means the solver's own default."""

    time_limit: float | None = None
    threads: int | None = None
    warm_start: Path | None = None
    log: bool = False
    seed: int = 0
    alpha: float | None = None
    t0: float | None = None
    t_end: float | None = None
    iterations: int | None = None
    sa_start: bool = True

    def sa_fields(self) -> dict[str, Any]:
        vals = {
            "alpha": self.alpha,
            "t0": self.t0,
            "t_end": self.t_end,
            "iterations": self.iterations,
            "time_limit": self.time_limit,
        }
        return {k: v for k, v in vals.items() if v is not None}


def _misused(method: str, opts: SolveOptions) -> None:
    """Reject a flag that the chosen method would silently ignore."""
    exact_only: dict[str, object] = {"--threads": opts.threads, "--warm-start": opts.warm_start}
    sa_only: dict[str, object] = {
        "--alpha": opts.alpha,
        "--t0": opts.t0,
        "--t-end": opts.t_end,
        "--iterations": opts.iterations,
    }
    for name, val in exact_only.items():
        if val is not None and method not in ("cpsat", "milp"):
            fail(f"{name}: applies to --method cpsat or milp, not {method}")
    for name, val in sa_only.items():
        if val is not None and method != "sa":
            fail(f"{name}: applies to --method sa, not {method}")
    if opts.time_limit is not None and method == "greedy":
        fail("--time-limit: greedy has no time limit")
    if opts.time_limit is not None and not opts.time_limit > 0:
        fail(f"--time-limit: must be > 0, got {opts.time_limit}")
    if opts.threads is not None and opts.threads < 1:
        fail(f"--threads: must be >= 1, got {opts.threads}")
    if opts.seed < 0:
        fail(f"--seed: must be >= 0, got {opts.seed}")


def run_method(inst: Instance, method: str, opts: SolveOptions) -> Result:
    """Dispatch to a solver; solver modules are imported only when asked for."""
    if method not in METHODS:
        fail(f"--method: unknown method {method!r} (choose {', '.join(METHODS)})")
    _misused(method, opts)
    if method == "greedy":
        from instances.greedy import solve_greedy

        return solve_greedy(inst)
    if method in ("cpsat", "milp"):
        return _run_exact(inst, method, opts)
    return _run_sa(inst, opts)


def _as_flag(e: InputError) -> InputError:
    """A parameter object's error, re-labelled with the CLI flag that set the field."""
    field = f"--{e.field.replace('_', '-')}" if e.field and e.field.isidentifier() else e.field
    text = str(e)
    if e.field and text.startswith(f"{e.field} "):
        text = text[len(e.field) + 1 :]
    return InputError(text, field=field)


def _run_exact(inst: Instance, method: str, opts: SolveOptions) -> Result:
    try:
        from bench.hybrid import solve_exact
        from models.params import ExactParams
    except ImportError as e:
        fail(f"method {method} is not available: {e}")
    warm = load_plan(opts.warm_start, inst) if opts.warm_start is not None else None
    kw: dict[str, Any] = {"log": opts.log, "warm_start": warm}
    if opts.time_limit is not None:
        kw["time_limit"] = opts.time_limit
    if opts.threads is not None:
        kw["threads"] = opts.threads
    try:
        params = ExactParams(**kw)
    except InputError as e:
        raise _as_flag(e) from None
    except (TypeError, ValueError) as e:
        fail(f"{method} parameters: {e}")
    exact: Literal["cpsat", "milp"] = "cpsat" if method == "cpsat" else "milp"
    return solve_exact(inst, exact, params, start_with_sa=opts.sa_start, seed=opts.seed)


def _run_sa(inst: Instance, opts: SolveOptions) -> Result:
    try:
        from heuristics.sa import SAParams, solve_sa
    except ImportError as e:
        fail(f"method sa is not available: {e}")
    try:
        params = SAParams(**opts.sa_fields())
    except InputError as e:
        raise _as_flag(e) from None
    except (TypeError, ValueError) as e:
        fail(f"sa parameters: {e}")
    return solve_sa(inst, params, np.random.default_rng(opts.seed))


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
    method: Annotated[str, typer.Option(help="greedy, cpsat, milp or sa.")] = "greedy",
    time_limit: Annotated[float | None, typer.Option(help="Seconds (cpsat, milp, sa).")] = None,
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
        Path | None, typer.Option("-o", "--output", help="Write the plan (with times) here.")
    ] = None,
) -> int:
    """Solve an instance; exit 0 with a plan (optimal/feasible), 1 without one."""
    inst = load_instance(instance)
    opts = SolveOptions(
        time_limit=time_limit,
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
    res = run_method(inst, method, opts)
    if output is not None and res.plan is not None:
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
            say(
                f"plan written to {output}"
                if res.plan is not None
                else f"no plan to write to {output}"
            )
    return 0 if res.status in ("optimal", "feasible") else 1


def register(app: typer.Typer) -> None:
    """Add ``solve``."""
    app.command("solve")(one_line_errors(solve_cmd))
