"""A plugin's fault is the plugin's (issue 28): an exception or a wrong return type from user
code is one line, exit 2, naming the plugin and what it returned; a sweep whose runs failed
exits non-zero and says how many; and the working directory never shadows agvbench's own
packages (issue 27)."""

from __future__ import annotations

import json
import subprocess
import sys
from collections.abc import Iterator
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
    (tmp_path / "exits_on_import.py").write_text("import sys\nsys.exit(3)\n")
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


SCHEME = ("simulate", SMALL, *GREEDY, "--scheme")
CHANNEL = ("simulate", SMALL, *GREEDY, "--channel")
MAPS = Path(__file__).resolve().parents[2] / "instances" / "maps"
MAPD = ("mapd", MAPS / "warehouse.map", "--pd", MAPS / "warehouse.map.pd", "--agents", "3")


@pytest.mark.parametrize(
    ("argv", "needles"),
    [  # a move that is not the AGV's own cell nor a free 4-neighbour; stats not a mapping
        (
            (*SCHEME, "hostile_plug:far_moves"),
            ("hostile_plug:far_moves", "[1000000000000, 1000000000000]", "illegal move"),
        ),
        ((*SCHEME, "hostile_plug:bad_stats"), ("stats() returned 42 (int)", "not a mapping")),
        ((*SCHEME, "hostile_plug:bad_per_agent"), ("per_agent() returned 42 (int)",)),
        # sys.exit and a BaseException of its own, wherever plugin code is called
        (("solve", SMALL, "--method", "hostile_plug:exits"), ("exits'", "raised SystemExit: 3")),
        (("solve", SMALL, "--method", "hostile_plug:exits_quietly"), ("raised SystemExit",)),
        (("solve", SMALL, "--method", "hostile_plug:booms"), ("raised Boom: custom",)),
        (("solve", SMALL, "--method", "hostile_plug:ExitingAssigner"), ("SystemExit: 4",)),
        (("simulate", SMALL, "--mrta", "hostile_plug:ExitingAssigner"), ("SystemExit: 4",)),
        ((*SCHEME, "hostile_plug:exits_making_scheme"), ("make(", "SystemExit: 5")),
        ((*SCHEME, "hostile_plug:exiting_moves"), ("decide(", "SystemExit: 6")),
        ((*SCHEME, "hostile_plug:exiting_stats"), ("stats()", "SystemExit: 7")),
        ((*CHANNEL, "model=hostile_plug:TraceExits"), ("trace(", "SystemExit: 8")),
        ((*CHANNEL, "model=hostile_plug:ChannelExitsOnInit"), ("channel model", "SystemExit: 9")),
        (("solve", SMALL, "--method", "exits_on_import:f"), ("importing", "SystemExit: 3")),
    ],
)
def test_a_plugin_that_exits_or_misbehaves_is_one_line_exit_2(
    cli: Runner, plugin_dir: Path, argv: tuple[object, ...], needles: tuple[str, ...]
) -> None:
    r = cli(*argv)
    assert_one_line_error(r, *needles)
    assert "internal error" not in r.err


@pytest.mark.parametrize(
    ("attr", "needle"),
    [
        ("mapd_exits", "raised SystemExit: 10"),
        ("ret42", "returned 42 (int), not a MAPD controller"),
        ("mapd_junk", "decide(view) returned 42 (int) at timestep 0"),
        ("mapd_far", "AGV 0: illegal move"),
        ("mapd_bad_assign", "task 999 to agent 0: not an open task to a free agent"),
        ("mapd_bad_stats", "stats() returned 42 (int)"),
    ],
)
def test_a_mapd_plugin_that_exits_or_misbehaves_is_its_fault(
    cli: Runner, plugin_dir: Path, attr: str, needle: str
) -> None:
    r = cli(*MAPD, "--tasks", "3", "--method", f"hostile_plug:{attr}")
    errors = [x for x in r.err.splitlines() if x.startswith("error:")]  # after its progress line
    assert r.code == 2 and len(errors) == 1 and "Traceback" not in r.err, r.err
    assert f"plugin 'hostile_plug:{attr}'" in errors[0] and needle in errors[0]


@pytest.fixture(params=["the program's handler", "ignored"])
def sigint(request: pytest.FixtureRequest) -> Iterator[None]:
    """SIGINT as the agvbench program has it (bench.plugins.on_signals), or ignored (a
    background job): either way no Ctrl-C raises a plain KeyboardInterrupt."""
    import signal

    from bench.plugins import on_signals

    old = signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)
    if request.param == "ignored":
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    on_signals()
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, old[0])
        signal.signal(signal.SIGTERM, old[1])


def test_a_plugins_own_keyboard_interrupt_is_its_fault(
    cli: Runner, plugin_dir: Path, sigint: None
) -> None:
    r = cli("solve", SMALL, "--method", "hostile_plug:interrupts")
    assert_one_line_error(r, "hostile_plug:interrupts", "raised KeyboardInterrupt")


@pytest.mark.parametrize(("sig", "code"), [("SIGINT", 130), ("SIGTERM", 143)])
def test_a_real_signal_during_a_plugin_is_not_blamed_on_it(
    plugin_dir: Path, sig: str, code: int
) -> None:
    """Ctrl-C and SIGTERM while a plugin runs end the program as signals do (130, 143),
    though the plugin's frame is where they arrive."""
    import signal
    import time

    exe = Path(sys.executable).with_name("agvbench")
    argv = [str(exe), "solve", str(SMALL), "--method", "hostile_plug:sleeps"]
    proc = subprocess.Popen(
        argv,
        cwd=plugin_dir,
        stderr=subprocess.PIPE,
        text=True,
        # as from a terminal: a background job (`make test &`, nohup) inherits SIGINT ignored,
        # Python then keeps it ignored and the plugin slept its 600 s out
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    try:
        while not (plugin_dir / "sleeping").exists() and proc.poll() is None:
            time.sleep(0.05)
        proc.send_signal(getattr(signal, sig))
        _, err = proc.communicate(timeout=900)
    finally:
        proc.kill()
    assert proc.returncode == code, err
    assert "plugin" not in err and "Traceback" not in err


def test_simulate_s_cap_holds_through_a_step_that_cannot_stop(plugin_dir: Path) -> None:
    """The episode checks its cap between slots; an assignment call that does not return (the
    first compile of the SA kernels took 26 s under a 10 s cap) is cut by the backstop."""
    import time

    exe = Path(sys.executable).with_name("agvbench")
    argv = [str(exe), "simulate", str(SMALL), "--mrta", "hostile_plug:SleepyAssigner"]
    t0 = time.monotonic()
    done = subprocess.run(
        [*argv, "--time-limit", "3", "--json"], cwd=plugin_dir, capture_output=True, text=True
    )
    assert done.returncode == 1 and done.stdout == ""
    err = done.stderr.strip()
    assert err.startswith("error: --time-limit: the cap of 3 s") and "\n" not in err
    assert time.monotonic() - t0 < 55  # not the 60 s sleep (no wall-time bound is asserted)


def test_the_backstop_leaves_the_episode_its_own_stop() -> None:
    """1 s past the cap; when start-up has spent the cap (a command 100 s old under a 50 s
    cap, or --time-limit 1e-9), 1 s past now: the episode stops itself after one slot and
    prints its failed result (with the cap's own 10% the backstop cut even that)."""
    from bench.cli.simulate import backstop_at

    assert backstop_at(10.0, now=100.0, age=2.0) == 109.0
    assert backstop_at(50.0, now=100.0, age=100.0) == 101.0
    assert backstop_at(1e-9, now=100.0, age=0.8) == 101.0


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
