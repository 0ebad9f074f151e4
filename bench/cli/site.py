"""``agvbench site``: the reference sets as a static HTML site (bench/site.py)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

import typer

from bench.cli.common import check_output, err_console, one_line_errors, parse_names, wrote
from bench.experiments.progress import LineProgress, every_s, is_terminal
from bench.experiments.store import Store
from bench.site import build_site
from instances.build_sets import MANIFEST, SETS_DIR
from instances.errors import InputError
from instances.io import read_json
from instances.writers import atomic_dir


def site_cmd(
    out: Annotated[Path, typer.Option("--out", help="Directory to write the site into.")],
    sets: Annotated[
        str | None,
        typer.Option("--sets", help="Sets to include, e.g. small,medium (default: every set)."),
    ] = None,
    store: Annotated[
        Path | None,
        typer.Option("--store", help="Results store whose tables (gap tables) to add."),
    ] = None,
    root: Annotated[
        Path | None, typer.Option(help="Directory of the sets (default: shipped).")
    ] = None,
    pictures: Annotated[
        bool, typer.Option(help="Draw the floor pictures and Gantt charts (PNG).")
    ] = True,
) -> None:
    """Write a static HTML site of the reference sets, their plans and the figures.

    Open DIR/index.html in a browser: no server and no network are needed.
    """
    base = root or SETS_DIR
    if not base.is_dir():
        raise InputError(f"{base}: no such directory of sets", field="--root")
    known = (
        sorted(p.name for p in base.iterdir() if (p / MANIFEST).is_file()) if base.is_dir() else []
    )
    chosen = known if sets is None else parse_names(sets, "--sets")
    for name in chosen:
        if name not in known:
            raise InputError(f"unknown set {name!r} (choose {', '.join(known)})", field="--sets")
    if store is not None:
        _check_store(store)
    check_output(out, "--out", directory=True, make_parents=True)
    total = sum(len(read_json(base / n / MANIFEST)["files"]) for n in chosen)
    # built beside --out and moved in at the end: a failure leaves no half site (nor folders)
    with _progress() as bar, atomic_dir(out) as tmp:
        job = bar.add_task("site", total=total)
        files = build_site(tmp, chosen, base, store, pictures=pictures,
                           on_page=lambda _p: bar.update(job, advance=1))  # fmt: skip
    wrote(out / "index.html", f"site: {len(files)} files under {out}")


def _check_store(store: Path) -> None:
    """Before any work: ``--store`` must be a results store this version reads."""
    if not store.is_file():
        raise InputError(f"{store}: no such results file", field="--store")
    try:
        with Store(store, readonly=True):
            pass
    except InputError as e:
        raise InputError(str(e), field="--store", source=e.source) from None


def _progress() -> Any:
    """rich's bar on a terminal, else a line every few seconds (instance pages written)."""
    import sys

    from rich.progress import Progress

    if is_terminal(sys.stderr):
        return Progress(console=err_console.get(), transient=True)
    return LineProgress(every_s(), unit="pages")


def register(app: typer.Typer) -> None:
    """Add ``site``."""
    app.command("site")(one_line_errors(site_cmd))
