"""``agvbench mapd``: the MAPD benchmark of pibt2 on the strict floor.

MAP is a MovingAI ``.map`` (a path, or the name of a map shipped in ``instances/maps/``);
``--pd`` its pibt2 marks. Each seed draws one task stream and start cells; every
``--method`` runs on exactly those (``greedy`` and ``tp``: token passing with the suite's
reserved space-time A*; ``pymapf-pibt``: the optional pymapf PIBT peer).
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

from bench.cli.common import check_output, console, emit_json, err_console, one_line_errors, wrote
from bench.cli.instances import say
from bench.experiments.progress import LineProgress, every_s, is_terminal
from bench.mapd import METHODS, SUMMARY_METRICS, load_problem, run_episode, run_one, summarize
from bench.mapd_paths import check, document, dumps, load, resolve_map
from bench.report.aggregate import ci95
from instances.errors import InputError
from instances.io import write_atomic

if TYPE_CHECKING:
    from sim.mapd import MapdProblem

LONG_RUN_TASKS = 200  # a progress bar from this many task deliveries to wait for
MAX_RECORDED_CELLS = 2 * 10**7  # --paths keeps agents x timesteps cells (and writes them)


def register(app: typer.Typer) -> None:
    """Add ``mapd`` to the main app."""
    app.command(name="mapd")(mapd_cmd)


@one_line_errors
def mapd_cmd(
    map_file: Annotated[
        str | None, typer.Argument(metavar="MAP", help=".map file or shipped map name.")
    ] = None,
    pd: Annotated[
        str | None, typer.Option("--pd", help="pibt2 .pd marks of MAP (file or shipped).")
    ] = None,
    agents: Annotated[int, typer.Option(help="Number of agents.")] = 50,
    tasks: Annotated[int, typer.Option(help="Number of tasks in the stream.")] = 500,
    frequency: Annotated[float, typer.Option(help="Tasks appearing per timestep.")] = 1.0,
    seed: Annotated[int, typer.Option(help="Seed of the (first) task stream.")] = 0,
    runs: Annotated[int, typer.Option(help="Seeds seed..seed+runs-1, summarised.")] = 1,
    method: Annotated[
        list[str] | None,
        typer.Option(help=f"Method (repeatable; ratios are to the first): {', '.join(METHODS)}."),
    ] = None,
    max_timesteps: Annotated[int, typer.Option(help="Timesteps before a run fails.")] = 3000,
    time_limit: Annotated[
        float | None,
        typer.Option(
            help="Wall-clock safety cap of each run (s): a cut run is failed and its "
            "stop_reason says so."
        ),
    ] = None,
    json_out: Annotated[bool, typer.Option("--json", help="Print the results as JSON.")] = False,
    progress: Annotated[bool, typer.Option(help="Progress bar on long runs (stderr).")] = True,
    paths: Annotated[
        Path | None,
        typer.Option(
            help="Write the agents' paths and the tasks' service times to this JSON file "
            "(one run, one method; format in bench/mapd_paths.py)."
        ),
    ] = None,
    check: Annotated[
        Path | None,
        typer.Option(
            help="Verify a --paths file on its own map (vertex and swap conflicts, legal "
            "moves, every task served); exit 0 when valid, 1 when not. Runs nothing else."
        ),
    ] = None,
) -> int:
    """Run the pickup-and-delivery task stream; report service time, makespan, runtime."""
    if check is not None:
        if map_file is not None or pd is not None or paths is not None:
            raise InputError("verifies a file on its own: give no MAP, --pd or --paths", "--check")
        return _check_file(check)
    if map_file is None or pd is None:
        raise InputError(
            "give MAP and --pd (or --check FILE)", field="MAP" if map_file is None else "--pd"
        )
    methods = method or ["greedy"]
    _check(agents, tasks, frequency, seed, runs, max_timesteps, methods)
    if paths is not None and (runs != 1 or len(methods) != 1):
        raise InputError("writes one run of one method: use --runs 1 and one --method", "--paths")
    if paths is not None and agents * max_timesteps > MAX_RECORDED_CELLS:
        raise InputError(
            f"records agents x timesteps cells: {agents:,} x {max_timesteps:,} exceeds "
            f"{MAX_RECORDED_CELLS:,}; lower --agents or --max-timesteps",
            "--paths",
        )
    check_output(paths, "--paths", (".json",))
    problem = load_problem(map_file, pd)
    if paths is not None:
        return _run_with_paths(problem, map_file, methods[0], agents, tasks, frequency, seed,
                               max_timesteps, paths, json_out, time_limit)  # fmt: skip
    total = tasks * runs * len(methods)
    rows: list[dict[str, Any]] = []
    bar = progress_bar(total, progress)
    with bar:
        job = bar.add_task("mapd", total=total)
        for s in range(seed, seed + runs):
            for m in methods:
                base = len(rows) * tasks
                bar.update(job, description=f"{m} seed {s}")

                def on_slot(_t: int, done: int, base: int = base) -> None:
                    bar.update(job, completed=base + done)

                row = run_one(problem, m, agents, tasks, frequency, s, max_timesteps, on_slot,
                              time_limit=time_limit)  # fmt: skip
                rows.append(row)
    _report(rows, runs, methods, json_out)
    _note_stops(rows)
    return 0


def _note_stops(rows: list[dict[str, Any]]) -> None:
    """One stderr line per run the wall clock cut (its result is partial, and says so)."""
    for r in rows:
        reason = r.get("stop_reason") or ""
        if reason.startswith("wall-clock"):
            done = f"{r['tasks_done']} of {r['n_tasks']} tasks delivered"
            print(f"note: {r['method']} seed {r['seed']}: run stopped: {reason} ({done})",
                  file=sys.stderr)  # fmt: skip


def _run_with_paths(
    problem: MapdProblem,
    map_name: str,
    method: str,
    agents: int,
    n_tasks: int,
    frequency: float,
    seed: int,
    cap: int,
    out: Path,
    json_out: bool,
    time_limit: float | None = None,
) -> int:
    """One run, recorded, written to ``out`` and checked by the independent checker."""
    with progress_bar(n_tasks, True) as bar:
        job = bar.add_task(method, total=n_tasks)
        t_list, res = run_episode(
            problem, method, agents, n_tasks, frequency, seed, cap,
            lambda _t, done: bar.update(job, completed=done), record=True, time_limit=time_limit,
        )  # fmt: skip
    assert res.positions is not None
    doc = document(map_name, problem.grid.width, t_list, res.positions, res.agent_of,
                   res.picked_at, res.delivered_at)  # fmt: skip
    write_atomic(out, dumps(doc))
    wrote(out, f"{agents} agents x {len(res.positions)} timesteps, {n_tasks} tasks")
    row = {"method": method, "seed": seed, "agents": agents, **res.metrics}
    _report([row], 1, [method], json_out)
    _note_stops([row])
    return 0


def _check_file(path: Path) -> int:
    """``--check``: the verdict in one line, then each problem (at most MAX_PROBLEMS)."""
    doc = load(path)
    problems = check(doc, resolve_map(doc["map"], path.parent))
    agents, tasks = doc["agents"], doc["tasks"]
    horizon = len(agents[0]) if agents else 0
    if not problems:
        say(f"{path}: valid: {len(agents)} agents, {horizon} timesteps, all {len(tasks)} tasks "
            "served, no vertex or swap conflict")  # fmt: skip
        return 0
    say(f"{path}: INVALID: {len(problems)} problem(s)")
    for p in problems:
        say(f"  {p}")
    return 1


def progress_bar(total: int, enabled: bool) -> Progress | LineProgress:
    """Deliveries over all runs, on stderr, for runs of at least ``LONG_RUN_TASKS``: rich's
    bar on a terminal, else a line every few seconds."""
    if enabled and total >= LONG_RUN_TASKS and not is_terminal(sys.stderr):
        return LineProgress(every_s(), unit="tasks delivered")
    return Progress(
        TextColumn("[bold]{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("tasks delivered"),
        TimeElapsedColumn(),
        console=err_console.get(),
        disable=not enabled or total < LONG_RUN_TASKS,
        transient=True,
    )


def _check(
    agents: int, tasks: int, frequency: float, seed: int, runs: int, cap: int, methods: list[str]
) -> None:
    for flag, val, lo in (
        ("--agents", agents, 1),
        ("--tasks", tasks, 1),
        ("--runs", runs, 1),
        ("--max-timesteps", cap, 1),
        ("--seed", seed, 0),
    ):
        if val < lo:
            raise InputError(f"must be >= {lo}, got {val}", field=flag)
    if not frequency > 0:
        raise InputError(f"must be > 0, got {frequency}", field="--frequency")
    for m in methods:
        if m not in METHODS:
            raise InputError(f"unknown method {m!r} ({', '.join(METHODS)})", field="--method")


def _report(rows: list[dict[str, Any]], runs: int, methods: list[str], json_out: bool) -> None:
    if len(rows) == 1:
        if json_out:
            emit_json(rows[0])
            return
        table = Table("metric", "value", title=f"MAPD {rows[0]['method']} seed {rows[0]['seed']}")
        for k, v in rows[0].items():
            table.add_row(k, str(v))
        console.print(table)
        return
    summary = summarize(rows, ci95)
    if json_out:
        emit_json({"runs": rows, "summary": summary})
        return
    heads = ("service time", "makespan", "runtime s", "conflicts")
    spread = runs >= 2  # one run per method has no spread: its mean alone, no "± 0.00"
    title = "MAPD (mean ± 95% CI)" if spread else "MAPD (one run per method)"
    table = Table("method", "runs", *heads, "failed", title=title)
    for m in methods:
        e = summary[m]
        cells = [
            f"{e[k]['mean']:.2f} ± {e[k]['ci95']:.2f}" if spread else f"{e[k]['mean']:.2f}"
            for k in SUMMARY_METRICS
        ]
        table.add_row(m, str(e["runs"]), *cells, str(e["failed"]))
    console.print(table)
    for m in methods[1:]:
        r = summary[m].get(f"ratio_to_{methods[0]}", {})
        console.print(f"{m} / {methods[0]}: " + ", ".join(f"{k} {v:.3f}" for k, v in r.items()))
