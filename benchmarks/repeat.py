"""The same ``agvbench solve`` command, run several times: its wall time per call, and
whether every output is the same once the timing fields are left out (docs/model.md,
"Budgets"). Each call is a fresh process, measured from outside::

    python -m benchmarks.repeat FILE --calls 5 -- --method cpsat
    python -m benchmarks.repeat FILE --calls 20 --within 15 -- --method cpsat \\
        --time-limit 10 --threads 1

It prints one line per call (wall seconds, status, makespan, bound, stopped_by), then
whether the outputs were identical (with a digest of the first, to compare runs made apart)
and how many calls returned within ``--within`` seconds.
Timing fields are those ending in ``_s``.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import subprocess
import sys
import time
from typing import Any


def untimed(out: dict[str, Any]) -> dict[str, Any]:
    """The output without its timing fields (``*_s``)."""
    return {k: v for k, v in out.items() if not k.endswith("_s")}


def digest(out: dict[str, Any]) -> str:
    """A short hash of an untimed output: equal digests compare runs made apart (quiet and
    loaded, or at two versions)."""
    text = json.dumps(out, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def call(path: str, extra: list[str]) -> tuple[float, dict[str, Any]]:
    """One ``agvbench solve PATH --json EXTRA`` in a fresh process: wall seconds, output."""
    cmd = [sys.executable, "-m", "bench.cli", "solve", path, "--json", *extra]
    t0 = time.perf_counter()
    done = subprocess.run(cmd, capture_output=True, text=True, env=os.environ.copy())
    wall = time.perf_counter() - t0
    if done.returncode not in (0, 1):
        raise SystemExit(f"agvbench solve failed ({done.returncode}): {done.stderr.strip()}")
    out: dict[str, Any] = json.loads(done.stdout)
    return wall, out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("file")
    ap.add_argument("--calls", type=int, default=5)
    ap.add_argument("--within", type=float, default=None, help="Count calls within S seconds.")
    argv = sys.argv[1:] if argv is None else argv
    extra = argv[argv.index("--") + 1 :] if "--" in argv else []
    args = ap.parse_args(argv[: argv.index("--")] if "--" in argv else argv)
    args.extra = extra
    outs, walls = [], []
    for i in range(args.calls):
        wall, out = call(args.file, args.extra)
        walls.append(wall)
        outs.append(untimed(out))
        print(
            f"call {i + 1}: {wall:.2f} s, {out['status']}, makespan {out['makespan']}, "
            f"bound {out['bound']}, stopped_by {out.get('stopped_by', '-')}",
            flush=True,
        )
    same = all(o == outs[0] for o in outs)
    print(f"identical outputs (timing fields aside): {'yes' if same else 'NO'}")
    print(f"digest of the first output (timing fields aside): {digest(outs[0])}")
    if not same:
        for k in sorted(set().union(*outs)):
            vals = [o.get(k) for o in outs]
            if any(v != vals[0] for v in vals):
                print(f"  differs: {k}: {vals}")
    print(f"wall s: max {max(walls):.2f}, min {min(walls):.2f}")
    if args.within is not None:
        n = sum(w <= args.within for w in walls)
        print(f"within {args.within:g} s: {n} of {len(walls)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
