"""``--physics strict`` on ``agvbench simulate`` and on the sweeps."""

from __future__ import annotations

from bench.experiments.sweeps import expand, get_sweep
from tests.bench.conftest import Runner, assert_one_line_error


def test_simulate_strict_reports_conflicts_never_collisions(cli: Runner) -> None:
    args = ("simulate", "gen:small,agents=3,seed=0", "--mrta", "greedy", "--slot-cap", "300")
    for scheme in ("uncontrolled", "comm"):
        r = cli(*args, "--scheme", scheme, "--physics", "strict", "--json")
        assert r.code == 0, r.err
        m = r.json()
        assert m["collisions"] == 0 and m["congestion_events"] == 0 and m["conflicts"] >= 0
        if scheme == "comm":
            assert m["conflicts"] == 0  # ideal comm decides every wait from fresh routes
    assert cli(*args, "--json").json()["conflicts"] == 0  # the paper's floor has none
    assert_one_line_error(cli(*args, "--physics", "mapf"), "--physics")
    crowded = ("simulate", "gen:paper,agents=100,seed=1", "--mrta", "greedy", "--slot-cap", "5")
    assert_one_line_error(cli(*crowded, "--physics", "strict"), "distinct start cells")


def test_strict_sweeps_put_every_episode_on_the_strict_floor(cli: Runner) -> None:
    strict, paper = get_sweep("fig5", quick=True, physics="strict"), get_sweep("fig5", quick=True)
    assert strict.variant == "quick+strict" and paper.variant == "quick"
    runs, base = expand(strict), expand(paper)
    assert len(runs) == len(base) and all(r.config["sim"]["physics"] == "strict" for r in runs)
    assert not {r.key for r in runs} & {r.key for r in base}  # stored apart from paper runs
    assert_one_line_error(cli("sweep", "smoke", "--physics", "mapf"), "--physics")
