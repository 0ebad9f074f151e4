"""The command's wall cap as a watchdog (bench/cli/watchdog.py). No test waits for a clock:
a cap already spent (``at`` in the past) or one an hour away decides which side prints."""

from __future__ import annotations

import json
import multiprocessing as mp
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from bench.cli.watchdog import Watchdog, as_fallback, exit_margin, solver_margin
from instances.greedy import solve_greedy
from instances.io import load_instance
from instances.result import Result
from instances.validate import validate_schedule

ROOT = Path(__file__).resolve().parents[2]
SMALL = ROOT / "instances" / "sets" / "small" / "small-s1-k2-m12.json"
HOUR = 3600.0


class Recorder:
    """The watchdog's two outlets: what was printed, and the exit code it left with."""

    def __init__(self) -> None:
        self.printed: list[Result] = []
        self.left: list[int] = []

    def finish(self, res: Result) -> int:
        self.printed.append(res)
        return 0 if res.is_feasible() else 1

    def leave(self, code: int) -> None:
        self.left.append(code)


@pytest.fixture(scope="module")
def greedy() -> Result:
    return solve_greedy(load_instance(SMALL))


def test_spent_cap_prints_the_fallback_named_as_cut(greedy: Result) -> None:
    rec = Recorder()
    dog = Watchdog(time.monotonic() - 1.0, rec.finish, rec.leave).start()
    dog.offer(greedy, "cpsat")
    dog.join()
    assert rec.left == [0] and len(rec.printed) == 1
    res = rec.printed[0]
    assert (res.method, res.status, res.makespan) == ("cpsat", "feasible", greedy.makespan)
    assert res.stats.stopped_by == "wall_clock" and res.stats.wall_cuts == ("command",)
    assert res.stats.incumbent_source == "greedy"


def test_solver_first_means_the_watchdog_prints_nothing(greedy: Result) -> None:
    rec = Recorder()
    dog = Watchdog(time.monotonic() + HOUR, rec.finish, rec.leave).start()
    dog.offer(greedy, "sa")
    own = Result("sa", "feasible", 1, None, 0.0, plan=greedy.plan)
    assert dog.finish(own) == 0
    dog.join()  # the watchdog ends as soon as the solver's result is in
    assert rec.printed == [own] and rec.left == []


def test_fallback_not_ready_is_awaited(greedy: Result) -> None:
    rec = Recorder()
    dog = Watchdog(time.monotonic() - 1.0, rec.finish, rec.leave).start()
    assert rec.printed == []  # nothing to print yet: it waits for the greedy plan
    dog.offer(greedy, "milp")
    dog.join()
    assert [r.method for r in rec.printed] == ["milp"] and rec.left == [0]


@pytest.mark.skipif("fork" not in mp.get_all_start_methods(), reason="needs fork")
def test_the_solver_children_are_killed(greedy: Result) -> None:
    child = mp.get_context("fork").Process(target=time.sleep, args=(HOUR,), daemon=True)
    child.start()
    rec = Recorder()
    dog = Watchdog(time.monotonic() - 1.0, rec.finish, rec.leave).start()
    dog.offer(greedy, "cpsat")
    dog.join()
    child.join()
    assert child.exitcode == -9 and rec.left == [0]


def test_fallback_keeps_the_plan(greedy: Result) -> None:
    res = as_fallback(greedy, "cpsat")
    assert res.plan == greedy.plan and res.schedule is not None
    assert validate_schedule(load_instance(SMALL), res.schedule) == []


@pytest.mark.parametrize("cap", [0.01, 1.0, 10.0, 600.0])
def test_margins_leave_the_solver_a_share(cap: float) -> None:
    assert 0 < exit_margin(cap) < solver_margin(cap) < cap


def test_program_with_a_spent_cap_prints_the_greedy_plan() -> None:
    """A 10 ms cap is spent before the command starts (the interpreter alone takes longer):
    the program prints the greedy plan as cut by the command's cap, exit 0."""
    env = {**os.environ, "PYTHONHASHSEED": "0"}
    cmd = [sys.executable, "-m", "bench.cli", "solve", str(SMALL), "--method", "cpsat"]
    done = subprocess.run(
        [*cmd, "--time-limit", "0.01", "--json"], capture_output=True, text=True, env=env
    )
    assert done.returncode == 0, done.stderr
    out = json.loads(done.stdout)
    assert (out["method"], out["status"], out["stopped_by"]) == ("cpsat", "feasible", "wall_clock")
    assert out["wall_cuts"] == "command" and out["incumbent_source"] == "greedy"
    assert out["makespan"] == solve_greedy(load_instance(SMALL)).makespan


ARMED = """
import json, sys
from pathlib import Path
from bench.cli.solve import SolveConfig, guard
from bench.cli.watchdog import command_started
from instances.io import load_instance
command_started(True)
cfg = SolveConfig(method=sys.argv[1], params={"time_limit": 3600.0})
dog = guard(load_instance(Path(sys.argv[2])), cfg, lambda res: 0)
print(json.dumps({"armed": dog is not None, "heavy": [m for m in sys.modules if m in HEAVY]}))
"""
HEAVY = ("numba", "ortools", "pyomo", "highspy", "scipy", "pandas", "heuristics.sa")


@pytest.mark.parametrize("method", ["cpsat", "milp", "sa"])
def test_the_cap_is_held_before_the_solvers_imports(method: str) -> None:
    """The watchdog is armed (parameters checked, fallback offered) before the solver's
    libraries are imported: those imports took 5-9 s of CPU, over 80 s of wall time at load
    25, and a cap armed only after them returned --time-limit 10 after 84-101 s."""
    r = subprocess.run(
        [sys.executable, "-c", f"HEAVY = {HEAVY!r}\n{ARMED}", method, str(SMALL)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout.strip().splitlines()[-1]) == {"armed": True, "heavy": []}
