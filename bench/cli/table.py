"""``agvbench table exact | sa | sa-sets | schemes | sa-floor | sim-gap | reference-gaps |
bound-probes``: stand-alone markdown tables (the documents in docs/results/ quote them).

Each command plans its runs as a sweep of registered run kinds
(:mod:`bench.experiments.table_sweeps`), the runner executes them into a results store
(``--db FILE``: kept, and a second call resumes or reuses its finished runs; without it a
temporary store, removed after), and the table is rendered from the stored rows alone
(:mod:`bench.report`)."""

from __future__ import annotations

import json
import sys
import tempfile
from pathlib import Path
from typing import Annotated

import typer

from bench.cli.common import check_output, one_line_errors, parse_int_list, parse_names, wrote
from bench.experiments import table_sweeps as ts
from bench.experiments.files import reference_cases
from bench.experiments.plan import Sweep, expand
from bench.experiments.runner import run_sweep
from bench.experiments.store import Store
from bench.registry import method
from bench.report.bound_probes import bound_probe_table
from bench.report.exact import exact_rows, exact_table
from bench.report.gaps import reference_gap_tables
from bench.report.sa import sa_tables
from bench.report.sa_floor import episode_rows, summary, write_csv
from bench.report.sa_sets import sa_sets_tables
from bench.report.schemes import compare, gap_rows, rows_markdown, schemes_markdown
from bench.report.stored import StoredRun, stored_runs
from instances.errors import InputError
from instances.writers import write_atomic

table_app = typer.Typer(
    name="table",
    help="Markdown tables: exact models, SA/LNS quality, schemes side by side, gaps to the "
    "reference files.",
    no_args_is_help=True,
)

OutputOpt = Annotated[
    Path | None, typer.Option("-o", "--output", help="Also write the table to this file.")
]


DbOpt = Annotated[
    Path | None,
    typer.Option(
        "--db",
        help="Results store of the table's runs (kept: a rerun resumes and reuses them); "
        "default a temporary one.",
    ),
]
WorkersOpt = Annotated[int, typer.Option(min=1, help="Worker processes.")]


def _stored(sweep: Sweep, db: Path | None, workers: int) -> list[StoredRun]:
    """Run ``sweep`` into the store at ``db`` (a temporary one without) and read its finished
    runs back; a failed run ends the command (exit 1) with its first error line."""
    expand(sweep)  # every run's settings checked before a store is made
    with (
        tempfile.TemporaryDirectory(prefix="agvbench-table-") as tmp,
        Store(db or Path(tmp) / "table.sqlite") as store,
    ):
        try:
            done = run_sweep(sweep, store, workers=workers, progress=True)
        except KeyboardInterrupt:
            kept = f"the runs finished so far are kept in {db}: rerun to resume" if db else ""
            print(f"interrupted{'; ' if kept else ''}{kept}", file=sys.stderr)
            raise SystemExit(130) from None
        if done.failed:
            print(
                f"error: {done.failed} of {done.planned} runs failed (first: "
                f"{done.first_error or '?'})"
                + (f"; rerun with --db {db} to retry them" if db else ""),
                file=sys.stderr,
            )
            raise SystemExit(1)
        return stored_runs(store, sweep.name, sweep.variant)


def _write(text: str, output: Path | None) -> None:
    sys.stdout.write(text if text.endswith("\n") else text + "\n")
    if output is not None:
        write_atomic(output, text if text.endswith("\n") else text + "\n")
        wrote(output, "markdown table")


def _ints(text: str, flag: str, lo: int = 1) -> list[int]:
    """At least one value: an empty list would make an empty table, exit 0."""
    return parse_int_list(text, flag, lo)


def _optional_ints(text: str, flag: str, lo: int = 1) -> list[int]:
    """The flags whose help says '' for none."""
    return parse_int_list(text, flag, lo) if text else []


@table_app.command()
@one_line_errors
def exact(
    set_dir: Annotated[Path | None, typer.Option(help="Folder of instance files.")] = None,
    threads: Annotated[int, typer.Option(min=1, help="Solver threads.")] = 1,
    cpsat_limit: Annotated[
        float,
        typer.Option(
            help="CP-SAT deterministic budget (work units, about seconds; docs/model.md Budgets)."
        ),
    ] = 10.0,
    milp_limit: Annotated[float, typer.Option(help="MILP budget (work units).")] = 60.0,
    lines: Annotated[
        str, typer.Option(help="Generate the small preset with these line counts, e.g. 8,10.")
    ] = "",
    agents: Annotated[str, typer.Option(help="K values of generated instances.")] = "2,3,4",
    seeds: Annotated[str, typer.Option(help="Seeds of generated instances.")] = "0,1",
    db: DbOpt = None,
    workers: WorkersOpt = 1,
    output: OutputOpt = None,
) -> None:
    """CP-SAT and MILP side by side: status, makespan, bound and time per instance."""
    check_output(output, "--output")
    check_output(db, "--db")

    folder = set_dir or ts.SMALL
    if not lines and not folder.is_dir():
        raise InputError(f"{folder}: no such folder", field="--set-dir")
    cases = ts.exact_cases(
        folder,
        _optional_ints(lines, "--lines"),
        _ints(agents, "--agents"),
        _ints(seeds, "--seeds", lo=0),
    )
    runs = _stored(ts.exact_sweep(cases, threads, cpsat_limit, milp_limit), db, workers)
    for row in exact_rows(runs):
        print(" | ".join(map(str, row)), file=sys.stderr, flush=True)
    _write(exact_table(runs, threads), output)


@table_app.command()
@one_line_errors
def sa(
    set_dir: Annotated[Path | None, typer.Option(help="Folder of the small set.")] = None,
    extra_seeds: Annotated[
        str, typer.Option(help="Generated small instances, seeds (e.g. 2:5; '' for none).")
    ] = "2:5",
    sa_seeds: Annotated[int, typer.Option(min=1, help="SA runs per space and instance.")] = 5,
    first_seed: Annotated[int, typer.Option(min=0, help="SA seeds are first..first+n-1.")] = 0,
    alpha: Annotated[
        float, typer.Option(help="Cooling factor of the small-instance runs.")
    ] = 0.995,
    cpsat_limit: Annotated[
        float,
        typer.Option(
            help="CP-SAT deterministic budget (work units, about seconds; docs/model.md Budgets)."
        ),
    ] = 30.0,
    paper_seeds: Annotated[str, typer.Option(help="Paper preset seeds ('' for none).")] = "0:2",
    paper_agents: Annotated[int, typer.Option(min=1, help="K of the paper rows.")] = 60,
    db: DbOpt = None,
    workers: WorkersOpt = 1,
    output: OutputOpt = None,
) -> None:
    """SA/LNS gap to the CP-SAT optimum on small instances, and SA vs greedy on the paper
    preset."""
    check_output(output, "--output")
    check_output(db, "--db")

    folder = set_dir or ts.SMALL
    if not folder.is_dir():  # else an empty table, exit 0
        raise InputError(f"{folder}: no such folder", field="--set-dir")
    small = ts.sa_small_cases(folder, _optional_ints(extra_seeds, "--extra-seeds", lo=0))
    sweep = ts.sa_sweep(
        small,
        sa_seeds,
        first_seed,
        alpha,
        cpsat_limit,
        _optional_ints(paper_seeds, "--paper-seeds", lo=0),
        paper_agents,
    )
    _write(sa_tables(_stored(sweep, db, workers)), output)


@table_app.command()
@one_line_errors
def schemes(
    agents: Annotated[str, typer.Option(help="Fleet sizes K.")] = "10,20,30,40",
    seeds: Annotated[str, typer.Option(help="Seeds.")] = "0,1,2",
    variants: Annotated[
        str, typer.Option(help="Scheme variants: uncontrolled, local, comm, comm-s0.1, comm-s0.3.")
    ] = "uncontrolled,local,comm",
    mrta: Annotated[str, typer.Option(help="Task assignment: greedy or sa.")] = "greedy",
    db: DbOpt = None,
    workers: WorkersOpt = 1,
    output: OutputOpt = None,
) -> None:
    """Paper-preset episodes: one JSON line per episode on stderr, then mean makespan per K
    and variant."""
    check_output(output, "--output")
    check_output(db, "--db")

    names = parse_names(variants, "--variants")
    for v in names:
        if v not in ts.SCHEME_VARIANTS:
            known = ", ".join(ts.SCHEME_VARIANTS)
            raise InputError(f"unknown variant {v!r} (known: {known})", field="--variants")
    if mrta not in ("greedy", "sa"):
        raise InputError(f"unknown MRTA {mrta!r} (greedy or sa)", field="--mrta")
    ks = _ints(agents, "--agents")
    sweep = ts.schemes_sweep(ks, _ints(seeds, "--seeds", lo=0), names, mrta)
    rows = compare(_stored(sweep, db, workers), names)
    for r in rows:
        print(json.dumps(r), file=sys.stderr, flush=True)
    _write(schemes_markdown(rows, ks, names), output)


@table_app.command("sa-floor")
@one_line_errors
def sa_floor(
    agents: Annotated[str, typer.Option(help="Fleet sizes K.")] = "20,40,60,100",
    seeds: Annotated[str, typer.Option(help="Seeds (instance and episode).")] = "0:9",
    csv_out: Annotated[
        Path | None, typer.Option("--csv", help="Also write the paired rows as CSV.")
    ] = None,
    db: DbOpt = None,
    workers: WorkersOpt = 1,
    output: OutputOpt = None,
) -> None:
    """Does SA pay on the floor: paired comm episodes with SA/LNS vs greedy task assignment
    (paper preset), the makespan difference per K with a 95% t interval."""
    check_output(output, "--output")  # before minutes of episodes, not after
    check_output(db, "--db")
    if csv_out is not None:
        check_output(csv_out, "--csv")

    sweep = ts.sa_floor_sweep(_ints(agents, "--agents"), _ints(seeds, "--seeds", lo=0))
    rows = episode_rows(_stored(sweep, db, workers))
    for row in rows:
        print(row, file=sys.stderr, flush=True)
    if csv_out is not None:
        write_csv(rows, csv_out)
    _write(summary(rows), output)


@table_app.command("sa-sets")
@one_line_errors
def sa_sets(
    sets: Annotated[str, typer.Option(help="Shipped sets (instances/sets/NAME).")] = "small,medium",
    seeds: Annotated[str, typer.Option(help="SA seeds.")] = "0:9",
    db: DbOpt = None,
    workers: WorkersOpt = 1,
    output: OutputOpt = None,
) -> None:
    """SA/LNS (default parameters) on every instance of the shipped sets, each seed, against
    the sets' best known makespans (references.json): per-instance and overall gaps."""
    check_output(output, "--output")
    check_output(db, "--db")

    sweep = ts.sa_sets_sweep(parse_names(sets, "--sets"), _ints(seeds, "--seeds", lo=0))
    _write(sa_sets_tables(_stored(sweep, db, workers)), output)


@table_app.command("sim-gap")
@one_line_errors
def sim_gap(
    seeds: Annotated[str, typer.Option(help="Small-preset seeds.")] = "0,1,2",
    db: DbOpt = None,
    workers: WorkersOpt = 1,
    output: OutputOpt = None,
) -> None:
    """Small preset (K=2): CP-SAT optimum, greedy estimate and simulated makespans (online
    greedy, and the optimal plan replayed) under each scheme."""
    check_output(output, "--output")
    check_output(db, "--db")

    sweep = ts.sim_gap_sweep(_ints(seeds, "--seeds", lo=0))
    _write(rows_markdown(gap_rows(_stored(sweep, db, workers))), output)


@table_app.command("reference-gaps")
@one_line_errors
def reference_gaps(
    sets: Annotated[
        str, typer.Option(help="Shipped sets with a references.json, comma-separated.")
    ] = "small,medium,paper",
    methods: Annotated[
        str, typer.Option(help="Compared methods: registry names or package.module:attr.")
    ] = "greedy,sa",
    seed: Annotated[int, typer.Option(min=0, help="Seed of every method run.")] = 0,
    db: DbOpt = None,
    workers: WorkersOpt = 1,
    output: OutputOpt = None,
) -> None:
    """Each method's gaps to every set's references, per (K, tasks): the gap sweep's reference
    tables for one seed (agvbench sweep gap puts them in the report)."""
    check_output(output, "--output")
    check_output(db, "--db")

    names = parse_names(sets, "--sets")
    for name in names:
        if not reference_cases(name, quick=True):
            raise InputError(f"{name}: no shipped set with a references.json", field="--sets")
    chosen = parse_names(methods, "--methods")
    for m in chosen:
        method(m, "--methods")
    sweep = ts.reference_gap_sweep(names, chosen, seed)
    _write(reference_gap_tables(_stored(sweep, db, workers), chosen), output)


@table_app.command("bound-probes")
@one_line_errors
def bound_probes(
    sets: Annotated[str, typer.Option(help="Shipped sets with a references.json.")] = "paper",
    min_agents: Annotated[int, typer.Option(min=1, help="Only instances with K >= this.")] = 1,
    relax_time: Annotated[
        float, typer.Option(min=0.5, help="Seconds for the relaxation of each instance.")
    ] = 30.0,
    step: Annotated[int, typer.Option(min=1, help="Grid of the energy windows (slots).")] = 10,
    db: DbOpt = None,
    workers: WorkersOpt = 1,
    output: OutputOpt = None,
) -> None:
    """Every unproven reference entry: the best plan's travel against the route LP, and the
    largest window-energy excess of the relaxation's optimal schedule (docs/results/bounds.md)."""
    check_output(output, "--output")
    check_output(db, "--db")

    sweep = ts.bound_probe_sweep(parse_names(sets, "--sets"), min_agents, relax_time, step)
    _write(bound_probe_table(_stored(sweep, db, workers)), output)


def register(app: typer.Typer) -> None:
    """Add ``agvbench table ...``."""
    app.add_typer(table_app, name="table")
