"""Compare two pytest-benchmark runs so that machine load does not read as a regression.

``python -m benchmarks.compare CURRENT.json [BASELINE.json] [--fail 1.5]`` (baseline: the newest
run ``make bench`` saved under ``.benchmarks/``)

Per benchmark the ratio is ``min(current) / min(baseline)``, divided by the same ratio of
the calibration benchmark (``test_calibration``, a fixed pure-Python + numpy workload that
runs in the same session). Why:

- **minimum, not median**: load only ever adds time to a round, so the fastest round is the
  one least disturbed; under load the medians of an unchanged tree drift up together.
- **calibration**: a machine that is uniformly slower (frequency, a neighbour on the other
  core) slows the calibration as much as the suite; the normalised ratio cancels it.

A benchmark fails when its normalised ratio exceeds ``--fail`` (default 1.5: noise of the
normalised minima stayed within about 1.3 here, and a regression worth catching costs
2x or more). Benchmarks present in only one run are listed, not failed.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

CALIBRATION = "test_calibration"


def key(fullname: str) -> str:
    """``test_x.py::test_y[...]``: the fullname without its folder, so runs saved before the
    suite moved from ``bench/timing/`` to ``benchmarks/`` still pair with today's."""
    file, sep, rest = fullname.partition("::")
    return f"{Path(file).name}{sep}{rest}"


def minima(path: Path) -> dict[str, float]:
    """``test_x.py::name -> min seconds`` of a saved pytest-benchmark JSON."""
    data: dict[str, Any] = json.loads(path.read_text())
    return {key(b["fullname"]): float(b["stats"]["min"]) for b in data["benchmarks"]}


def _calibration(mins: dict[str, float], path: Path) -> float:
    hits = [v for k, v in mins.items() if k.rsplit("::", 1)[-1] == CALIBRATION]
    if not hits:
        raise SystemExit(f"{path}: no {CALIBRATION} benchmark (save a baseline with make bench)")
    return hits[0]


def compare(base: Path, cur: Path, fail: float) -> tuple[list[str], list[str]]:
    """Report lines and the names of the failing benchmarks."""
    b, c = minima(base), minima(cur)
    scale = _calibration(c, cur) / _calibration(b, base)
    lines = [f"calibration: current / baseline = {scale:.3f} (divides every ratio below)"]
    failed: list[str] = []
    for name in sorted(set(b) & set(c)):
        if name.rsplit("::", 1)[-1] == CALIBRATION:
            continue
        ratio = c[name] / b[name] / scale
        flag = "FAIL" if ratio > fail else "ok"
        if ratio > fail:
            failed.append(name)
        lines.append(f"{flag:4s} {ratio:6.2f}  {name}")
    for name in sorted(set(b) ^ set(c)):
        lines.append(f"only in {'baseline' if name in b else 'current'}: {name}")
    return lines, failed


def latest_saved(root: Path) -> Path:
    """The newest JSON that ``make bench`` saved under ``.benchmarks/``."""
    runs = sorted(root.glob("*/*.json"), key=lambda p: p.name)
    if not runs:
        raise SystemExit(f"no saved run under {root} (make bench saves one)")
    return runs[-1]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("current", type=Path)
    ap.add_argument("baseline", type=Path, nargs="?", help="default: newest under .benchmarks/")
    ap.add_argument("--fail", type=float, default=1.5, help="normalised min ratio that fails")
    args = ap.parse_args(argv)
    base = args.baseline or latest_saved(Path(".benchmarks"))
    lines, failed = compare(base, args.current, args.fail)
    print(f"baseline {base}\ncurrent  {args.current}")
    print("\n".join(lines))
    n = sum(line[:4] in ("ok  ", "FAIL") for line in lines)
    print(f"{len(failed)} of {n} benchmarks slower than {args.fail}x (normalised)")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
