"""The ``agvbench`` command line. Each command group lives in its own ``bench.cli`` module,
imported only when one of its commands runs or shows its own help: ``agvbench validate``
must not pay for pandas, numba and the solvers that ``sweep`` needs (1-3 s of CPU each run).
The top-level help and shell completion list the commands from :data:`COMMANDS` without
importing them; a test renders the help both ways and compares."""

from __future__ import annotations

import functools
import importlib
from difflib import get_close_matches
from types import SimpleNamespace
from typing import Any

import typer
from typer.core import TyperCommand, TyperGroup

try:  # typer >= 0.20 vendors click
    from typer import _click as click
except ImportError:  # pragma: no cover
    import click  # type: ignore[no-redef]

from bench.cli.common import run_guarded, terminate_as_exit
from bench.cli.watchdog import command_started

# command -> (module that registers it, the first paragraph of its help)
COMMANDS: dict[str, tuple[str, str]] = {
    "generate": (
        "bench.cli.instances",
        "Generate an instance file (the same flags always give the same bytes).",
    ),
    "generate-set": (
        "bench.cli.instances",
        "Rebuild (or --check) the shipped instance sets and their manifests.",
    ),
    "validate": (
        "bench.cli.instances",
        "Check an instance file (exit 0 when valid, 2 when not); with --plan also a plan.",
    ),
    "inspect": (
        "bench.cli.instances",
        "Show an instance: sizes, stations, fleet, batches, and the floor.",
    ),
    "evaluate": (
        "bench.cli.instances",
        "Estimated times of a plan (shortest paths, no interference): makespan, feasibility.",
    ),
    "plot-plan": (
        "bench.cli.plot",
        "Draw a plan as a Gantt chart: one row per AGV and one per station.",
    ),
    "solve": (
        "bench.cli.solve",
        "Solve an instance; exit 0 with a plan (optimal/feasible), 1 without one.",
    ),
    "methods": (
        "bench.cli.methods",
        "List the task-assignment methods, navigation schemes and channel models.",
    ),
    "simulate": (
        "bench.cli.simulate",
        "Run one episode and print its metrics (makespan, collisions, congestion, ...).",
    ),
    "sweep": (
        "bench.cli.sweep",
        "Run a named sweep; finished runs are skipped, so an interrupted sweep resumes.",
    ),
    "report": (
        "bench.cli.sweep",
        "Write per-sweep CSV + markdown (mean and 95% CI over seeds), PNG figures and the\n"
        "reproduction section from the results store.",
    ),
    "demo": (
        "bench.cli.demo",
        "Solve a paper instance (greedy, SA), then run the quick gap and fig5 sweeps.",
    ),
    "mapd": (
        "bench.cli.mapd",
        "Run the pickup-and-delivery task stream; report service time, makespan, runtime.",
    ),
    "references": (
        "bench.cli.references",
        "Solve every instance of SET (resumable through the results store) and improve\n"
        "instances/sets/SET/references.json and its plans; print the entries that changed.",
    ),
    "site": (
        "bench.cli.site",
        "Write a static HTML site of the reference sets, their plans and the figures.",
    ),
    "channel": (
        "bench.cli.channel",
        "Contention-based multi-link ALOHA uplink: closed form, Monte Carlo, traces.",
    ),
    "import": (
        "bench.cli.importers",
        "Import a benchmark from its published data.",
    ),
    "table": (
        "bench.cli.table",
        "Markdown tables: exact models, SA/LNS quality, schemes side by side, gaps to the "
        "reference files.",
    ),
}

# every command module, in help order; one not named in COMMANDS is imported for any listing
COMMAND_MODULES: tuple[str, ...] = tuple(dict.fromkeys(m for m, _ in COMMANDS.values()))


class LazyGroup(TyperGroup):
    """A typer group that imports a command's module on first use of the command."""

    _listing = False  # True while the help or a completion lists the commands
    _loaded_unlisted: frozenset[str] = frozenset()

    def list_commands(self, ctx: click.Context) -> list[str]:
        self._load_unlisted()  # the order does not depend on what was loaded first
        return [*(n for n in self.commands if n not in COMMANDS), *COMMANDS]

    def get_command(self, ctx: click.Context, cmd_name: str) -> click.Command | None:
        if cmd_name in self.commands or cmd_name not in COMMANDS:
            if cmd_name not in self.commands:
                self._load_unlisted()
            return self.commands.get(cmd_name)
        if self._listing:
            return TyperCommand(cmd_name, help=COMMANDS[cmd_name][1])
        self._load(COMMANDS[cmd_name][0], only=cmd_name)
        return self.commands.get(cmd_name)

    def _load(self, module: str, only: str | None = None) -> None:
        """Add the module's commands; ``only``: just that one (typer builds a command from
        its signature, 0.05-0.1 s for a module of several wide ones)."""
        sub = typer.Typer()
        importlib.import_module(module).register(sub)
        from bench.cli.limits import bound_commands

        info = next((i for i in sub.registered_commands if only and i.name == only), None)
        if only is not None and info is not None:  # built as typer.main.get_group builds it
            cmd = typer.main.get_command_from_info(
                info,
                pretty_exceptions_short=sub.pretty_exceptions_short,
                rich_markup_mode=sub.rich_markup_mode,
            )
            bound_commands(SimpleNamespace(commands={only: cmd}))  # as for a whole module
            self.commands[only] = cmd
            return
        group = typer.main.get_group(sub)
        bound_commands(group)  # every numeric flag's documented range, checked before any work
        for name, cmd in group.commands.items():
            self.commands.setdefault(name, cmd)

    def _load_unlisted(self) -> None:
        """Modules added to COMMAND_MODULES without a COMMANDS entry (loaded eagerly)."""
        listed = {m for m, _ in COMMANDS.values()}
        for module in COMMAND_MODULES:
            if module not in listed and module not in self._loaded_unlisted:
                self._loaded_unlisted |= {module}
                self._load(module)

    def load_all(self) -> LazyGroup:
        """Import every command (the CLI fuzz test walks them all)."""
        for module in COMMAND_MODULES:
            self._load(module)
        return self

    def format_help(self, ctx: click.Context, formatter: click.HelpFormatter) -> None:
        self._listing = True
        try:
            super().format_help(ctx, formatter)
        finally:
            self._listing = False

    def shell_complete(self, ctx: click.Context, incomplete: str) -> list[Any]:
        self._listing = True
        try:
            return super().shell_complete(ctx, incomplete)
        finally:
            self._listing = False

    def resolve_command(
        self, ctx: click.Context, args: list[str]
    ) -> tuple[str | None, click.Command | None, list[str]]:
        """As typer's, with the suggestions drawn from every command, loaded or not."""
        try:
            return self._click_resolve_command(ctx, args)
        except click.exceptions.UsageError as e:
            matches = get_close_matches(args[0], self.list_commands(ctx)) if args else []
            if matches:
                alike = ", ".join(map(repr, matches))
                e.message = f"{e.message.rstrip('.')}. Did you mean {alike}?"
            raise


app = typer.Typer(
    name="agvbench",
    cls=LazyGroup,
    help="Benchmark suite for online AGV fleet scheduling: instances, exact models, "
    "heuristics, floor simulator, wireless channel and sweeps.",
    no_args_is_help=True,
    pretty_exceptions_enable=False,
)


def _version() -> str:
    from importlib.metadata import version as _v

    return _v("agvbench")


def _print_version(value: bool) -> None:
    if value:
        print(f"agvbench {_version()}")
        raise typer.Exit()


@app.callback()
def _root(
    show_version: bool = typer.Option(
        False,
        "--version",
        is_eager=True,
        expose_value=True,
        callback=_print_version,
        help="Print the agvbench version and exit.",
    ),
) -> None:
    """Benchmark suite for online AGV fleet scheduling: instances, exact models, heuristics,
    floor simulator, wireless channel and sweeps."""


@app.command()
def version(
    as_json: bool = typer.Option(
        False,
        "--json",
        help="One JSON object: agvbench's code version and those of Python, OR-Tools, "
        "HiGHS, Pyomo, numpy, scipy, numba, pandas, pettingzoo.",
    ),
) -> None:
    """Print the agvbench version (with --json: every version a result depends on)."""
    if as_json:
        import json

        from bench.versions import versions

        print(json.dumps(versions(), sort_keys=True))
        return
    print(_version())


@functools.cache
def command() -> LazyGroup:
    """The click group, built once: typer rebuilds it from every signature on each ``app()``
    call (0.15 s), which the tests' thousand in-process calls paid each time."""
    group = typer.main.get_command(app)
    assert isinstance(group, LazyGroup)
    return group


def main(argv: list[str] | None = None) -> int:
    """Entry point: bad input becomes one line on stderr and exit code 2, never a traceback.
    As the ``agvbench`` program (no ``argv``), SIGTERM unwinds like Ctrl-C, so every writer's
    temporary file is removed (instances.writers)."""
    command_started(program=argv is None)
    if argv is None:
        terminate_as_exit()
    return run_guarded(lambda: command().main(args=argv, standalone_mode=False))
