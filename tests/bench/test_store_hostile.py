"""Stores (issue 28): a corrupted store is refused by every command with one line and never
rewritten; ``report`` opens read-only without side files and works in a read-only directory;
rows with non-finite or non-numeric metrics are counted as corrupted."""

from __future__ import annotations

import os
import sqlite3
import stat
from contextlib import closing
from pathlib import Path

import pytest

from tests.bench.conftest import Runner, assert_one_line_error


@pytest.fixture
def store(cli: Runner, tmp_path: Path) -> Path:
    db = tmp_path / "s.sqlite"
    r = cli("sweep", "smoke", "--quick", "--workers", "1", "--db", db, "--no-report")
    assert r.code == 0, r.err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.sqlite"]  # checkpointed, closed
    return db


def _flip_text(db: Path) -> bytes:
    """Bytes inside one stored metrics text made invalid UTF-8 (pages stay well-formed)."""
    raw = bytearray(db.read_bytes())
    i = raw.find(b'"makespan"')
    assert i > 0
    raw[i + 2 : i + 4] = b"\xff\xfe"
    db.write_bytes(bytes(raw))
    return bytes(raw)


def _flip_page(db: Path) -> bytes:
    """A b-tree page header of the file overwritten (SQLite's own check fails)."""
    raw = bytearray(db.read_bytes())
    page = 4096 if len(raw) > 3 * 4096 else 1024
    raw[2 * page : 2 * page + 8] = b"\x0d\xff\xff\xff\xff\xff\xff\xff"
    db.write_bytes(bytes(raw))
    return bytes(raw)


def _flip_schema(db: Path) -> bytes:
    """A table's name in SQLite's own schema made invalid UTF-8 (sqlite3 raises
    UnicodeDecodeError while listing the tables, before any check of ours ran)."""
    raw = bytearray(db.read_bytes())
    i = raw.find(b"tablemembers")
    assert i > 0
    raw[i + 5] = 0x86
    db.write_bytes(bytes(raw))
    return bytes(raw)


def _flip_index_key(db: Path) -> bytes:
    """One bit of a key in the runs table's index flipped: the pages stay well-formed and
    ``PRAGMA quick_check`` passes; only the index no longer matches its table (the campaign's
    byte-flipped store behind a report's exit 70, issue 28)."""
    with closing(sqlite3.connect(db)) as con:
        (root,) = con.execute(
            "SELECT rootpage FROM sqlite_master WHERE name = 'sqlite_autoindex_runs_1'"
        ).fetchone()
        (size,) = con.execute("PRAGMA page_size").fetchone()
        with closing(sqlite3.connect(f"{db.resolve().as_uri()}?mode=ro", uri=True)) as ro:
            assert ro.execute("PRAGMA quick_check").fetchone() == ("ok",)
    raw = bytearray(db.read_bytes())
    raw[root * size - 30] ^= 0x01  # inside the page's last cell: a key's hex text
    db.write_bytes(bytes(raw))
    with closing(sqlite3.connect(f"{db.resolve().as_uri()}?mode=ro&immutable=1", uri=True)) as ro:
        assert ro.execute("PRAGMA quick_check").fetchone() == ("ok",)  # the quick check misses it
    return bytes(raw)


@pytest.mark.parametrize("damage", [_flip_text, _flip_page, _flip_schema, _flip_index_key])
@pytest.mark.parametrize(
    "argv",
    [
        ("report", "--out", "{d}/rep"),
        ("sweep", "smoke", "--quick", "--workers", "1", "--no-report"),
        ("references", "small"),
    ],
)
def test_a_corrupted_store_is_refused_and_left_as_it_is(
    cli: Runner, store: Path, tmp_path: Path, damage: object, argv: tuple[str, ...]
) -> None:
    before = damage(store)  # type: ignore[operator]
    r = cli(*(a.format(d=tmp_path) for a in argv), "--db", store)
    assert_one_line_error(r, "--db", "corrupted results file", "left as it is")
    assert "\ufffd" not in r.err
    assert store.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.sqlite"]


def test_report_leaves_no_side_files_and_works_in_a_read_only_directory(
    cli: Runner, store: Path, tmp_path: Path
) -> None:
    ro = tmp_path / "ro"
    ro.mkdir()
    db = ro / "s.sqlite"
    db.write_bytes(store.read_bytes())
    os.chmod(db, 0o444)
    os.chmod(ro, stat.S_IRUSR | stat.S_IXUSR)
    try:
        r = cli("report", "--db", db, "--out", tmp_path / "rep")
        assert r.code == 0, r.err
        assert [p.name for p in ro.iterdir()] == ["s.sqlite"]  # no -wal, no -shm
    finally:
        os.chmod(ro, 0o755)
    r = cli("report", "--db", store, "--out", tmp_path / "rep2")
    assert r.code == 0 and sorted(p.name for p in store.parent.iterdir() if "sqlite" in p.name) == [
        "s.sqlite"
    ]


@pytest.mark.parametrize("value", ["NaN", '"abc"', "1e999", "[1]"])
def test_non_numeric_metrics_are_counted_as_corrupted(
    cli: Runner, store: Path, tmp_path: Path, value: str
) -> None:
    conn = sqlite3.connect(store)
    with conn:
        row = conn.execute("SELECT rowid, metrics FROM runs ORDER BY rowid LIMIT 1").fetchone()
        bad = row[1].replace('"makespan": ', f'"makespan": {value}, "was": ', 1)
        conn.execute("UPDATE runs SET metrics=? WHERE rowid=?", (bad, row[0]))
    conn.close()
    r = cli("report", "--db", store, "--out", tmp_path / "rep", "--json")
    assert r.code == 0, r.err
    assert r.json()["skipped"] == {"smoke": 1}
    assert "inf" not in (tmp_path / "rep" / "smoke.md").read_text()


def test_a_finished_run_without_metrics_is_counted_as_corrupted(
    cli: Runner, store: Path, tmp_path: Path
) -> None:
    conn = sqlite3.connect(store)
    with conn:
        conn.execute("UPDATE runs SET metrics=NULL WHERE rowid=(SELECT MIN(rowid) FROM runs)")
    conn.close()
    r = cli("report", "--db", store, "--out", tmp_path / "rep", "--json")
    assert r.code == 0, r.err
    assert r.json()["skipped"] == {"smoke": 1}
