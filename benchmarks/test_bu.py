"""Timing of proving the Bilge-Ulusoy instances (issue 23): CP-SAT on 2 threads, as
``agvbench solve EX.json --method cpsat --threads 2 --time-limit 60`` runs it (no SA start:
the instances have final operations), on instances of each kind the set has.

Run: ``.venv/bin/python -m pytest benchmarks/test_bu.py --benchmark-only -o addopts=''``
The whole table (instance -> time to proof): ``python -m benchmarks.bu_proofs``;
figures in ``docs/benchmarks.md`` ("Bilge-Ulusoy").
"""

from __future__ import annotations

from typing import Any

import pytest

from instances.build_sets import SETS_DIR
from instances.io import load_instance
from models.cpsat import solve_cpsat
from models.params import ExactParams

# proven in well under the limit on the 2-core machine (docs/benchmarks.md): a 13-trip, a
# 16-trip, a 19-trip job set and a t/p < 0.25 variant
CASES = ("EX11", "EX31", "EX51", "EX92", "EX110")


@pytest.mark.parametrize("name", CASES)
def test_cpsat_proves_bu(benchmark: Any, name: str) -> None:
    inst = load_instance(SETS_DIR / "bu" / f"{name}.json")
    params = ExactParams(time_limit=60.0, threads=2)
    res = benchmark.pedantic(solve_cpsat, args=(inst, params), rounds=1, iterations=1)
    assert res.status == "optimal"
