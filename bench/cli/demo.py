"""``agvbench demo``: the main job on a small default, in a few minutes on 2 cores (220 s at
load 12 on the shared machine: docs/results/sweeps.md).

Step 1 (:func:`solve_summary`): a paper instance solved by greedy and SA/LNS, each plan checked
by the independent validator. Step 2 (:func:`run_demo`): the quick ``gap``
sweep (CP-SAT and MILP optima against the heuristics and the simulated schemes) and the quick
``fig5`` sweep, printed as tables, with the PNG figures written and their paths printed.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Annotated, Any

import numpy as np
import typer
from rich.console import Console
from rich.table import Table

from bench.cli.common import console as default_console
from bench.cli.common import emit_json, fail, one_line_errors
from bench.cli.instances import build_config
from bench.cli.sweep import print_report
from bench.experiments.runner import run_sweep
from bench.experiments.store import Store
from bench.experiments.sweeps import get_sweep
from bench.report import write_report
from bench.report.aggregate import sweep_data
from bench.report.console import fig5_table, gap_tables
from heuristics.sa import SAParams, solve_sa
from instances.generate import config_for, generate
from instances.greedy import solve_greedy
from instances.model import Instance
from instances.result import Result
from instances.validate import validate_schedule

DEMO_DB = Path("results") / "demo.sqlite"
DEMO_OUT = Path("results") / "demo"


def _row(res: Result, inst: Instance) -> dict[str, Any]:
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


def solve_summary(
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
    sa = solve_sa(inst, SAParams(time_limit=time_limit), np.random.default_rng(seed))
    rows = [_row(solve_greedy(inst), inst), _row(sa, inst)]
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


def run_demo(db: Path = DEMO_DB, out: Path = DEMO_OUT, workers: int | None = None) -> None:
    """Run the quick ``gap`` and ``fig5`` sweeps, print their tables and the PNG paths."""
    console = default_console
    n = workers or os.cpu_count() or 1
    with Store(db) as store:
        summaries: dict[str, Any] = {}
        for name in ("gap", "fig5"):
            console.print(f"[bold]{name}[/] (quick) on {n} worker(s) ...")
            summaries[name] = run_sweep(get_sweep(name, quick=True), store, workers=n)
        files = write_report(store, out, sweeps=["gap", "fig5"])
        for name, make in (("gap", gap_tables), ("fig5", lambda t: [fig5_table(t)])):
            data = sweep_data(store, name)
            if data is not None and len(data.table):
                for table in make(data.table):
                    console.print(table)
            s = summaries[name]
            console.print(
                f"{name}: {s.done}/{s.planned} runs done ({s.new} new, {s.failed} "
                f"failed) in {s.elapsed_s:.1f} s"
            )

    print_report(files)
    console.print(f"results store: {db}")


def demo_cmd(
    agents: Annotated[int, typer.Option(help="Fleet size K of the paper instance.")] = 10,
    seed: Annotated[int, typer.Option(help="Generator and solver seed.")] = 0,
    time_limit: Annotated[float, typer.Option(help="Seconds for SA.")] = 5.0,
    sweeps: Annotated[
        bool, typer.Option("--sweeps/--no-sweeps", help="Also run the quick gap and fig5 sweeps.")
    ] = True,
    workers: Annotated[
        int | None, typer.Option(min=1, help="Sweep worker processes (default: all cores).")
    ] = None,
    as_json: Annotated[
        bool, typer.Option("--json", help="Print step 1's rows as JSON (skips the sweeps).")
    ] = False,
) -> None:
    """Solve a paper instance (greedy, SA), then run the quick gap and fig5 sweeps."""
    build_config("paper", {"agents": agents, "seed": seed})  # flag errors name the flag
    if not time_limit > 0:
        fail(f"--time-limit: must be > 0, got {time_limit}")
    rows = solve_summary(agents=agents, seed=seed, time_limit=time_limit, quiet=as_json)
    if as_json:
        emit_json(rows)
    elif sweeps:
        run_demo(workers=workers)


def register(app: typer.Typer) -> None:
    """Add ``demo``."""
    app.command("demo")(one_line_errors(demo_cmd))
