"""CPU seconds per test of the default suite: a pytest plugin and its summary.

The figures of docs/results/reproduction.md, "Test-suite time", come from it. Wall time on a
shared 2-core machine says little about one test; the CPU time of the test's process and of
the subprocesses it waited for does not depend on the load as much.

    AGVBENCH_TEST_CPU=results/test-cpu .venv/bin/python -m pytest -p benchmarks.cpu_per_test
    .venv/bin/python -m benchmarks.cpu_per_test results/test-cpu [--top 30]

Each xdist worker appends ``[nodeid, cpu_seconds]`` lines to its own file in the folder;
without the variable the plugin measures nothing.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
from collections import Counter
from collections.abc import Iterator
from pathlib import Path

import pytest

ENV = "AGVBENCH_TEST_CPU"


def cpu_seconds() -> float:
    """User + system time of this process and of its waited-for children."""
    own = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_protocol(item: pytest.Item, nextitem: pytest.Item | None) -> Iterator[None]:
    folder = os.environ.get(ENV)
    if not folder:
        yield
        return
    before = cpu_seconds()
    yield
    Path(folder).mkdir(parents=True, exist_ok=True)
    with open(Path(folder) / f"cpu-{os.getpid()}.jsonl", "a") as fh:
        fh.write(json.dumps([item.nodeid, round(cpu_seconds() - before, 4)]) + "\n")


def summary(folder: Path, top: int) -> str:
    """Total, the heaviest modules and the heaviest tests of the files in ``folder``."""
    rows = [json.loads(line) for f in sorted(folder.glob("cpu-*.jsonl")) for line in f.open()]
    by_module: Counter[str] = Counter()
    for nodeid, cpu in rows:
        by_module[nodeid.split("::")[0]] += cpu
    lines = [f"{len(rows)} tests, {sum(c for _, c in rows):.1f} s CPU", "", "modules:"]
    lines += [f"{cpu:7.1f}  {name}" for name, cpu in by_module.most_common(top)]
    lines += ["", "tests:"]
    lines += [f"{cpu:7.1f}  {n}" for n, cpu in sorted(rows, key=lambda r: -r[1])[:top]]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("folder", type=Path)
    ap.add_argument("--top", type=int, default=25)
    args = ap.parse_args(argv)
    print(summary(args.folder, args.top))


if __name__ == "__main__":
    main()
