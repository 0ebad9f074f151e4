"""What identifies a run and its results: canonical JSON, the run key, the code version.

A run is identified by ``run_key(kind, config, seed)``: the SHA-256 of the canonical JSON of
its kind, full config, seed and the code's :data:`SEMANTICS_VERSION`, so the same run planned
by two sweeps (or twice by one) is one row of the store (:mod:`bench.experiments.store`).
"""

from __future__ import annotations

import hashlib
import json
import subprocess
from pathlib import Path
from typing import Any


def canonical(obj: Any) -> str:
    """Canonical JSON (sorted keys, no spaces): the same config always hashes the same."""
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), allow_nan=False)


# The code's result semantics, folded into every run key: bump it in any change that alters
# a result for the same config and seed (a seed domain, a channel reading's default, a
# physics rule). A resumed sweep then plans new keys and reruns, and says how many stored
# runs it no longer reuses, instead of mixing rows made by two versions of the code.
# 1: before the key carried it; 2: named seed domains (instances.streams), issue 12;
# 3: issue 12's final trace generation (erasures drawn per collision-free copy again), and
# the other result-changing landings of the same session (SA re-plan at releases, comm);
# 4: offline SA/LNS of whole instances with <= 60 tasks gets more effort and the exact-space
# polish (issue 11, session 2); online re-plans and the paper preset are unchanged;
# 5: offline SA/LNS of whole instances with <= 16 tasks (exact space) anneals at fixed
# makespan-scale temperatures with the critical-path destroy, 6 x 8 effort, no polish
# (issue 11, session 3); larger instances, online re-plans and the paper preset unchanged.
# 6: CP-SAT for K <= 2: the probe search and the time-indexed bound (issue 10, session 3),
# its faster LP (running sums, interior point, climbing search; session 4): other bounds
# and plans within the same time limit; heuristics and the simulator unchanged.
# 7: deterministic budgets (issue 24): CP-SAT stops by deterministic time (interleaved
# workers), HiGHS by iteration and node limits, the polish by evaluations, the time-indexed
# bound by its work units; time_limit is a wall-clock cap only. Exact results move.
# 8: the tiny solve's effort by size, (6, 2) up to 12 tasks (issue 24):
# offline SA/LNS plans of the small set move; 13-16 tasks, larger instances and online keep.
# 9: the comm metric mean_info_age is the age of the routes an AGV plans with (it was the
# age of the map carrying them, 0 under downlink=all although the routes were ~150 slots
# old; that one is now mean_map_age), issue 25. Trajectories and makespans unchanged.
# 10: a deadlock ends when the standstill's whole state repeats (issue 28), not a 524-slot
# window later: deadlocked episodes end earlier (slots, makespan, counters); others unchanged.
SEMANTICS_VERSION = 10


def run_key(kind: str, config: dict[str, Any], seed: int) -> str:
    """``sha256(canonical({"kind", "config", "seed", "semantics"}))`` as hex."""
    body = {"kind": kind, "config": config, "seed": int(seed), "semantics": SEMANTICS_VERSION}
    text = canonical(body)
    return hashlib.sha256(text.encode()).hexdigest()


def code_version() -> str:
    """``git describe --always --dirty`` of the source tree, else the package version."""
    here = Path(__file__).resolve().parent
    try:
        out = subprocess.run(
            ["git", "describe", "--always", "--dirty", "--tags"],
            cwd=here,
            capture_output=True,
            text=True,
            timeout=5,
            check=True,
        )
        if out.stdout.strip():
            return out.stdout.strip()
    except (OSError, subprocess.SubprocessError):
        pass
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("agvbench")
    except PackageNotFoundError:  # pragma: no cover
        return "unknown"


def jsonable(o: Any) -> Any:
    """``json.dumps(..., default=jsonable)``: numpy scalars and arrays as Python values, sets
    and tuples as lists, anything else as its text (the one numpy-to-JSON helper)."""
    if hasattr(o, "item"):
        return o.item()
    if hasattr(o, "tolist"):
        return o.tolist()
    if isinstance(o, set | frozenset | tuple):
        return list(o)
    return str(o)
