"""``agvbench references SET``: build or improve a shipped set's reference file."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated

import typer

from bench.cli.common import console, fail, one_line_errors
from bench.experiments.store import DEFAULT_DB, Store
from bench.reference_sets import build_references
from bench.references import migrate_references


def references_cmd(
    set_name: Annotated[str, typer.Argument(metavar="SET", help="small, medium or paper.")],
    time_limit: Annotated[
        float,
        typer.Option(help="Wall-clock cap in seconds per instance (SA start + CP-SAT)."),
    ] = 600.0,
    work: Annotated[
        float,
        typer.Option(help="CP-SAT's deterministic budget per instance (docs/model.md, Budgets)."),
    ] = 60.0,
    allow_dirty: Annotated[
        bool,
        typer.Option(help="Build from a tree with uncommitted changes (not for a release)."),
    ] = False,
    regenerate: Annotated[
        bool,
        typer.Option(
            help="Rerun every instance, optimal ones too, and record the provenance of each "
            "run that matches the plan's makespan or the bound (a rebuild from a clean tree)."
        ),
    ] = False,
    migrate: Annotated[
        bool,
        typer.Option(
            help="Only rewrite the reference file in the current format (separate plan and "
            "bound provenance); nothing is solved."
        ),
    ] = False,
    threads: Annotated[int, typer.Option(help="CP-SAT workers per instance.")] = 2,
    workers: Annotated[int, typer.Option(help="Instances solved in parallel.")] = 1,
    db: Annotated[Path, typer.Option(help="Results store (resumable).")] = DEFAULT_DB,
    progress: Annotated[bool, typer.Option(help="Show a progress bar.")] = True,
    sa_steps: Annotated[
        int,
        typer.Option(
            help="With > 0: first polish the stored best plan by SA/LNS with this many moves "
            "per temperature level (its plan is CP-SAT's warm start)."
        ),
    ] = 0,
    sa_restarts: Annotated[int, typer.Option(help="With --sa-steps: cooling schedules.")] = 2,
    sa_time: Annotated[float, typer.Option(help="With --sa-steps: seconds of SA/LNS.")] = 60.0,
) -> int:
    """Solve every instance of SET (resumable through the results store) and improve
    instances/sets/SET/references.json and its plans; print the entries that changed."""
    if migrate:
        n = migrate_references(set_name, allow_dirty=allow_dirty)
        console.print(f"{set_name}: {n} entries in the current format")
        return 0

    if not time_limit > 0:
        fail(f"--time-limit: must be > 0, got {time_limit}")
    if not work > 0:
        fail(f"--work: must be > 0, got {work}")
    if threads < 1:
        fail(f"--threads: must be >= 1, got {threads}")
    if workers < 1:
        fail(f"--workers: must be >= 1, got {workers}")
    if sa_steps < 0 or sa_restarts < 1 or not sa_time > 0:
        fail(
            f"--sa-steps/--sa-restarts/--sa-time: need >= 0, >= 1, > 0 (got "
            f"{sa_steps}, {sa_restarts}, {sa_time})"
        )
    polish = (
        {"steps": sa_steps, "restarts": sa_restarts, "time_limit": sa_time} if sa_steps else None
    )
    with Store(db) as store:
        changed, summary = build_references(
            set_name,
            store,
            time_limit,
            threads,
            workers,
            progress,
            polish=polish,
            work=work,
            allow_dirty=allow_dirty,
            regenerate=regenerate,
        )
    for line in changed:
        console.print(line)
    console.print(f"{set_name}: {len(changed)} entr{'y' if len(changed) == 1 else 'ies'} changed")
    if summary.failed:  # "0 entries changed" must not hide solver runs that crashed
        print(
            f"error: {summary.failed} of {summary.planned} solver runs failed (first: "
            f"{summary.first_error or '?'}); rerun to retry them",
            file=sys.stderr,
        )
        return 1
    return 0


def register(app: typer.Typer) -> None:
    """Add ``references``."""
    app.command("references")(one_line_errors(references_cmd))
