"""``agvbench methods``: what is registered (built-ins and installed plugins), one line each."""

from __future__ import annotations

from typing import Annotated

import typer
from rich.table import Table

from bench.cli.common import console, emit_json
from bench.registry import CHANNELS, METHODS, SCHEMES


def methods_cmd(
    as_json: Annotated[
        bool, typer.Option("--json", help="Print the rows as one JSON list.")
    ] = False,
) -> None:
    """List the task-assignment methods, navigation schemes and channel models."""
    rows = [
        {"kind": kind, "name": e.name, "description": e.description, "ref": e.ref}
        for kind, reg in (("method", METHODS), ("scheme", SCHEMES), ("channel", CHANNELS))
        for e in reg
    ]
    if as_json:
        emit_json(rows)
        return
    table = Table(title="Registered (plugins: package.module:attr, or entry points agvbench.*)")
    for col in ("kind", "name", "description"):
        table.add_column(col)
    for r in rows:
        table.add_row(r["kind"], r["name"], r["description"])
    console.print(table)


def register(app: typer.Typer) -> None:
    """Add ``methods``."""
    app.command("methods")(methods_cmd)
