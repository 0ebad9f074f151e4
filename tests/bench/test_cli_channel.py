"""``agvbench channel analytic | montecarlo | trace | inspect | repro``."""

from __future__ import annotations

from pathlib import Path

import pytest

from sim.channel import ChannelConfig, p_success
from tests.bench.conftest import Runner, assert_one_line_error, md_rows


def test_analytic_rows_are_the_closed_form(cli: Runner) -> None:
    r = cli("channel", "analytic", "-C", "60", "-S", "1,2", "-D", "2", "-K", "10,72", "--json")
    assert r.code == 0, r.err
    rows = r.json()
    assert [(x["select"], x["agents"]) for x in rows] == [(1, 10), (1, 72), (2, 10), (2, 72)]
    for x in rows:
        want = p_success(ChannelConfig(60, x["select"], 2), x["agents"])
        assert x["p_success"] == pytest.approx(want)
        assert x["throughput"] == pytest.approx(x["agents"] * want)


def test_montecarlo_is_seeded_and_near_the_closed_form(cli: Runner) -> None:
    argv = ("channel", "montecarlo", "-C", "4", "-S", "2", "-D", "2", "-K", "6", "--slots")
    a = cli(*argv, "20000", "--seed", "3", "--json").json()[0]
    b = cli(*argv, "20000", "--seed", "3", "--json").json()[0]
    assert a == b
    assert abs(a["p_success"] - a["p_closed"]) < 5 * a["stderr"]


def test_trace_then_inspect(cli: Runner, tmp_path: Path) -> None:
    out = tmp_path / "t.npz"
    w = cli("channel", "trace", "-o", out, "-C", "4", "-S", "1", "-K", "5", "--slots", "300")
    assert w.code == 0 and out.is_file(), w.err
    info = cli("channel", "inspect", out, "-K", "5", "--json").json()
    assert info["agents"] == 5 and info["slots"] == 300 and info["seed"] == 0
    assert 0 < info["uplink_rate"] < 1 and "p_success" in info
    assert_one_line_error(cli("channel", "inspect", out, "-K", "6"), "6")


def test_repro_prints_the_crossover_tables(cli: Runner) -> None:
    r = cli("channel", "repro", "--mc-slots", "200")
    assert r.code == 0, r.err
    assert "### Crossover: C = 60, D = 2, sigma = 0" in r.out
    row = next(row for row in md_rows(r.out) if row[0] == "2")
    assert row[1] == "58"  # S = 2 overtaken from K = 58 (not the paper's 72)


@pytest.mark.parametrize(
    ("argv", "needles"),
    [
        (["analytic", "-S", "0"], ["--select"]),
        (["analytic", "-K", "5:2"], ["--agents", "backwards"]),
        (["montecarlo", "--slots", "1"], ["--slots"]),
        (["trace", "-o", "x.txt"], ["--output", ".npz"]),
        (["repro", "--mc-slots", "1"], ["--mc-slots"]),
    ],
)
def test_bad_channel_input_is_one_line(cli: Runner, argv: list[str], needles: list[str]) -> None:
    assert_one_line_error(cli("channel", *argv), *needles)
