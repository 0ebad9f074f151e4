"""The cold compile of the SA/LNS kernels, timed per kernel, to compare two commits.

numba compiles :mod:`heuristics.kernels` on their first call in a process and caches them
on disk. This runs :func:`heuristics.sa.warm_kernels` in a fresh process whose cache folder
is new and empty (``NUMBA_CACHE_DIR``), so every kernel compiles and neither the checkout's
cache nor anybody else's is touched. Run it from a checkout of each commit with the same
interpreter, alternating::

    cd /path/to/old && python -m benchmarks.kernel_compile --rounds 2
    cd /path/to/new && python -m benchmarks.kernel_compile --rounds 2

It prints one JSON object per round: the child's CPU seconds for the imports and for the
warm-up, and the wall seconds of each kernel's compile as numba's compile events report
them (a kernel compiled from inside another one is counted in both). ``--detail S`` lists
every compile of at least S seconds instead, numba's own overloads included (the
``Generator`` methods, array setitem, string formatting), with its module and depth.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from typing import Any


def compile_events(run: Callable[[], object], module: str | None) -> list[tuple[str, float, int]]:
    """``(function, wall seconds, nesting depth)`` of every numba compile of a function of
    ``module`` (``None``: of any module, named ``module.qualname``) while ``run()`` runs, in
    the order the compiles finish; the depth counts the enclosing compiles listed."""
    from numba.core import event

    done: list[tuple[str, float, int]] = []
    open_: list[tuple[str, float] | None] = []

    class Listener(event.Listener):
        def on_start(self, ev: Any) -> None:
            fn = ev.data["dispatcher"].py_func
            name = fn.__qualname__ if module else f"{fn.__module__}.{fn.__qualname__}"
            ours = module is None or fn.__module__ == module
            open_.append((name, time.perf_counter()) if ours else None)

        def on_end(self, ev: Any) -> None:
            started = open_.pop()
            if started is not None:
                depth = sum(o is not None for o in open_)
                done.append((started[0], time.perf_counter() - started[1], depth))

    with event.install_listener("numba:compile", Listener()):
        run()
    return done


def child(detail: float | None) -> dict[str, Any]:
    """One cold compile in this process (the parent has set an empty cache folder)."""
    t0 = time.process_time()
    from heuristics import kernels
    from heuristics.sa import warm_kernels

    t1 = time.process_time()
    events = compile_events(warm_kernels, None if detail is not None else kernels.__name__)
    least = detail or 0.0
    return {
        "import_cpu_s": round(t1 - t0, 2),
        "compile_cpu_s": round(time.process_time() - t1, 2),
        "kernels_s": [[name, round(s, 2), depth] for name, s, depth in events if s >= least],
    }


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=1, help="fresh processes, one after another")
    ap.add_argument("--detail", type=float, metavar="S", help="every compile of >= S seconds")
    ap.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.child:
        print(json.dumps(child(args.detail)))
        return
    extra = [] if args.detail is None else ["--detail", str(args.detail)]
    for _ in range(args.rounds):
        with tempfile.TemporaryDirectory(prefix="agvbench-numba-") as cache:
            env = {**os.environ, "NUMBA_CACHE_DIR": cache}
            out = subprocess.run(
                [sys.executable, "-m", "benchmarks.kernel_compile", "--child", *extra],
                env=env,
                check=True,
                capture_output=True,
                text=True,
            )
        print(out.stdout.strip().splitlines()[-1], flush=True)


if __name__ == "__main__":
    main()
