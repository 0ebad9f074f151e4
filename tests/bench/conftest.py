"""CLI test helpers: run ``bench.cli.main`` in-process and capture what the user would see."""

from __future__ import annotations

import json
import signal
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest

SETS = Path(__file__).resolve().parents[2] / "instances" / "sets"
EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


@dataclass(frozen=True)
class CliRun:
    code: int
    out: str
    err: str

    def json(self) -> Any:
        return json.loads(self.out)


Runner = Callable[..., CliRun]


class Hang(BaseException):
    """Raised by the alarm: a case ran past its budget."""


@contextmanager
def budget(seconds: int) -> Iterator[None]:
    """SIGALRM after ``seconds``: a call that blocks (a FIFO, a hang) raises :class:`Hang`."""

    def ring(signum: int, frame: Any) -> None:
        raise Hang(f"no answer within {seconds} s")

    old = signal.signal(signal.SIGALRM, ring)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)


@pytest.fixture
def cli(capsys: pytest.CaptureFixture[str]) -> Runner:
    """``cli("inspect", path, "--json")`` -> exit code, stdout, stderr of ``agvbench``."""
    from bench.cli import main

    def run(*argv: object) -> CliRun:
        capsys.readouterr()
        code = main([str(a) for a in argv])
        cap = capsys.readouterr()
        return CliRun(code, cap.out, cap.err)

    return run


@pytest.fixture
def small_file() -> Path:
    return SETS / "small" / "small-s0-k2-m4.json"


@pytest.fixture
def paper_file() -> Path:
    return SETS / "paper" / "paper-s0-k10.json"


def assert_one_line_error(run: CliRun, *needles: str) -> None:
    """Exit 2, exactly one line on stderr naming the problem, never a traceback."""
    assert run.code == 2, (run.code, run.err)
    lines = run.err.strip().splitlines()
    assert len(lines) == 1, run.err
    assert "Traceback" not in run.err and "Traceback" not in run.out
    for n in needles:
        assert n in lines[0], (n, lines[0])


def example_dir(name: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """``tmp_path`` holding only a copy of ``examples/<name>``, made the current directory
    and put on the import path (as a user's plugin directory)."""
    import shutil

    shutil.copy(EXAMPLES / name, tmp_path / name)
    monkeypatch.chdir(tmp_path)
    monkeypatch.syspath_prepend(str(tmp_path))
    return tmp_path


def md_rows(md: str) -> list[list[str]]:
    """The cells of every markdown table row in ``md`` (rule rows left out), stripped: tables
    compared by content, whatever their column padding."""
    rows = []
    for line in md.splitlines():
        if line.startswith("|") and not set(line) <= set("|:- "):
            rows.append([c.strip() for c in line.strip().strip("|").split("|")])
    return rows


def tight_instance(cli: Runner, tmp_path: Path) -> Path:
    """One AGV for six lines with deadlines set for six: every plan of it is late
    (infeasible, tau = 0)."""
    path = tmp_path / "tight.json"
    r = cli("generate", "--preset", "small", "--agents", "1", "--lines", "6", "--tau", "0",
            "--deadline-slack", "1.0", "--deadline-ref-agents", "6", "-o", path)  # fmt: skip
    assert r.code == 0, r.err
    return path
