"""Limits (issue 28): inputs are checked for their type and size before they are read (a FIFO
blocks for ever, /dev/zero never ends: a FIFO and a sparse file under tmp_path stand in, never
the real devices), and sizes are capped before any allocation."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

import bench.cli.simulate as simulate_cli
from tests.bench.conftest import SETS, Runner, assert_one_line_error, budget

SMALL = SETS / "small" / "small-s0-k2-m4.json"
MAPS = Path(__file__).resolve().parents[2] / "instances" / "maps"


@pytest.mark.parametrize(
    "argv",
    [
        ("validate", "{fifo}"),
        ("inspect", "{fifo}"),
        ("validate", str(SMALL), "--plan", "{fifo}"),
        ("simulate", str(SMALL), "--mrta", "greedy", "--plan", "{fifo}"),
        ("simulate", str(SMALL), "--mrta", "greedy", "--channel", "model=file,path={fifo}"),
        ("generate", "--map", "{fifo}"),
        ("mapd", str(MAPS / "warehouse.map"), "--pd", "{fifo}"),
    ],
)
def test_a_fifo_as_input_is_refused_without_blocking(
    cli: Runner, tmp_path: Path, argv: tuple[str, ...]
) -> None:
    fifo = tmp_path / "in.json"
    os.mkfifo(fifo)
    with budget(60):  # a regression blocks in open(): the alarm ends it
        r = cli(*(a.format(fifo=fifo) for a in argv))
    assert r.code == 2 and len(r.err.strip().splitlines()) == 1, r.err
    assert "Traceback" not in r.err


def test_a_huge_input_file_is_refused_before_it_is_read(cli: Runner, tmp_path: Path) -> None:
    big = tmp_path / "big.json"
    with big.open("wb") as fh:  # sparse: no disk, no memory, 300 MiB announced
        fh.truncate(300 * 2**20)
    with budget(60):
        r = cli("validate", big)
    assert_one_line_error(r, "exceed the limit of 268,435,456 bytes")


def test_a_map_larger_than_the_documented_side_is_refused_from_its_header(
    cli: Runner, tmp_path: Path
) -> None:
    m = tmp_path / "huge.map"
    m.write_text("type octile\nheight 5000\nwidth 5000\nmap\n" + ("." * 5000 + "\n") * 3)
    r = cli("generate", "--map", m)
    assert_one_line_error(r, "2 <= N <= 1024", "5000")


def test_a_pd_file_past_the_size_limit_is_refused(cli: Runner, tmp_path: Path) -> None:
    pd = tmp_path / "x.pd"
    with pd.open("wb") as fh:
        fh.truncate(9 * 2**20)
    r = cli("mapd", MAPS / "warehouse.map", "--pd", pd)
    assert_one_line_error(r, "exceed the limit")


def test_simulate_has_a_wall_clock_limit_that_names_itself(cli: Runner) -> None:
    r = cli("simulate", SMALL, "--mrta", "greedy", "--time-limit", "1e-9", "--json")
    out = r.json()
    assert out["failed"] and "wall-clock limit of 1e-09 s" in out["stop_reason"]
    assert_one_line_error(cli("simulate", SMALL, "--time-limit", "0"), "--time-limit")


def test_simulate_s_limit_is_the_command_s_start_up_included(
    cli: Runner, monkeypatch: pytest.MonkeyPatch
) -> None:
    """As solve's: a command 100 s old at the episode's start has spent a 50 s cap."""
    monkeypatch.setattr(simulate_cli, "command_age", lambda: 100.0)
    out = cli("simulate", SMALL, "--mrta", "greedy", "--time-limit", "50", "--json").json()
    assert out["failed"] and out["slots"] == 1
    assert out["stop_reason"] == "wall-clock limit of 50 s at slot 1"


@pytest.mark.slow
def test_the_frozen_strict_episode_of_the_issue_ends_as_a_deadlock(cli: Runner) -> None:
    room = SETS / "maps" / "room-32-32-4-s0-k10.json"
    r = cli("simulate", room, "--physics", "strict", "--scheme", "comm", "--json")
    out = r.json()
    assert out["failed"] and out["stop_reason"].startswith("deadlock")
    assert out["slots"] < 1000  # nothing moves after slot ~136: not run to the cap
