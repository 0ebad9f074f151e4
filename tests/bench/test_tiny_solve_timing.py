"""benchmarks.tiny_solve: fingerprints equal for equal solves, different otherwise."""

from __future__ import annotations

from benchmarks.tiny_solve import run
from heuristics.sa import SAParams

FEW = SAParams(iterations=150, time_limit=None)


def test_fingerprints_repeat_for_a_seed_and_tell_seeds_apart() -> None:
    first = run(["small-s0-k2-m8"], [0, 1], FEW)
    again = run(["small-s0-k2-m8"], [0], FEW)
    runs, rerun = first["runs"], again["runs"]
    assert isinstance(runs, dict) and isinstance(rerun, dict)
    assert runs["small-s0-k2-m8/0"][1] == rerun["small-s0-k2-m8/0"][1]
    assert runs["small-s0-k2-m8/0"][1] != runs["small-s0-k2-m8/1"][1]
    assert runs["small-s0-k2-m8/0"][3] == 150
