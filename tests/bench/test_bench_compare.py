"""benchmarks.compare: runs saved under the old folder (bench/timing/) pair with today's, and
a benchmark slower than the calibration explains fails."""

from __future__ import annotations

import json
from pathlib import Path

from benchmarks.compare import compare


def _run(path: Path, folder: str, mins: dict[str, float]) -> Path:
    rows = [{"fullname": f"{folder}/{n}", "stats": {"min": m}} for n, m in mins.items()]
    path.write_text(json.dumps({"benchmarks": rows}))
    return path


def test_old_folder_pairs_with_new_and_calibration_divides(tmp_path: Path) -> None:
    cal = "test_calibration.py::test_calibration"
    base = _run(
        tmp_path / "b.json", "bench/timing", {cal: 1.0, "test_a.py::f": 1.0, "x.py::g": 1.0}
    )
    cur = _run(tmp_path / "c.json", "benchmarks", {cal: 2.0, "test_a.py::f": 5.0, "y.py::h": 1.0})
    lines, failed = compare(base, cur, fail=1.5)
    assert failed == ["test_a.py::f"]  # 5 / 1 / 2 = 2.5 > 1.5
    assert any(line.startswith("FAIL   2.50  test_a.py::f") for line in lines)
    assert "only in baseline: x.py::g" in lines and "only in current: y.py::h" in lines
