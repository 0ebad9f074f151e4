"""``agvbench sweep`` and ``agvbench report``: run named sweeps into the results store, and
turn the store into CSV/markdown tables, PNG figures and the reproduction section."""

from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer
from pydantic import BaseModel, ConfigDict, Field
from rich.table import Table

from bench.cli.common import (
    check_output,
    console,
    emit_json,
    err_console,
    fail,
    parse_names,
    wrote,
)
from bench.cli.limits import MAX_SECONDS, MAX_WORKERS
from bench.cli.model_options import Section, model_command
from bench.config_file import validate
from bench.experiments import runner  # runner.run_sweep: tests replace it on the module
from bench.experiments.files import header
from bench.experiments.plan import expand
from bench.experiments.runner import unique
from bench.experiments.store import DEFAULT_DB, DEFAULT_LEASE_S, Store
from bench.experiments.sweeps import SWEEPS, build, get_sweep
from bench.report import ReportFiles, check_section, write_report

if TYPE_CHECKING:
    from bench.experiments.plan import Sweep
    from bench.experiments.runner import Summary

DEFAULT_OUT = Path("results") / "report"


def _list_sweeps(as_json: bool) -> None:
    rows = []
    for name, (desc, _) in SWEEPS.items():
        quick = len(unique(expand(get_sweep(name, quick=True))))
        full = len(unique(expand(get_sweep(name))))
        rows.append({"name": name, "description": desc, "runs_quick": quick, "runs_full": full})
    if as_json:
        emit_json(rows)
        return
    table = Table(title="Named sweeps")
    for col in ("name", "runs (quick)", "runs (full)", "description"):
        table.add_column(col)
    for r in rows:
        table.add_row(
            str(r["name"]), str(r["runs_quick"]), str(r["runs_full"]), str(r["description"])
        )
    console.print(table)


def _note_skipped(skipped: dict[str, int]) -> None:
    for name, n in skipped.items():
        err_console.print(
            f"note: {name}: {n} corrupted stored rows skipped (not a JSON object, no "
            "metrics, or a metric neither a finite number nor null)"
        )


def print_report(files: object) -> None:
    """Name every file of the report, on stderr (stdout may be ``--json``)."""
    assert isinstance(files, ReportFiles)
    for p in files.paths():
        wrote(p)


class SweepOptions(BaseModel):
    """How ``agvbench sweep`` runs a sweep (each field a flag, and a key of ``--options
    FILE``): the variant, the workers, the store and the report. What runs is the sweep's
    name or its experiment file (``--config FILE``)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    quick: bool = Field(False, description="Small version: each <= ~2 min.")
    workers: int = Field(
        0,
        ge=0,
        le=MAX_WORKERS,
        description="Local worker processes (0 = all cores; 1 = this process).",
    )
    scheduler: str | None = Field(
        None, description="Dask scheduler tcp://HOST:PORT instead of the local pool."
    )
    db: Path = Field(DEFAULT_DB, description="SQLite results file.")
    out: Path = Field(
        DEFAULT_OUT, description="Report directory (CSV, markdown, PNG), written after the sweep."
    )
    report: bool = Field(True, description="Write the report after the sweep.")
    mrta: str | None = Field(
        None,
        description="Task assignment in the figure sweeps' episodes: sa (SA/LNS at each "
        "batch release, the paper's method; the default), greedy (deterministic, "
        "cheaper) or any method with an online assigner (agvbench methods; "
        "package.module:attr). Default: as the sweep's file says (sa in the named ones).",
    )
    physics: str = Field(
        "paper",
        description="Floor physics of the episodes: paper, or strict (one AGV per cell, no "
        "swaps; conflicts counted as planner faults).",
    )
    methods: str | None = Field(
        None,
        description="Gap sweep: the compared methods, e.g. greedy,sa,mymod:Mine (default "
        "greedy,sa); each gets a gap column.",
    )
    channel: str | None = Field(
        None,
        description="Channel sweep: the channel model, a spec as simulate's --channel, e.g. "
        "C=60,S=2,D=2 or model=mymod:MyChannel,key=value (default C=60,S=1,D=2).",
    )
    lease: float = Field(
        DEFAULT_LEASE_S,
        gt=0,
        le=MAX_SECONDS,
        description="Seconds a claimed run stays reserved without renewal: sweeps sharing the "
        "store take over the runs of a sweep that died this long after.",
    )


OPTIONS_HELP = (
    "A TOML file (YAML with PyYAML) giving any of the options below by name (workers = 2, "
    "quick = true); flags given override it. (--config is the experiment file.)"
)


@model_command("sweep", Section(SweepOptions), file_flag="--options", file_help=OPTIONS_HELP)
def sweep(
    name: Annotated[str | None, typer.Argument(help="Sweep to run (see --list).")] = None,
    list_: Annotated[bool, typer.Option("--list", help="List the named sweeps and exit.")] = False,
    config: Annotated[
        Path | None,
        typer.Option(
            "--config",
            help="An experiment file (TOML; examples/my_experiment.toml) to run instead of a "
            "named sweep: its instances, methods, schemes, channels, seeds and metrics.",
        ),
    ] = None,
    as_json: Annotated[
        bool,
        typer.Option("--json", help="Last line printed: {planned, done, new, failed} as JSON."),
    ] = False,
    *,
    tree: dict[str, Any],
) -> None:
    """Run a named sweep or an experiment file; finished runs are skipped: it resumes."""
    if list_:
        _list_sweeps(as_json)
        return
    if name is None and config is None:
        fail("NAME: give a sweep name or --config FILE (or --list)")
        return
    if name is not None and config is not None:
        fail("--config: give a sweep name or an experiment file, not both")
    opts = validate(SweepOptions, tree)
    chosen = None if opts.methods is None else tuple(parse_names(opts.methods, "--methods"))
    spec = _planned(name, config, opts.quick, opts.mrta, opts.physics, chosen, opts.channel)
    db, out = opts.db, opts.out if opts.report else None
    check_output(db, "--db", make_parents=db == DEFAULT_DB)
    if out is not None:
        check_output(out, "--out", directory=True, make_parents=out == DEFAULT_OUT)
    try:
        summary = _run_and_report(spec, db, out, opts.workers, opts.scheduler, opts.lease)
    except KeyboardInterrupt:
        print(
            f"interrupted: the runs finished so far are kept in {db}; rerun the same "
            f"command (agvbench sweep {name or f'--config {config}'}"
            f"{' --quick' if opts.quick else ''} --db {db} ...) "
            "to resume where it stopped",
            file=sys.stderr,
        )
        raise SystemExit(130) from None
    if as_json:
        emit_json(summary.to_json())
    else:
        console.print(
            f"{spec.name} ({spec.variant}): planned {summary.planned}, done "
            f"{summary.done}, new {summary.new}, failed {summary.failed} "
            f"in {summary.elapsed_s:.1f} s; results in {db}"
        )
    if summary.failed:  # a sweep with failed runs did not produce its results
        print(
            f"error: {summary.failed} of {summary.planned} runs failed (first: "
            f"{summary.first_error or '?'}); rerun the sweep to retry them",
            file=sys.stderr,
        )
        raise SystemExit(1)


def _planned(
    name: str | None,
    config: Path | None,
    quick: bool,
    mrta: str | None,
    physics: str,
    methods: tuple[str, ...] | None,
    channel: str | None,
) -> Sweep:
    """The named sweep or the experiment file's sweep, with the command line's variants."""
    if name is not None:
        spec = get_sweep(name, quick, mrta, physics, methods, channel)
    else:
        assert config is not None
        own = header(config).name
        if own in SWEEPS:
            fail(f"--config: {config} is named {own!r}, a named sweep's; give it its own name")
        spec = build(config, quick, mrta, physics, methods, channel)
    expand(spec)  # every run's settings checked before the store is opened
    return spec


def _run_and_report(
    spec: Sweep,
    db: Path,
    out: Path | None,
    workers: int,
    scheduler: str | None,
    lease: float,
) -> Summary:
    """Run the sweep into the store at ``db``, then (``out`` given) write the report there."""
    with Store(db) as store:
        summary = runner.run_sweep(
            spec,
            store,
            workers=workers or os.cpu_count() or 1,
            scheduler=scheduler,
            progress=True,
            lease_s=lease,
        )
        if out is not None:
            files = write_report(store, out)
            _note_skipped(files.skipped)
            print_report(files)
    return summary


def report(
    db: Annotated[Path, typer.Option("--db", help="SQLite results file.")] = DEFAULT_DB,
    out: Annotated[Path, typer.Option("--out", help="Output directory.")] = DEFAULT_OUT,
    reproduction: Annotated[
        Path | None,
        typer.Option(
            "--reproduction",
            help="Also write the reproduction section into this file, between its reproduction "
            "markers if it has them (docs/benchmarks.md does).",
        ),
    ] = None,
    as_json: Annotated[
        bool, typer.Option("--json", help="Print the written paths as JSON.")
    ] = False,
) -> None:
    """Write per-sweep CSV + markdown (mean and 95% CI over seeds), PNG figures and the
    reproduction section from the results store."""
    if not db.is_file():
        fail(f"--db: {db}: no such results file")
    check_output(out, "--out", directory=True, make_parents=out == DEFAULT_OUT)
    check_output(reproduction, "--reproduction", (".md",))
    if reproduction is not None:
        check_section(reproduction)  # both markers, in order: else the file would be lost

    with Store(db, readonly=True) as store:  # a report never writes to the store
        files = write_report(store, out, reproduction=reproduction)
    _note_skipped(files.skipped)
    if as_json:
        emit_json(
            {
                "csv": [str(p) for p in files.csv],
                "markdown": [str(p) for p in files.markdown],
                "png": [str(p) for p in files.png],
                "runs_csv": [str(p) for p in files.runs_csv],
                "reproduction": str(files.reproduction),
                "skipped": files.skipped,
            }
        )
    else:
        print_report(files)


def register(app: typer.Typer) -> None:
    """Add ``sweep`` and ``report`` to the main app."""
    app.command("sweep")(sweep)
    app.command("report")(report)
