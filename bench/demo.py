"""``agvbench demo``: generate a paper instance, solve it, print a summary table.

For now: greedy, and SA when ``heuristics.sa`` exists. :func:`run_demo` returns its rows so
later demos (simulation, wireless channel) can extend it with more steps.
"""

from __future__ import annotations

from typing import Annotated, Any

import numpy as np
import typer
from rich.console import Console
from rich.table import Table

from bench.cli_common import console as default_console
from bench.cli_common import emit_json
from bench.cli_instances import one_line_errors
from instances.generate import config_for, generate
from instances.greedy import solve_greedy
from instances.model import Instance
from instances.result import Result


def _row(res: Result, inst: Instance) -> dict[str, Any]:
    from instances.validate import validate_schedule

    problems = validate_schedule(inst, res.schedule) if res.schedule is not None else None
    return {
        "method": res.method,
        "status": res.status,
        "makespan": res.makespan,
        "bound": res.bound,
        "runtime_s": round(res.runtime_s, 3),
        "validator": "n/a"
        if problems is None
        else ("ok" if not problems else f"{len(problems)} violations"),
    }


def _try_sa(inst: Instance, seed: int, time_limit: float) -> Result | str:
    """SA's result, or why it could not run (module not there yet, bad parameters)."""
    try:
        from heuristics.sa import SAParams, solve_sa
    except ImportError as e:
        return f"not available ({e})"
    try:
        params = SAParams(time_limit=time_limit)
    except (TypeError, ValueError) as e:
        return f"bad parameters ({e})"
    return solve_sa(inst, params, np.random.default_rng(seed))


def run_demo(
    agents: int = 10,
    seed: int = 0,
    time_limit: float = 5.0,
    console: Console | None = None,
    quiet: bool = False,
) -> list[dict[str, Any]]:
    """Generate paper-K instance, solve greedy (+ SA), print a table; return the rows."""
    out = console or default_console
    inst = generate(config_for("paper", agents=agents, seed=seed))
    if not quiet:
        out.print(
            f"instance {inst.name}: {inst.n_agents} AGVs, {inst.n_tasks} tasks in "
            f"{len(inst.batches)} batches on a {inst.width}x{inst.height} floor"
        )
    rows = [_row(solve_greedy(inst), inst)]
    sa = _try_sa(inst, seed, time_limit)
    if isinstance(sa, Result):
        rows.append(_row(sa, inst))
    elif not quiet:
        out.print(f"sa: {sa}", markup=False, highlight=False)
    if not quiet:
        out.print(summary_table(rows, f"estimated makespan, {inst.name}"))
    return rows


def summary_table(rows: list[dict[str, Any]], title: str) -> Table:
    table = Table(title=title)
    for col in ("method", "status", "makespan", "bound", "runtime_s", "validator"):
        table.add_column(col, justify="left" if col in ("method", "status") else "right")
    for r in rows:
        table.add_row(
            *(
                "-" if r[c] is None else str(r[c])
                for c in ("method", "status", "makespan", "bound", "runtime_s", "validator")
            )
        )
    return table


def demo_cmd(
    agents: Annotated[int, typer.Option(help="Fleet size K of the paper instance.")] = 10,
    seed: Annotated[int, typer.Option(help="Generator and solver seed.")] = 0,
    time_limit: Annotated[float, typer.Option(help="Seconds for SA.")] = 5.0,
    as_json: Annotated[bool, typer.Option("--json", help="Print the rows as JSON.")] = False,
) -> None:
    """Generate a paper instance, solve it (greedy, SA if available), print a summary."""
    from bench.cli_instances import build_config

    build_config("paper", {"agents": agents, "seed": seed})  # flag errors name the flag
    if not time_limit > 0:
        from bench.cli_common import fail

        fail(f"--time-limit: must be > 0, got {time_limit}")
    rows = run_demo(agents=agents, seed=seed, time_limit=time_limit, quiet=as_json)
    if as_json:
        emit_json(rows)


def register(app: typer.Typer) -> None:
    """Add ``demo``."""
    app.command("demo")(one_line_errors(demo_cmd))
