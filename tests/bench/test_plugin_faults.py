"""A plugin's fault is the plugin's (issue 28): an exception or a wrong return type from user
code is one line, exit 2, naming the plugin and what it returned; a sweep whose runs failed
exits non-zero and says how many; and the working directory never shadows agvbench's own
packages (issue 27)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from tests.bench.conftest import SETS, Runner, assert_one_line_error

SMALL = SETS / "small" / "small-s0-k2-m4.json"

PLUGIN = (Path(__file__).parents[1] / "hostile_plugin.py").read_text()


@pytest.fixture
def plugin_dir(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    (tmp_path / "hostile_plug.py").write_text(PLUGIN)
    (tmp_path / "broken_syntax.py").write_text("def f(:\n    pass\n")
    (tmp_path / "raises_on_import.py").write_text("raise RuntimeError('at import')\n")
    monkeypatch.chdir(tmp_path)
    return tmp_path


GREEDY = ("--mrta", "greedy")


@pytest.mark.parametrize(
    ("argv", "needles"),
    [
        (("solve", SMALL, "--method", "hostile_plug:ret42"), ("returned 42 (int)", "a Result")),
        (("solve", SMALL, "--method", "hostile_plug:retnone"), ("returned None", "a Result")),
        (("solve", SMALL, "--method", "hostile_plug:raises"), ("raised KeyError", "boom")),
        (("solve", SMALL, "--method", "hostile_plug:NoneAssigner"), ("returned None", "a Plan")),
        (("simulate", SMALL, "--mrta", "hostile_plug:NoneAssigner"), ("returned None",)),
        (("simulate", SMALL, *GREEDY, "--scheme", "hostile_plug:scheme42"), ("made 42 (int)",)),
        (("simulate", SMALL, *GREEDY, "--scheme", "hostile_plug:float_moves"), ("[1.7, 1.7]",)),
        (
            ("simulate", SMALL, *GREEDY, "--channel", "model=hostile_plug:WrongShape"),
            ("hostile_plug:WrongShape", "5 (int) AGVs", "for 2 AGVs"),
        ),
        (
            ("simulate", SMALL, *GREEDY, "--channel", "model=hostile_plug:TraceRaises"),
            ("raised RuntimeError: no radio", "hostile_plug.py"),
        ),
        (
            ("solve", SMALL, "--method", "hostile_plug:list_stats"),
            ("plugin 'hostile_plug:list_stats'", "stats['history'] is list, not a JSON scalar"),
        ),
        (
            ("solve", SMALL, "--method", "hostile_plug:wrong_stats"),
            ("stats['iterations'] must be an integer, got 'many'",),
        ),
        (("solve", SMALL, "--method", "os:system"), ("plugin 'os:system'", "raised TypeError")),
        (("solve", SMALL, "--method", "broken_syntax:f"), ("SyntaxError in broken_syntax.py:1",)),
        (("solve", SMALL, "--method", "raises_on_import:f"), ("raised RuntimeError: at import",)),
    ],
)
def test_a_plugin_fault_is_one_line_naming_the_plugin(
    cli: Runner, plugin_dir: Path, argv: tuple[object, ...], needles: tuple[str, ...]
) -> None:
    r = cli(*argv)
    assert_one_line_error(r, *needles)
    assert "internal error" not in r.err and "frozen importlib" not in r.err


def test_a_plugin_s_dict_of_statistics_is_converted(cli: Runner, plugin_dir: Path) -> None:
    r = cli("solve", SMALL, "--method", "hostile_plug:dict_stats", "--json")
    assert r.code == 0, r.err
    out = json.loads(r.out)
    assert (out["tries"], out["stopped_by"], out["lb_guess"]) == (3, "budget", 7)
    assert "note" not in out  # None is not reported, as before


def test_a_library_frame_without_source_is_not_blamed_as_a_plugin() -> None:
    from bench.cli.common import _is_library

    assert _is_library(Path("numpy/random/_common.pyx"))  # numpy's Cython, relative
    assert _is_library(Path("<frozen importlib._bootstrap>"))
    assert not _is_library(Path(__file__))


def test_a_sweep_with_failed_runs_exits_1_and_counts_them(
    cli: Runner, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from bench.experiments import runner

    def fake(*args: object, **kw: object) -> runner.Summary:
        return runner.Summary(20, 4, 4, 16, 0.5, "PluginError: plugin 'x:y' returned 42 (int)")

    monkeypatch.setattr(runner, "run_sweep", fake)
    db = tmp_path / "s.sqlite"
    r = cli("sweep", "smoke", "--quick", "--no-report", "--db", db, "--json")
    assert r.code == 1, r.err
    assert json.loads(r.out.strip().splitlines()[-1])["failed"] == 16
    assert "16 of 20 runs failed (first: PluginError: plugin 'x:y' returned 42 (int))" in r.err


@pytest.mark.slow
def test_a_real_sweep_with_a_failing_channel_plugin_exits_1(
    cli: Runner, plugin_dir: Path, tmp_path: Path
) -> None:
    db = tmp_path / "s.sqlite"
    argv = ("sweep", "channel", "--quick", "--mrta", "greedy", "--workers", "1", "--no-report")
    r = cli(*argv, "--channel", "model=hostile_plug:TraceRaises", "--db", db, "--json")
    assert r.code == 1, r.err
    summary = json.loads(r.out.strip().splitlines()[-1])
    line = r.err.strip().splitlines()[-1]
    assert f"{summary['failed']} of {summary['planned']} runs failed" in line
    assert "raised RuntimeError: no radio" in line and summary["failed"] > 0


def test_the_store_names_the_first_failure(tmp_path: Path) -> None:
    from bench.experiments.records import Outcome
    from bench.experiments.store import Store

    with Store(tmp_path / "s.sqlite") as store:
        for key, status, err in (("a", "done", None), ("b", "failed", "KeyError: x\ntb")):
            store.record("probe", {"k": key}, 0, Outcome(key, status, {}, err, "h", 0.0, 1.0), "v")
        assert store.failed_keys() == {"b"}
        assert store.first_error({"b"}) == "KeyError: x"
        assert store.first_error({"a"}) == ""


# ------------------------------------------------------------------ the working directory
SHADOWS = {
    "models.py": "raise SystemExit('the user models.py was imported')\n",
    "sim.py": "raise SystemExit('the user sim.py was imported')\n",
    "instances.py": "raise SystemExit('the user instances.py was imported')\n",
    "heuristics.py": "raise SystemExit('the user heuristics.py was imported')\n",
    "bench/__init__.py": "raise SystemExit('the user bench/ was imported')\n",
}


@pytest.fixture
def shadowed(tmp_path: Path) -> Path:
    """A working directory holding a user's own models.py, sim.py, instances.py and bench/
    (each exits if imported) and a plugin beside them."""
    d = tmp_path
    for rel, text in SHADOWS.items():
        (d / rel).parent.mkdir(parents=True, exist_ok=True)
        (d / rel).write_text(text)
    (d / "my_assigner.py").write_text(
        (Path(__file__).resolve().parents[2] / "examples" / "my_assigner.py").read_text()
    )
    return d


# The README's CLI tour on small instances with quick options, the plugin commands first (so
# every project module imported later is looked up after the plugin's directory was added).
TOUR = [
    ["methods"],
    ["generate", "--preset", "small", "--agents", "2", "--lines", "2", "-o", "small.json"],
    ["solve", "small.json", "--method", "my_assigner:NearestFirst"],
    ["simulate", "small.json", "--mrta", "my_assigner:NearestFirst", "--scheme", "local"],
    [
        "generate",
        "--preset",
        "paper",
        "--agents",
        "4",
        "--lines",
        "4",
        "--seed",
        "3",
        "-o",
        "inst.json",
    ],
    ["generate", "--map", "room-32-32-4.map", "--agents", "3", "--lines", "4", "-o", "room.json"],
    ["inspect", "inst.json"],
    ["validate", "inst.json"],
    ["solve", "small.json", "--method", "cpsat", "--param", "time_limit=10", "--json"],
    ["solve", "small.json", "--method", "milp", "--param", "time_limit=10"],
    [
        "solve",
        "inst.json",
        "--method",
        "sa",
        "--seed",
        "1",
        "--param",
        "iterations=20",
        "-o",
        "plan.json",
    ],
    ["evaluate", "inst.json", "plan.json", "--json"],
    ["validate", "inst.json", "--plan", "plan.json"],
    [
        "simulate",
        "inst.json",
        "--mrta",
        "greedy",
        "--scheme",
        "comm",
        "--channel",
        "C=60,S=2,D=2",
        "--json",
    ],
    ["simulate", "small.json", "--mrta", "greedy", "--scheme", "local", "--animate", "floor.gif"],
    ["simulate", "small.json", "--mrta", "greedy", "--physics", "strict", "--json"],
    [
        "mapd",
        "{maps}/warehouse.map",
        "--pd",
        "{maps}/warehouse.map.pd",
        "--agents",
        "3",
        "--tasks",
        "4",
        "--seed",
        "0",
        "--json",
    ],
    [
        "channel",
        "analytic",
        "--channels",
        "60",
        "--select",
        "1,2",
        "--interval",
        "2",
        "--agents",
        "2:6",
        "--plot",
        "fig4.png",
    ],
    ["sweep", "--list"],
    ["sweep", "smoke", "--quick", "--workers", "1", "--db", "r.sqlite", "--no-report"],
    ["report", "--db", "r.sqlite", "--out", "report"],
]

# ``-P``: no working directory on sys.path, as the installed ``agvbench`` script
RUN_TOUR = """
import json, sys
from bench.cli import main
codes = [main(argv) for argv in json.loads(sys.argv[1])]
print(json.dumps(codes))
"""


def test_the_readme_tour_works_beside_a_users_own_modules(shadowed: Path) -> None:
    import os

    maps = Path(__file__).resolve().parents[2] / "instances" / "maps"
    tour = [[a.replace("{maps}", str(maps)) for a in argv] for argv in TOUR]
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"} | {"MPLBACKEND": "Agg"}
    r = subprocess.run(
        [sys.executable, "-P", "-c", RUN_TOUR, json.dumps(tour)],
        cwd=shadowed,
        capture_output=True,
        text=True,
        timeout=900,
        env=env,
    )
    assert "was imported" not in r.stderr + r.stdout, r.stderr[-2000:]
    assert r.returncode == 0, r.stderr[-3000:]
    codes = json.loads(r.stdout.strip().splitlines()[-1])
    assert codes == [0] * len(TOUR), list(zip(codes, TOUR, strict=True))
    assert (shadowed / "plan.json").is_file() and (shadowed / "report").is_dir()
