"""``agvbench methods``: what is registered (built-ins and installed plugins), one line each."""

from __future__ import annotations

from typing import Annotated, Any

import typer
from rich.table import Table

from bench.cli.common import console, emit_json
from bench.registry import CHANNELS, METHODS, SCHEMES


def methods_cmd(
    as_json: Annotated[
        bool, typer.Option("--json", help="Print the rows as one JSON list.")
    ] = False,
    params: Annotated[
        bool,
        typer.Option(
            "--params",
            help="List each method's own parameters instead (its parameter model's fields: "
            "what --param KEY=VALUE sets).",
        ),
    ] = False,
) -> None:
    """List the task-assignment methods, navigation schemes and channel models."""
    if params:
        _params(as_json)
        return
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


def param_rows(name: str) -> list[dict[str, Any]]:
    """The fields of method ``name``'s parameter model (none without one)."""
    from bench.registry import method

    model = method(name).param_model()
    fields = model.model_fields.items() if model is not None else ()
    return [
        {
            "method": name,
            "param": key,
            "type": getattr(info.annotation, "__name__", str(info.annotation)),
            "default": info.get_default(call_default_factory=True),
            "description": info.description or "",
        }
        for key, info in fields
    ]


def _params(as_json: bool) -> None:
    rows = [r for e in METHODS for r in param_rows(e.name)]
    if as_json:
        emit_json(rows)
        return
    table = Table(title="Method parameters (--param KEY=VALUE, or the params table of --config)")
    for col in ("method", "param", "type", "default", "description"):
        table.add_column(col)
    for r in rows:
        table.add_row(r["method"], r["param"], r["type"], str(r["default"]), r["description"])
    console.print(table)


def register(app: typer.Typer) -> None:
    """Add ``methods``."""
    app.command("methods")(methods_cmd)
