"""``agvbench site``: the reference sets as a static HTML site (no server, no network).

``index.html`` lists the sets and the reproduction figures; each set has a page with its
reference table (instance, K, tasks, best, bound, status, gap, method, code version, and
links to the instance and plan JSON, copied beside the pages); each instance has a page with
its floor picture (when it has a grid) and the Gantt chart of its best plan. With a results
store, ``store.html`` holds the tables ``agvbench report`` writes (the gap tables among them).
"""

from __future__ import annotations

import html
import shutil
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from bench.experiments.store import Store
from bench.experiments.sweeps import SWEEPS
from bench.references import load_references
from bench.report.aggregate import sweep_data
from bench.report.gantt import draw_gantt
from bench.report.tables import markdown
from instances.build_sets import MANIFEST, PLAN_SUFFIX, SETS_DIR
from instances.evaluate import evaluate
from instances.io import load_instance, read_json, read_plan_file
from instances.model import Instance
from sim.animate import floor_image

FIGURES = Path(__file__).resolve().parents[1] / "docs" / "figures"
CSS = """
body { font-family: sans-serif; margin: 2em auto; max-width: 75em; color: #222; }
table { border-collapse: collapse; margin: 1em 0; font-size: 0.9em; }
th, td { border: 1px solid #bbb; padding: 0.25em 0.6em; text-align: right; }
th { background: #eee; } td.l, th.l { text-align: left; }
img { max-width: 100%; border: 1px solid #ddd; }
.optimal { color: #176117; } .bounded, .feasible { color: #8a5a00; }
nav { margin-bottom: 1em; } code { background: #f4f4f4; padding: 0 0.2em; }
"""


@dataclass(frozen=True)
class Row:
    """One instance of a set, with its reference entry and best plan if the set has them."""

    name: str
    file: Path
    agents: int
    tasks: int
    ref: dict[str, Any] | None
    plan: Path | None


def set_rows(set_dir: Path) -> list[Row]:
    """The set's instances in manifest order, with their references and plans."""
    refs = load_references(set_dir)
    out = []
    for f in read_json(set_dir / MANIFEST)["files"]:
        name = f["file"].removesuffix(".json")
        plan = set_dir / f"{name}.best{PLAN_SUFFIX}"
        out.append(
            Row(
                name,
                set_dir / f["file"],
                f["agents"],
                f["tasks"],
                refs.get(name),
                plan if plan.is_file() else None,
            )
        )
    return out


def ref_gap(ref: dict[str, Any] | None) -> float | None:
    """The reference's own gap, (best - bound) / best (bench.references' definition)."""
    if not ref or ref.get("lower_bound") is None or not ref.get("best_makespan"):
        return None
    return (ref["best_makespan"] - ref["lower_bound"]) / ref["best_makespan"]


def has_grid(inst: Instance) -> bool:
    """An instance drawn as a floor: one with a cell grid (a distance-matrix floor has none)."""
    return inst.width > 0 and inst.height > 0


def page(title: str, body: str, up: str = "") -> str:
    nav = f'<nav><a href="{up}index.html">all sets</a></nav>' if up else ""
    return (
        f'<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
        f"<title>{html.escape(title)}</title>"
        f'<link rel="stylesheet" href="{up}style.css"></head>\n<body>{nav}'
        f"<h1>{html.escape(title)}</h1>\n{body}\n</body></html>\n"
    )


def table(heads: list[str], rows: list[list[str]], left: int = 1) -> str:
    """Cells are HTML already (escape text before); the first ``left`` columns align left."""

    def cls(i: int) -> str:
        return ' class="l"' if i < left else ""

    head = "".join(f"<th{cls(i)}>{h}</th>" for i, h in enumerate(heads))
    thead = f"<thead><tr>{head}</tr></thead>" if any(heads) else ""
    body = "".join(
        "<tr>" + "".join(f"<td{cls(i)}>{c}</td>" for i, c in enumerate(r)) + "</tr>\n" for r in rows
    )
    return f"<table>{thead}<tbody>\n{body}</tbody></table>"


class Site:
    """Writes the pages into ``out``; ``written`` lists every file."""

    def __init__(self, out: Path, pictures: bool = True) -> None:
        self.out = out
        self.pictures = pictures
        self.written: list[Path] = []

    def write(self, rel: str, text: str) -> None:
        path = self.out / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
        self.written.append(path)

    def copy(self, src: Path, rel: str) -> None:
        path = self.out / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(src, path)
        self.written.append(path)

    def draw(self, rel: str, make: Callable[[Path], object]) -> None:
        path = self.out / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        make(path)
        self.written.append(path)


def build_site(
    out: Path,
    sets: list[str],
    root: Path = SETS_DIR,
    store: Path | None = None,
    figures: Path | None = FIGURES,
    pictures: bool = True,
    on_page: Callable[[str], None] | None = None,
) -> list[Path]:
    """Write the site; returns every file written. ``pictures=False`` skips the PNGs."""
    site = Site(out, pictures)
    site.write("style.css", CSS)
    summaries = []
    for name in sets:
        rows = set_rows(root / name)
        summaries.append((name, read_json(root / name / MANIFEST).get("description", ""), rows))
        _set_pages(site, name, rows, on_page)
    figs = sorted(figures.glob("*.png")) if figures is not None and figures.is_dir() else []
    for f in figs:
        site.copy(f, f"figures/{f.name}")
    if store is not None:
        site.write("store.html", _store_page(store))
    site.write("index.html", _index(summaries, figs, store is not None))
    return site.written


def _index(summaries: list[tuple[str, str, list[Row]]], figs: list[Path], store: bool) -> str:
    rows = []
    for name, desc, rs in summaries:
        refs = [r for r in rs if r.ref]
        optimal = sum(r.ref is not None and r.ref.get("status") == "optimal" for r in rs)
        rows.append([
            f'<a href="{name}/index.html">{html.escape(name)}</a>', html.escape(desc),
            str(len(rs)), f"{len(refs)} ({optimal} optimal)" if refs else "none",
        ])  # fmt: skip
    body = [
        "<p>Reference sets of agvbench: each instance's best known makespan, its lower bound and "
        "how they were found, with the instance and plan files. Built by "
        "<code>agvbench site</code>.</p>",
        table(["set", "description", "instances", "references"], rows, left=2),
    ]
    if store:
        body.append('<p><a href="store.html">Tables of the results store</a> (gap tables).</p>')
    if figs:
        body.append("<h2>Reproduction figures</h2><p>From <code>agvbench report</code> "
                    "(docs/benchmarks.md says how each was made).</p>")  # fmt: skip
        body += [
            f'<figure><img src="figures/{f.name}" alt="{f.stem}"><figcaption>{f.name}'
            "</figcaption></figure>"
            for f in figs
        ]
    return page("agvbench reference sets", "\n".join(body))


def _set_pages(
    site: Site, name: str, rows: list[Row], on_page: Callable[[str], None] | None
) -> None:
    cells = []
    for r in rows:
        ref, gap = r.ref or {}, ref_gap(r.ref)
        status = html.escape(str(ref.get("status", "-")))
        plan = f'<a href="data/{r.plan.name}">plan</a>' if r.plan else "-"
        cells.append(
            [
                f'<a href="{r.name}.html">{html.escape(r.name)}</a>',
                str(r.agents),
                str(r.tasks),
                str(ref.get("best_makespan", "-")),
                _num(ref.get("lower_bound")),
                f'<span class="{status}">{status}</span>',
                "-" if gap is None else f"{100 * gap:.1f}%",
                html.escape(str(_made(ref, "method"))),
                html.escape(str(_made(ref, "agvbench"))),
                f'<a href="data/{r.file.name}">instance</a> {plan}',
            ]
        )
        site.copy(r.file, f"{name}/data/{r.file.name}")
        if r.plan:
            site.copy(r.plan, f"{name}/data/{r.plan.name}")
        _instance_page(site, name, r)
        if on_page is not None:
            on_page(f"{name}/{r.name}")
    heads = ["instance", "K", "tasks", "best", "bound", "status", "gap", "method",
             "code version", "files"]  # fmt: skip
    note = (
        "<p>best: the best known makespan (slots); bound: a proven lower bound; gap = (best - "
        "bound) / best; status optimal when they meet.</p>"
        if any(r.ref for r in rows)
        else "<p>This set has no reference values yet.</p>"
    )
    site.write(f"{name}/index.html", page(f"Set {name}", note + table(heads, cells), up="../"))


def _made(ref: dict[str, Any], key: str, side: str = "plan") -> Any:
    """``key`` of a reference entry's plan (or bound) provenance: ``method``, or ``agvbench``
    for the code version (bench.references: plan_provenance, bound_provenance)."""
    prov = ref.get(f"{side}_provenance") or {}
    return (prov.get("versions") or {}).get(key, "-") if key == "agvbench" else prov.get(key, "-")


def _num(x: Any) -> str:
    return "-" if x is None else f"{x:g}"


def _instance_page(site: Site, set_name: str, r: Row) -> None:
    inst = load_instance(r.file)
    facts = [
        ["AGVs", str(inst.n_agents)], ["tasks", str(inst.n_tasks)],
        ["batches", str(len(inst.batches))], ["stations", str(inst.n_stations)],
        ["best", str((r.ref or {}).get("best_makespan", "-"))],
        ["bound", _num((r.ref or {}).get("lower_bound"))],
        ["status", html.escape(str((r.ref or {}).get("status", "-")))],
        ["method", html.escape(str(_made(r.ref or {}, "method")))],
        ["bound method", html.escape(str(_made(r.ref or {}, "method", "bound")))],
    ]  # fmt: skip
    links = f'<a href="data/{r.file.name}">instance JSON</a>'
    if r.plan:
        links += f' · <a href="data/{r.plan.name}">best plan JSON</a>'
    body = [table(["", ""], facts), f"<p>{links}</p>"]
    if site.pictures and has_grid(inst):
        rel = f"{set_name}/img/{r.name}.floor.png"
        site.draw(rel, lambda p: _floor_png(inst, p))
        body.append(f'<h2>Floor</h2><img src="img/{r.name}.floor.png" alt="floor of {r.name}">')
    elif site.pictures:
        body.append("<p>No floor picture: this instance has no grid.</p>")
    if r.plan is not None and site.pictures:
        sched = evaluate(inst, read_plan_file(r.plan, inst).plan)
        rel = f"{set_name}/img/{r.name}.gantt.png"
        site.draw(rel, lambda p: draw_gantt(inst, sched, p, f"{r.name}, best plan"))
        body.append(
            f'<h2>Best plan</h2><img src="img/{r.name}.gantt.png" alt="Gantt chart of the best '
            f'plan of {r.name}">'
        )
    site.write(f"{set_name}/{r.name}.html", page(r.name, "\n".join(body), up="../"))


def _floor_png(inst: Instance, path: Path) -> None:
    from PIL import Image

    Image.fromarray(floor_image(inst)).save(path)


def _store_page(db: Path) -> str:
    """The markdown tables ``agvbench report`` writes for each stored sweep, as HTML."""
    parts = [f"<p>Results store <code>{html.escape(str(db))}</code>.</p>"]
    with Store(db, readonly=True) as store:
        for name in SWEEPS:
            if store.latest_variant(name) is None:
                continue
            data = sweep_data(store, name)
            if data is not None and len(data.runs):
                parts.append(f"<h2>{html.escape(name)}</h2>\n{md_to_html(markdown(data))}")
    return page("Results store", "\n".join(parts), up="")


def md_to_html(md: str) -> str:
    """The subset of markdown the report writes: headings, pipe tables, paragraphs."""
    out: list[str] = []
    block: list[list[str]] = []

    def flush() -> None:
        if block:
            rule = [i for i, r in enumerate(block) if all(set(c) <= set(":- ") for c in r)]
            heads, rows = (block[0], block[2:]) if rule == [1] else ([], block)
            esc = [[html.escape(c) for c in r] for r in rows]
            out.append(table([html.escape(h) for h in heads], esc) if heads else table([], esc))
            block.clear()

    for line in md.splitlines():
        s = line.strip()
        if s.startswith("|"):
            block.append([c.strip() for c in s.strip("|").split("|")])
            continue
        flush()
        if s.startswith("#"):
            level = min(6, len(s) - len(s.lstrip("#")) + 1)
            out.append(f"<h{level}>{html.escape(s.lstrip('#').strip())}</h{level}>")
        elif s:
            out.append(f"<p>{html.escape(s)}</p>")
    flush()
    return "\n".join(out)
