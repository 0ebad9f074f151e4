"""CPU time and peak memory of short ``agvbench`` commands, each in a fresh process, to compare
checkouts side by side (docs/results/reproduction.md, "CLI start-up")::

    python -m benchmarks.cli_start --rounds 5 --checkout /path/to/old --checkout .

Each round runs every command once per checkout, alternating, as ``python -m bench.cli ARGS``
with the checkout as the working directory (``-m`` puts it first on ``sys.path``, so its own
packages are the ones imported), and reads the child's user + system CPU seconds and peak RSS
from ``os.wait4``. It prints one JSON object: per checkout and command the minimum and median
CPU seconds and the largest peak RSS in MB. Bytecode is written on a first, untimed run of
each command (an installed package has it; a venv made by uv has none until first use).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

SMALL = "instances/sets/small/small-s0-k2-m4.json"
PLAN = "instances/sets/small/small-s0-k2-m4.best.plan.json"
COMMANDS: dict[str, list[str]] = {
    "--help": ["--help"],
    "--version": ["--version"],
    "version": ["version"],
    "validate": ["validate", SMALL],
    "inspect": ["inspect", SMALL],
    "evaluate": ["evaluate", SMALL, PLAN],
    "simulate greedy": ["simulate", SMALL, "--mrta", "greedy", "--scheme", "local", "--json"],
}


def run_once(
    checkout: Path, args: list[str], *, bytecode: bool = False
) -> tuple[float, float, int]:
    """``(CPU seconds, peak RSS in MB, exit code)`` of one ``python -m bench.cli ARGS`` in
    ``checkout`` (exit 2: the checkout lacks the command, e.g. ``--version`` before it was
    added; it is reported, not timed as a success)."""
    env = dict(os.environ)
    if bytecode:
        env.pop("PYTHONDONTWRITEBYTECODE", None)
    proc = subprocess.Popen(
        [sys.executable, "-m", "bench.cli", *args],
        cwd=checkout,
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    _, status, usage = os.wait4(proc.pid, 0)
    proc.returncode = code = os.waitstatus_to_exitcode(status)
    if code not in (0, 1, 2):
        raise RuntimeError(f"{' '.join(args)} in {checkout} exited {code}")
    return usage.ru_utime + usage.ru_stime, usage.ru_maxrss / 1024, code


def measure(
    checkouts: list[Path], rounds: int, names: list[str]
) -> dict[str, dict[str, dict[str, float]]]:
    """Per checkout and command: ``min_s``, ``median_s``, ``peak_mb`` over ``rounds`` and
    the ``exit`` code."""
    for checkout in checkouts:
        for name in names:
            run_once(checkout, COMMANDS[name], bytecode=True)
    samples: dict[tuple[str, str], list[tuple[float, float, int]]] = {}
    for _ in range(rounds):
        for name in names:
            for checkout in checkouts:
                samples.setdefault((str(checkout), name), []).append(
                    run_once(checkout, COMMANDS[name])
                )
    out: dict[str, dict[str, dict[str, float]]] = {}
    for (where, name), runs in samples.items():
        cpu = [c for c, _, _ in runs]
        out.setdefault(where, {})[name] = {
            "min_s": round(min(cpu), 3),
            "median_s": round(statistics.median(cpu), 3),
            "peak_mb": round(max(m for _, m, _ in runs), 1),
            "exit": max(code for _, _, code in runs),
        }
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--checkout", type=Path, action="append", help="repeat to compare")
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--command", action="append", choices=sorted(COMMANDS), dest="names")
    args = ap.parse_args(argv)
    checkouts = [p.resolve() for p in (args.checkout or [Path.cwd()])]
    names = args.names or list(COMMANDS)
    print(json.dumps(measure(checkouts, args.rounds, names), indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
