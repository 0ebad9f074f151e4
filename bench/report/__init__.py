"""Reports from the results store: per sweep a CSV, a markdown table and a PNG figure, plus the
reproduction section (the paper's claims beside our numbers).

Parts: :mod:`~bench.report.aggregate` (mean and 95% CI per grid point),
:mod:`~bench.report.tables` (markdown), :mod:`~bench.report.figures` (PNG),
:mod:`~bench.report.claims` with the paper's numbers in :mod:`~bench.report.paper`; and the
stand-alone tables of ``agvbench table`` (:mod:`~bench.report.exact`, :mod:`~bench.report.sa`,
:mod:`~bench.report.schemes`, ...: rendered from the stored runs of the sweeps of
:mod:`bench.experiments.table_sweeps`, read by :mod:`~bench.report.stored`) and ``agvbench
channel repro`` (:mod:`~bench.report.channel`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from bench.experiments.store import Store
from bench.experiments.sweeps import SWEEPS
from bench.report.aggregate import SweepData, sweep_data
from bench.report.claims import reproduction_markdown
from bench.report.figures import draw
from bench.report.tables import markdown
from instances.errors import InputError
from instances.writers import write_atomic


@dataclass
class ReportFiles:
    """Paths written by :func:`write_report`."""

    csv: list[Path]
    markdown: list[Path]
    png: list[Path]
    reproduction: Path | None
    skipped: dict[str, int] = field(default_factory=dict)  # sweep -> corrupted rows left out
    runs_csv: list[Path] = field(default_factory=list)  # one row per run, beside each table
    spliced: Path | None = None  # the file given as ``reproduction`` (section replaced)

    def paths(self) -> list[Path]:
        """Every file written, in the order a user reads them."""
        extra = [p for p in (self.reproduction, self.spliced) if p is not None]
        return [*self.markdown, *self.csv, *self.runs_csv, *self.png, *extra]


def write_report(
    store: Store, out: Path, reproduction: Path | None = None, sweeps: list[str] | None = None
) -> ReportFiles:
    """Write every stored sweep's CSV, markdown and PNG into ``out``, and the reproduction
    section into ``out/reproduction.md`` (and ``reproduction`` if given)."""
    out.mkdir(parents=True, exist_ok=True)
    files = ReportFiles([], [], [], None)
    datas: dict[str, SweepData] = {}
    names = sweeps or stored_names(store)
    for name in names:
        data = sweep_data(store, name)
        if data is None or not len(data.runs):
            continue
        datas[name] = data
        if data.skipped:
            files.skipped[name] = data.skipped
        csv = out / f"{name}.csv"
        write_atomic(csv, data.table.to_csv(index=False))
        write_atomic(out / f"{name}_runs.csv", data.runs.to_csv(index=False))
        files.runs_csv.append(out / f"{name}_runs.csv")
        md = out / f"{name}.md"
        write_atomic(md, markdown(data))
        files.csv.append(csv)
        files.markdown.append(md)
        png = draw(data, out / f"{name}.png")
        if png is not None:
            files.png.append(png)
    text = reproduction_markdown(datas)
    target = out / "reproduction.md"
    write_atomic(target, text)
    if reproduction is not None:
        splice_section(reproduction, text)
        files.spliced = reproduction
    files.reproduction = target
    return files


def stored_names(store: Store) -> list[str]:
    """The named sweeps in the store, then the experiment files' (in the order planned)."""
    named = [n for n in SWEEPS if store.latest_variant(n) is not None]
    others = [r[0] for r in reversed(store.sweeps()) if r[0] not in SWEEPS]
    return named + list(dict.fromkeys(others))


SECTION_BEGIN = "<!-- reproduction:begin (written by agvbench report; do not edit) -->"
SECTION_END = "<!-- reproduction:end -->"


def check_section(path: Path) -> str:
    """The text of ``path`` if the reproduction section can go into it: a new file, or one
    with each marker once, begin before end. Anything else would lose the file's content,
    so it is an InputError (checked before any work)."""
    if not path.exists():
        return ""
    try:
        old = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as e:
        raise InputError(f"{path}: cannot read it: {e}", field="--reproduction") from None
    begin, end = old.count(SECTION_BEGIN), old.count(SECTION_END)
    if begin != 1 or end != 1 or old.index(SECTION_BEGIN) > old.index(SECTION_END):
        raise InputError(
            f"{path} needs the lines {SECTION_BEGIN} and {SECTION_END}, once each and in this "
            f"order (found {begin} and {end}); the section goes between them",
            field="--reproduction",
        )
    return old


def splice_section(path: Path, text: str) -> None:
    """Write ``text`` between the reproduction markers of ``path`` (the rest of the file is
    kept, e.g. docs/benchmarks.md's protocol); a new file gets the markers around it."""
    old = check_section(path) or f"{SECTION_BEGIN}\n{SECTION_END}\n"
    head, rest = old.split(SECTION_BEGIN, 1)
    tail = rest.split(SECTION_END, 1)[1]
    write_atomic(path, f"{head}{SECTION_BEGIN}\n{text.rstrip()}\n{SECTION_END}{tail}")
