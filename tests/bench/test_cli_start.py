"""The CLI's start: ``--version``, shell completion, a help listing that imports no command
module, and the fast commands loading none of the heavy libraries (speed itself is measured
by ``python -m benchmarks.cli_start``, never asserted)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from importlib.metadata import version
from pathlib import Path

import pytest
import typer

from bench.cli import COMMAND_MODULES, COMMANDS, LazyGroup, app

ROOT = Path(__file__).resolve().parents[2]
EXE = Path(sys.executable).parent / "agvbench"
SMALL = "instances/sets/small/small-s0-k2-m4.json"
PLAN = "instances/sets/small/small-s0-k2-m4.best.plan.json"
HEAVY = ("numba", "pandas", "matplotlib", "ortools", "pyomo", "scipy", "heuristics.sa")


def test_version_flag_prints_the_installed_version(cli) -> None:
    r = cli("--version")
    assert (r.code, r.out, r.err) == (0, f"agvbench {version('agvbench')}\n", "")


def _help(group: LazyGroup, capsys: pytest.CaptureFixture[str]) -> str:
    capsys.readouterr()
    with pytest.raises(SystemExit) as e:
        group.main(["--help"], prog_name="agvbench")
    assert e.value.code == 0
    return capsys.readouterr().out


def test_help_listing_is_the_commands_own_help(capsys: pytest.CaptureFixture[str]) -> None:
    """The listing drawn from COMMANDS (no module imported) reads exactly as the one drawn
    from the commands themselves: a changed docstring or a new command fails here."""
    lazy = typer.main.get_command(app)
    assert isinstance(lazy, LazyGroup)
    lazy_help = _help(lazy, capsys)
    assert set(lazy.commands) == {"version"}  # nothing loaded for the listing
    eager = typer.main.get_command(app)
    assert isinstance(eager, LazyGroup)
    eager.load_all()
    assert set(eager.commands) == {"version", *COMMANDS}
    assert _help(eager, capsys) == lazy_help
    for name, (module, _) in COMMANDS.items():
        assert module in COMMAND_MODULES, name


def test_a_typo_suggests_commands_not_yet_loaded(cli) -> None:
    r = cli("valdate", SMALL)
    assert r.code == 2
    assert "Did you mean 'validate'" in r.err


def _complete(words: str) -> list[str]:
    env = {
        **os.environ,
        "_AGVBENCH_COMPLETE": "complete_bash",
        "COMP_WORDS": words,
        "COMP_CWORD": str(len(words.split()) - (0 if words.endswith(" ") else 1)),
    }
    r = subprocess.run([str(EXE)], env=env, capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stderr
    return r.stdout.split()


def test_shell_completion_completes_commands_and_options() -> None:
    assert {"validate"} <= set(_complete("agvbench val"))
    assert "--plan" in _complete("agvbench validate --pl")
    # the script `agvbench --install-completion` installs (--show-completion prints it)
    env = {**os.environ, "_AGVBENCH_COMPLETE": "source_bash"}
    r = subprocess.run([str(EXE)], env=env, capture_output=True, text=True, timeout=900)
    assert r.returncode == 0 and "_agvbench_completion" in r.stdout


PROBE = """
import json, sys
from bench.cli import main
code = main(sys.argv[1:])
print(json.dumps({"code": code, "heavy": [m for m in sys.modules if m in HEAVY]}))
"""


@pytest.mark.parametrize(
    "args",
    [
        ["--help"],
        ["--version"],
        ["version"],
        ["validate", SMALL],
        ["inspect", SMALL],
        ["evaluate", SMALL, PLAN],
        ["validate", SMALL, "--plan", PLAN],
        ["simulate", SMALL, "--mrta", "greedy", "--scheme", "local", "--json"],
    ],
    ids=" ".join,
)
def test_fast_commands_import_no_heavy_library(args: list[str]) -> None:
    code = f"HEAVY = {HEAVY!r}\n{PROBE}"
    r = subprocess.run(
        [sys.executable, "-c", code, *args],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert r.returncode == 0, r.stderr
    last = json.loads(r.stdout.strip().splitlines()[-1])
    assert last["code"] == 0
    assert last["heavy"] == []
