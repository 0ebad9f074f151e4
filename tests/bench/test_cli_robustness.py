"""The reproductions of issue 13, each through ``agvbench``: exit code, one line naming the
argument, and for the writers, nothing written."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from tests.bench.conftest import Runner, assert_one_line_error


# ------------------------------------------------------------------ sizes
def test_generate_refuses_infinite_slack(cli: Runner, tmp_path: Path) -> None:
    out = tmp_path / "x.json"
    for value in ("inf", "nan"):
        r = cli("generate", "--deadline-slack", value, "-o", out)
        assert_one_line_error(r, "--deadline-slack", "finite")
    assert not out.exists()


def test_generate_refuses_more_tasks_than_the_limit(cli: Runner, tmp_path: Path) -> None:
    out = tmp_path / "big.json"
    r = cli("generate", "--preset", "paper", "--lines", "100000", "-o", out)
    assert_one_line_error(r, "--lines", "100000 lines x 4 tasks", "100,000 tasks")
    assert not out.exists()


def test_an_instance_file_past_the_task_limit_is_refused_before_parsing(
    cli: Runner, tmp_path: Path
) -> None:
    tasks = [{}] * 60_000  # counted, never validated
    lines = [{"id": i, "tasks": tasks} for i in range(2)]
    doc = {"format": "agvbench-instance", "version": 1, "batches": [{"lines": lines}]}
    p = tmp_path / "huge.json"
    p.write_text(json.dumps(doc))
    for cmd in ("validate", "inspect", "simulate", "solve"):
        assert_one_line_error(cli(cmd, p), "120000 tasks exceed the limit of 100,000")


@pytest.mark.parametrize(
    ("argv", "needles"),
    [
        (("analytic", "-K", "1:10000000"), ("--agents", "more than 10,000 values")),
        (("analytic", "-K", "1:5000", "-S", "1:30"), ("points exceed the limit of 100,000",)),
        (("montecarlo", "-K", "10000"), ("--slots", "100000 slots x 10000 AGVs", "limit")),
    ],
)
def test_channel_grids_past_the_limit_are_refused(
    cli: Runner, argv: tuple[str, ...], needles: tuple[str, ...]
) -> None:
    assert_one_line_error(cli("channel", *argv), *needles)


def test_channel_trace_past_the_cell_limit_writes_nothing(cli: Runner, tmp_path: Path) -> None:
    out = tmp_path / "t.npz"
    r = cli("channel", "trace", "-K", "100000", "--slots", "100000", "-o", out)
    assert_one_line_error(r, "--slots", "exceeds the limit of 100,000,000 slot-AGV cells")
    assert not out.exists()


def test_a_trace_declaring_a_huge_slot_count_is_refused(
    cli: Runner, small_file: Path, tmp_path: Path
) -> None:
    tr = tmp_path / "big.csv"
    tr.write_text("# n_slots=999999999999\nslot,agv,uplink_ok\n0,0,1\n")
    r = cli("simulate", small_file, "--trace", tr, "--mrta", "greedy")
    assert_one_line_error(r, "big.csv", "999999999999 slots", "exceeds the limit")
    assert_one_line_error(cli("channel", "inspect", tr), "exceeds the limit")
