"""``agvbench import``: instances from the literature's own data files."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from bench.cli.common import console, one_line_errors
from instances.bilge_ulusoy import write_set
from instances.errors import InputError
from instances.io import read_json

app = typer.Typer(help="Import a benchmark from its published data.", no_args_is_help=True)


def bilge_ulusoy_cmd(
    source: Annotated[Path, typer.Argument(help="bu.json (see ../shared/bu/README.md).")],
    out: Annotated[Path, typer.Option("-o", "--out", help="Folder to write the set into.")],
) -> int:
    """Write the Bilge & Ulusoy (1995) instances EX11 ... EX104, the t/p variants that
    SOURCE defines and a manifest naming the data's source."""
    try:
        rows = write_set(read_json(source), out)
    except InputError as e:
        raise InputError(str(e), field=e.field, source=e.source or str(source)) from None
    console.print(f"bu: {len(rows)} instances -> {out}")
    return 0


def register(root: typer.Typer) -> None:
    """Add ``import bilge-ulusoy``."""
    app.command("bilge-ulusoy")(one_line_errors(bilge_ulusoy_cmd))
    root.add_typer(app, name="import")
