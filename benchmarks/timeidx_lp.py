"""One LP step of the time-indexed bound, timed: the figures of docs/results/exact.md,
"Session 4", table "One LP, three ways" (the interior-point columns).

    python -m benchmarks.timeidx_lp medium-s1-k2-m32 91 [--per-slot]

The instance is a shipped medium one, prepared with its stored best plan as the incumbent (as
``agvbench references`` leaves it); the LP at horizon H is built with running-sum link
columns (or per-slot sums) and solved by :func:`models.timeidx.refute`. Prints the verdict
(refuted: no schedule with makespan <= H) and the build and solve seconds.
"""

from __future__ import annotations

import argparse
import time

from bench.references import plan_path
from instances.build_sets import SETS_DIR
from instances.io import load_instance, load_plan
from models.common import Prep, prepare
from models.timeidx import build, refute


def prepared(name: str) -> Prep:
    """The preparation of a medium instance with its stored best plan as the incumbent."""
    path = SETS_DIR / "medium" / f"{name}.json"
    inst = load_instance(path)
    return prepare(inst, load_plan(plan_path(path.parent, name), inst))


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("instance", help="a medium instance, e.g. medium-s1-k2-m32")
    ap.add_argument("horizon", type=int)
    ap.add_argument("--per-slot", action="store_true", help="link rows as per-slot sums")
    ap.add_argument("--time-limit", type=float, default=300.0)
    args = ap.parse_args(argv)
    p = prepared(args.instance)
    t0 = time.perf_counter()
    md = build(p, args.horizon, cumulative=not args.per_slot)
    t1 = time.perf_counter()
    verdict = None if md is None else refute(md, args.time_limit, integral=False)
    t2 = time.perf_counter()
    what = {True: "refuted", False: "point", None: "not settled"}[True if md is None else verdict]
    print(f"{args.instance} H={args.horizon}: {what}; build {t1 - t0:.1f} s, LP {t2 - t1:.1f} s")


if __name__ == "__main__":
    main()
