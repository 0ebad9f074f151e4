"""The per-test CPU plugin (benchmarks.cpu_per_test): one line per test, and its summary."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from benchmarks.cpu_per_test import ENV, summary

ROOT = Path(__file__).resolve().parents[2]


def test_plugin_writes_one_line_per_test_and_the_summary_adds_them(tmp_path: Path) -> None:
    suite = tmp_path / "test_two.py"
    suite.write_text("def test_busy():\n    sum(range(2_000_000))\n\ndef test_idle():\n    pass\n")
    out = tmp_path / "cpu"
    env = {**os.environ, ENV: str(out), "PYTHONPATH": str(ROOT)}
    cmd = [sys.executable, "-m", "pytest", "-c", os.devnull, "-q", "-p", "no:cacheprovider"]
    cmd += ["-p", "benchmarks.cpu_per_test", str(suite)]
    subprocess.run(cmd, cwd=tmp_path, env=env, check=True, capture_output=True)
    lines = [line for f in out.glob("cpu-*.jsonl") for line in f.read_text().splitlines()]
    assert len(lines) == 2
    text = summary(out, top=5)
    assert text.startswith("2 tests, ") and "test_two.py::test_busy" in text
    busy = text.index("test_two.py::test_busy", text.index("tests:"))
    assert busy < text.index("test_two.py::test_idle", text.index("tests:"))  # heaviest first
