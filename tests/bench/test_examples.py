"""The README's Python API example runs and prints what it claims."""

from __future__ import annotations

import runpy
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def test_api_tour_runs(capsys: pytest.CaptureFixture[str]) -> None:
    runpy.run_path(str(EXAMPLES / "api_tour.py"), run_name="__main__")
    out = capsys.readouterr().out
    assert "validator []" in out and "simulated comm episode: makespan" in out
    assert "smoke sweep: 6 of 6 runs done" in out
