"""The hostile-input campaign of issue 28 (``tests/hostile_campaign.py``): its draw covers
every kind with 1,000+ cases from one seed, its judge sees what it must; the whole campaign
through the real binary is slow (minutes) and runs with ``-m slow``."""

from __future__ import annotations

import os
from collections import Counter
from pathlib import Path
from typing import Any

import pytest

from tests.hostile_campaign import DEFAULT_COUNTS, KINDS, _damage, _snapshot, draw_cases, main


def test_the_draw_covers_every_kind_and_is_reproducible() -> None:
    cases = draw_cases(28, DEFAULT_COUNTS)
    assert len(cases) >= 1000
    assert Counter(c.kind for c in cases) == Counter(DEFAULT_COUNTS)
    assert set(DEFAULT_COUNTS) == set(KINDS)
    again = draw_cases(28, DEFAULT_COUNTS)
    assert [(c.kind, c.argv, c.note) for c in again] == [(c.kind, c.argv, c.note) for c in cases]
    other = draw_cases(29, DEFAULT_COUNTS)
    assert [c.argv for c in other] != [c.argv for c in cases]
    # the flag draws reach most commands (the campaign is not one command many times)
    commands = {c.argv[0] for c in cases if c.kind == "flags"}
    assert len(commands) >= 10, commands


def test_the_judge_sees_a_replaced_fifo_an_overwritten_input_and_leftovers(
    tmp_path: Path,
) -> None:
    os.mkfifo(tmp_path / "pipe.json")
    (tmp_path / "in.json").write_text("{}")
    before = _snapshot(tmp_path)
    # a failed command that replaced the FIFO by a file and left a new one
    (tmp_path / "pipe.json").unlink()
    (tmp_path / "pipe.json").write_text("x")
    (tmp_path / "half.json").write_text("x")
    got = _damage(before, _snapshot(tmp_path), ["-o", "pipe.json"], 2)
    assert "damaged:pipe.json" in got and "left:half.json" in got
    # a successful command replacing the file it was asked to write is not damage...
    (tmp_path / "half.json").unlink()
    mid = _snapshot(tmp_path)
    (tmp_path / "in.json").write_text('{"x": 1}')
    assert _damage(mid, _snapshot(tmp_path), ["-o", "in.json"], 0) == []
    # ...but replacing a file it was not asked to write is
    (tmp_path / "in.json").write_text('{"x": 2}')
    assert _damage(mid, _snapshot(tmp_path), ["-o", "other.json"], 0) == ["damaged:in.json"]


@pytest.mark.slow
def test_the_whole_campaign_finds_nothing(tmp_path: Path) -> None:
    """1,150 cases (~15 min on a quiet 2-core machine): 0 tracebacks, 0 exits outside
    0/1/2, 0 damaged or replaced files, 0 hangs past 60 s."""
    assert main(["--workers", "2", "--json", str(tmp_path / "campaign.json")]) == 0


@pytest.mark.parametrize("edit", ["nan-rows", "null-rows", "abc-rows", "inf-rows", "foreign"])
def test_a_store_edit_is_made_once_and_takes_effect(tmp_path: Path, edit: str) -> None:
    """The campaign's store fixtures: an edit through sqlite is made once per case (not once
    per argument) on a closed connection, so it is in the file and no side files are left
    (the last campaign's 27 harness faults: 'disk I/O error' on the second edit)."""
    import sqlite3
    from contextlib import closing

    from bench.experiments.records import Outcome
    from bench.experiments.store import Store
    from tests.hostile_campaign import Case, _prepare

    fixtures = tmp_path / "fixtures"
    fixtures.mkdir()
    with Store(fixtures / "store.sqlite") as store:
        for i in range(6):
            out = Outcome(f"k{i}", "done", {"makespan": 1.0 + i}, None, "h", 0.0, 1.0)
            store.record("probe", {"k": i}, 0, out, "v")
    work = tmp_path / "work"
    case = Case("stores", ["report", "--db", "{s}", "--out", "rep", "--json"], f"store:{edit}:7")
    argv = _prepare(case, work, fixtures)
    assert argv == ["report", "--db", "store.sqlite", "--out", "rep", "--json"]
    assert not (work / "store.sqlite-wal").exists() and not (work / "store.sqlite-shm").exists()

    def rows(db: Path) -> list[Any]:
        with closing(sqlite3.connect(f"file:{db}?mode=ro", uri=True)) as con:
            return con.execute("select * from runs order by rowid").fetchall()

    if edit == "foreign":
        assert rows(work / "store.sqlite") == []
        return
    before, after = rows(fixtures / "store.sqlite"), rows(work / "store.sqlite")
    assert len(after) == 6 and sum(a != b for a, b in zip(before, after, strict=True)) == 3
