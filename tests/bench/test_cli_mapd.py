"""``agvbench mapd`` through ``bench.cli.main``: reproducible metrics, zero conflicts,
one-line errors for bad .pd files and flags, the progress callback, summaries."""

from __future__ import annotations

from pathlib import Path

import pytest

from bench.cli import mapd as cli_mapd
from tests.bench.conftest import Runner, assert_one_line_error

WAREHOUSE = ("mapd", "warehouse.map", "--pd", "warehouse.map.pd")
TIMING = ("runtime_s", "planner_s")


def untimed(d: dict[str, object]) -> dict[str, object]:
    return {k: v for k, v in d.items() if k not in TIMING}


def test_fixed_seed_reproduces_its_numbers(cli: Runner) -> None:
    args = (*WAREHOUSE, "--agents", "20", "--tasks", "80", "--frequency", "1", "--seed", "7")
    a, b = cli(*args, "--json"), cli(*args, "--json")
    assert a.code == 0 and b.code == 0, a.err
    ja = a.json()
    assert untimed(ja) == untimed(b.json())
    assert ja["conflicts"] == 0 and ja["tasks_done"] == 80 and ja["failed"] is False
    assert ja["service_time"] > 0 and ja["makespan"] >= 79 and ja["runtime_s"] > 0
    other = cli(*args[:-1], "8", "--json").json()
    assert untimed(other) != untimed(ja)


def test_methods_share_the_task_stream_and_are_summarised(cli: Runner) -> None:
    r = cli(*WAREHOUSE, "--agents", "15", "--tasks", "40", "--runs", "2",
            "--method", "greedy", "--method", "tp", "--json")  # fmt: skip
    assert r.code == 0, r.err
    doc = r.json()
    assert [(x["method"], x["seed"]) for x in doc["runs"]] == [
        ("greedy", 0), ("tp", 0), ("greedy", 1), ("tp", 1)
    ]  # fmt: skip
    s = doc["summary"]
    assert s["greedy"]["runs"] == 2 and s["greedy"]["conflicts"]["mean"] == 0
    ratio = s["tp"]["ratio_to_greedy"]["service_time"]
    assert ratio == pytest.approx(
        s["tp"]["service_time"]["mean"] / s["greedy"]["service_time"]["mean"], abs=1e-3
    )


def write_map(tmp_path: Path) -> Path:
    m = tmp_path / "walled.map"
    m.write_text("type octile\nheight 3\nwidth 5\nmap\n...@.\n...@.\n...@.\n")
    return m


@pytest.mark.parametrize(
    ("pd", "message"),
    [
        ("pd.@e\n...@.\n...@.\n", "unreachable"),
        ("dd.@.\n...@.\n...@.\n", "no pickup marks"),
        ("pp.@.\n...@.\n...@.\n", "no delivery marks"),
        ("pd.@.\n...@.\n", "2 rows, the map has 3"),
    ],
)
def test_bad_pd_is_one_line_exit_2(cli: Runner, tmp_path: Path, pd: str, message: str) -> None:
    f = tmp_path / "bad.pd"
    f.write_text(pd)
    r = cli("mapd", write_map(tmp_path), "--pd", f, "--agents", "1", "--tasks", "2")
    assert_one_line_error(r, message)


@pytest.mark.parametrize(
    ("flag", "value", "message"),
    [
        ("--agents", "0", "--agents: must be >= 1"),
        ("--agents", "400", "only 352 endpoints"),
        ("--frequency", "0", "--frequency: must be > 1e-06, got 0"),
        ("--method", "cbs", "unknown method 'cbs'"),
        ("--pd", "nowhere.pd", "no such file"),
    ],
)
def test_bad_flags_are_one_line_exit_2(cli: Runner, flag: str, value: str, message: str) -> None:
    args = list(WAREHOUSE)
    if flag == "--pd":
        args[3] = value
    else:
        args += [flag, value]
    assert_one_line_error(cli(*args, "--tasks", "5"), message)


def test_long_runs_report_progress(monkeypatch: pytest.MonkeyPatch, cli: Runner) -> None:
    seen: list[int] = []
    real = cli_mapd.run_one

    def spy(*a: object, **kw: object) -> dict[str, object]:
        on_slot = a[-1]
        assert callable(on_slot)

        def record(t: int, done: int) -> None:
            seen.append(done)
            on_slot(t, done)

        return real(*a[:-1], record, **kw)  # type: ignore[arg-type]

    monkeypatch.setattr(cli_mapd, "run_one", spy)
    assert cli(*WAREHOUSE, "--agents", "10", "--tasks", "30", "--json").code == 0
    assert seen and seen[-1] == 30 and seen == sorted(seen)
    from bench.experiments.progress import LineProgress

    # the benchmark's run reports progress: lines here, where stderr is not a terminal
    assert isinstance(cli_mapd.progress_bar(500, True), LineProgress)
    for short_or_off in (cli_mapd.progress_bar(50, True), cli_mapd.progress_bar(500, False)):
        assert not isinstance(short_or_off, LineProgress) and short_or_off.disable


def test_a_tiny_wall_clock_cap_stops_a_big_run_and_says_so(cli: Runner) -> None:
    """Issue 28: 352 agents x 5000 tasks ran for minutes with no result. The cap (1 us) is
    past before the first timestep, so the run stops at once, whatever the machine."""
    r = cli(*WAREHOUSE, "--agents", "352", "--tasks", "5000", "--time-limit", "1e-6", "--json")
    assert r.code == 0, r.err
    doc = r.json()
    assert doc["failed"] is True and doc["tasks_done"] == 0
    assert doc["stop_reason"] == "wall-clock limit reached at timestep 0"
    assert "run stopped: wall-clock limit" in r.err


def test_a_run_within_its_caps_has_no_stop_reason_and_a_capped_one_names_its_cap(
    cli: Runner,
) -> None:
    args = (*WAREHOUSE, "--agents", "10", "--tasks", "20", "--json")
    assert cli(*args, "--time-limit", "1e6").json()["stop_reason"] is None
    short = cli(*args, "--max-timesteps", "3").json()
    assert short["failed"] is True and short["stop_reason"] == "timestep cap 3 reached"


def test_paths_refuses_a_recording_past_its_size_before_work(cli: Runner, tmp_path: Path) -> None:
    out = tmp_path / "p.json"
    r = cli(*WAREHOUSE, "--agents", "10000", "--max-timesteps", "10000000", "--paths", str(out))
    assert_one_line_error(r, "--paths", "exceeds")
    assert not out.exists()


MAPD_PLUGIN = '''
from heuristics.mapd import TokenPassing


def mine(problem, starts, seed):
    """A user's MAPD method: token passing under another name."""
    return TokenPassing(problem, starts, "tp")
'''


def test_a_plugin_mapd_method_joins_the_registered_ones(
    cli: Runner, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """MAPD methods are registered like the others: a package.module:attr factory runs
    without an edit, on the same task stream as the built-in it wraps."""
    (tmp_path / "my_mapd.py").write_text(MAPD_PLUGIN)
    monkeypatch.chdir(tmp_path)
    monkeypatch.syspath_prepend(str(tmp_path))
    args = (*WAREHOUSE, "--agents", "10", "--tasks", "20", "--seed", "3", "--json")
    plugin, tp = cli(*args, "--method", "my_mapd:mine"), cli(*args, "--method", "tp")
    assert plugin.code == 0, plugin.err
    assert {**untimed(plugin.json()), "method": "-"} == {**untimed(tp.json()), "method": "-"}
    assert_one_line_error(cli(*args, "--method", "my_mapd:nope"), "--method", "nope")
