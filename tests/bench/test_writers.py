"""Writers that lose nothing (issue 28): no writer replaces a FIFO, a device, a directory or
the command's own input; every writer is atomic with the user's umask; temporary files are
removed on every exit path and reported by ``generate-set --check``; ``--reproduction`` only
with both markers in order.

Never the real /dev/null: a FIFO made under tmp_path stands in for every special file (a
rename over it is what replaced /dev/null when run as root)."""

from __future__ import annotations

import os
import stat
from pathlib import Path

import pytest

from tests.bench.conftest import SETS, Runner, assert_one_line_error

SMALL = SETS / "small" / "small-s0-k2-m4.json"


@pytest.fixture
def fifo(tmp_path: Path) -> Path:
    p = tmp_path / "pipe.json"
    os.mkfifo(p)
    return p


def _fifo_named(tmp_path: Path, name: str) -> Path:
    p = tmp_path / name
    os.mkfifo(p)
    return p


@pytest.mark.parametrize(
    ("argv", "name"),
    [
        (("generate", "--preset", "small", "-o", "{p}"), "x.json"),
        (("solve", str(SMALL), "-o", "{p}"), "x.json"),
        (("simulate", str(SMALL), "--mrta", "greedy", "--events", "{p}"), "x.jsonl"),
        (("simulate", str(SMALL), "--mrta", "greedy", "--animate", "{p}"), "x.gif"),
        (("channel", "trace", "-K", "3", "--slots", "10", "-o", "{p}"), "x.npz"),
        (("channel", "analytic", "-K", "2:4", "--csv", "{p}"), "x.csv"),
        (("channel", "analytic", "-K", "2:4", "--plot", "{p}"), "x.png"),
        (("table", "sim-gap", "-o", "{p}"), "x.md"),
        (("sweep", "smoke", "--quick", "--no-report", "--db", "{p}"), "x.sqlite"),
        (("report", "--db", "{p}"), "x.sqlite"),
    ],
)
def test_no_writer_replaces_a_fifo(
    cli: Runner, tmp_path: Path, argv: tuple[str, ...], name: str
) -> None:
    p = _fifo_named(tmp_path, name)
    r = cli(*(a.format(p=p) for a in argv))
    assert r.code == 2, r.err
    assert len(r.err.strip().splitlines()) == 1 and "Traceback" not in r.err
    assert stat.S_ISFIFO(os.stat(p).st_mode)  # still the FIFO
    assert sorted(x.name for x in tmp_path.iterdir()) == [name]


def test_atomic_writers_refuse_special_files_themselves(fifo: Path) -> None:
    from instances.errors import InputError
    from instances.writers import write_atomic

    with pytest.raises(InputError, match="is a FIFO"):
        write_atomic(fifo, "x")
    assert stat.S_ISFIFO(os.stat(fifo).st_mode)


@pytest.mark.parametrize(
    "argv",
    [
        ("solve", "{x}", "--method", "greedy", "-o", "{x}"),
        ("solve", "{x}", "--method", "greedy", "-o", "{link}"),
        ("simulate", "{x}", "--mrta", "greedy", "--events", "{x}"),
    ],
)
def test_a_command_never_overwrites_its_own_input(
    cli: Runner, tmp_path: Path, argv: tuple[str, ...]
) -> None:
    x = tmp_path / "inst.json"
    x.write_bytes(SMALL.read_bytes())
    (tmp_path / "link.json").symlink_to(x)
    r = cli(*(a.format(x=x, link=tmp_path / "link.json") for a in argv))
    assert_one_line_error(r, "own input")
    assert x.read_bytes() == SMALL.read_bytes()


def test_generate_does_not_replace_a_plan(cli: Runner, tmp_path: Path) -> None:
    plan = tmp_path / "plan.json"
    assert cli("solve", SMALL, "--method", "greedy", "-o", plan).code == 0
    before = plan.read_bytes()
    r = cli("generate", "--preset", "small", "-o", plan)
    assert_one_line_error(r, "agvbench-plan file", "not replaced")
    assert plan.read_bytes() == before
    inst = tmp_path / "inst.json"  # the same kind is replaced, as asked
    assert cli("generate", "--preset", "small", "-o", inst).code == 0
    assert cli("generate", "--preset", "small", "--seed", "4", "-o", inst).code == 0


def test_written_files_get_the_users_umask(cli: Runner, tmp_path: Path) -> None:
    old = os.umask(0o027)
    try:
        out = tmp_path / "x.json"
        assert cli("generate", "--preset", "small", "-o", out).code == 0
        assert stat.S_IMODE(out.stat().st_mode) == 0o640
        os.umask(0o002)
        plan = tmp_path / "plan.json"
        assert cli("solve", out, "--method", "greedy", "-o", plan).code == 0
        assert stat.S_IMODE(plan.stat().st_mode) == 0o664
        os.chmod(plan, 0o600)  # a replaced file keeps its own mode
        assert cli("solve", out, "--method", "greedy", "-o", plan).code == 0
        assert stat.S_IMODE(plan.stat().st_mode) == 0o600
    finally:
        os.umask(old)


def test_a_failed_write_leaves_the_old_file_and_no_temporary(tmp_path: Path) -> None:
    from instances.writers import atomic_path

    target = tmp_path / "t.csv"
    target.write_text("old\n")
    with pytest.raises(KeyboardInterrupt), atomic_path(target) as tmp:
        tmp.write_text("half")
        raise KeyboardInterrupt  # a kill mid-write (Ctrl-C; SIGTERM unwinds the same way)
    assert target.read_text() == "old\n"
    assert [p.name for p in tmp_path.iterdir()] == ["t.csv"]


KILLED_MID_WRITE = """
import os, signal, sys, time
from bench.cli.common import terminate_as_exit
from instances.writers import atomic_path

terminate_as_exit()
with atomic_path(sys.argv[1]) as tmp:
    tmp.write_text("half")
    os.kill(os.getpid(), signal.SIGTERM)
    time.sleep(3600)
"""


def test_sigterm_mid_write_leaves_the_old_file_and_no_temporary(tmp_path: Path) -> None:
    import signal
    import subprocess
    import sys

    target = tmp_path / "t.csv"
    target.write_text("old\n")
    r = subprocess.run([sys.executable, "-c", KILLED_MID_WRITE, str(target)], timeout=900)
    assert r.returncode == 128 + signal.SIGTERM
    assert target.read_text() == "old\n"
    assert [p.name for p in tmp_path.iterdir()] == ["t.csv"]


@pytest.mark.parametrize(
    "writer",
    ["events", "trace-npz", "trace-csv", "table", "report"],
)
def test_in_place_writers_are_atomic(
    cli: Runner, tmp_path: Path, writer: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Each writer that used to write in place now renames a complete temporary file over
    the target: the target's inode changes and nothing else is left beside it."""
    paths = {
        "events": ("x.jsonl", ("simulate", SMALL, "--mrta", "greedy", "--events")),
        "trace-npz": ("x.npz", ("channel", "trace", "-K", "3", "--slots", "10", "-o")),
        "trace-csv": ("x.csv", ("channel", "trace", "-K", "3", "--slots", "10", "-o")),
        "table": ("x.md", ("table", "reference-gaps", "--sets", "small", "-o")),
        "report": ("rep", None),
    }
    name, argv = paths[writer]
    target = tmp_path / name
    if argv is None:  # report: every file of the report directory
        db = tmp_path / "s.sqlite"
        assert (
            cli("sweep", "smoke", "--quick", "--workers", "1", "--db", db, "--no-report").code == 0
        )
        assert cli("report", "--db", db, "--out", target).code == 0
        inodes = {p.name: p.stat().st_ino for p in target.iterdir()}
        assert cli("report", "--db", db, "--out", target).code == 0
        assert all(p.stat().st_ino != inodes[p.name] for p in target.iterdir())
        assert not [p for p in target.iterdir() if p.suffix == ".tmp"]
        return
    target.write_text("old\n")
    ino = target.stat().st_ino
    r = cli(*argv, target)
    assert r.code == 0, r.err
    assert target.stat().st_ino != ino and target.read_text(errors="replace") != "old\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == [name]


def test_generate_set_check_reports_leftover_temporary_files(cli: Runner, tmp_path: Path) -> None:
    import shutil

    root = tmp_path / "sets"
    shutil.copytree(SETS / "small", root / "small")
    assert cli("generate-set", "--set", "small", "--check", "--root", root).code == 0
    (root / "small" / ".references.json.abc123.tmp").write_text("{")
    r = cli("generate-set", "--set", "small", "--check", "--root", root)
    assert r.code == 1
    assert ".references.json.abc123.tmp: a temporary file left by a killed writer" in r.out + r.err


# ------------------------------------------------------------------ --reproduction
def _store(cli: Runner, tmp_path: Path) -> Path:
    db = tmp_path / "s.sqlite"
    assert cli("sweep", "smoke", "--quick", "--workers", "1", "--db", db, "--no-report").code == 0
    return db


BEGIN = "<!-- reproduction:begin (written by agvbench report; do not edit) -->"
END = "<!-- reproduction:end -->"


@pytest.mark.parametrize(
    "text",
    ["# my notes\nno markers here\n", f"x\n{END}\nmiddle\n{BEGIN}\ny\n", f"{BEGIN}\nonly begin\n"],
)
def test_reproduction_needs_both_markers_in_order(cli: Runner, tmp_path: Path, text: str) -> None:
    db = _store(cli, tmp_path)
    doc = tmp_path / "F.md"
    doc.write_text(text)
    r = cli("report", "--db", db, "--out", tmp_path / "rep", "--reproduction", doc)
    assert_one_line_error(r, "--reproduction", "once each and in this order")
    assert doc.read_text() == text and not (tmp_path / "rep").exists()


def test_reproduction_between_markers_keeps_the_rest(cli: Runner, tmp_path: Path) -> None:
    db = _store(cli, tmp_path)
    doc = tmp_path / "F.md"
    doc.write_text(f"head\n{BEGIN}\nold\n{END}\ntail\n")
    r = cli("report", "--db", db, "--out", tmp_path / "rep", "--reproduction", doc)
    assert r.code == 0, r.err
    text = doc.read_text()
    assert text.startswith(f"head\n{BEGIN}\n") and text.endswith(f"{END}\ntail\n")
    assert "\nold\n" not in text
    new = tmp_path / "new.md"  # a new file gets the markers, so the next report finds them
    assert cli("report", "--db", db, "--out", tmp_path / "rep", "--reproduction", new).code == 0
    assert BEGIN in new.read_text() and END in new.read_text()


def _tree(root: Path) -> list[str]:
    return sorted(str(p.relative_to(root)) for p in root.rglob("*"))


@pytest.mark.parametrize(
    ("extra", "field"),
    [
        (("--store", "foreign.json"), "--store"),  # refused up front (was: after the pages)
        (("--root", "missing"), "--root"),  # was: an empty site, exit 0
    ],
)
def test_a_failed_site_writes_nothing_not_even_its_folders(
    cli: Runner,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    extra: tuple[str, ...],
    field: str,
) -> None:
    """A fuzz draw (``site --out missing/empty.json``, a foreign --store) left a half site and
    the ``missing/`` folder behind."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "foreign.json").write_text("{}")
    before = _tree(tmp_path)
    r = cli("site", "--out", "missing/empty.json", "--sets", "small", "--no-pictures", *extra)
    assert_one_line_error(r, field)
    assert _tree(tmp_path) == before


def test_a_site_failing_mid_build_leaves_nothing(
    cli: Runner, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import bench.site

    def broken(*_a: object, **_k: object) -> str:
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(bench.site, "_index", broken)
    monkeypatch.chdir(tmp_path)
    r = cli("site", "--out", "a/b", "--sets", "small", "--no-pictures")
    assert r.code != 0 and "Traceback" not in r.err
    assert _tree(tmp_path) == []


def test_a_site_over_an_old_one_keeps_its_other_files(cli: Runner, tmp_path: Path) -> None:
    out = tmp_path / "site"
    out.mkdir()
    (out / "mine.txt").write_text("kept")
    assert cli("site", "--out", out, "--sets", "small", "--no-pictures").code == 0
    assert (out / "mine.txt").read_text() == "kept" and (out / "index.html").is_file()
    assert [p.name for p in tmp_path.iterdir()] == ["site"]  # no temporary folder left
