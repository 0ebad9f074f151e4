"""Results are unchanged by refactoring: a subset of the quick sweeps' runs (every run kind
but the time-limited MILP), recomputed and compared with metrics captured before bench/ was
split by role (tests/bench/golden_quick_sweeps.json). Timings (``*_s``) are left out.

A change that is meant to alter results regenerates the file and says so in its commit:
``AGVBENCH_GOLDEN=write .venv/bin/python -m pytest tests/bench/test_golden.py``.
"""

from __future__ import annotations

import functools
import json
import os
from pathlib import Path
from typing import Any

import pytest

from bench.experiments.plan import RunSpec, expand
from bench.experiments.runs import run
from bench.experiments.sweeps import get_sweep

GOLDEN = Path(__file__).with_name("golden_quick_sweeps.json")


def _ident(sweep: str, point: dict[str, Any], seed: int) -> str:
    return json.dumps([sweep, point, seed], sort_keys=True)


def _planned(golden: list[dict[str, Any]]) -> dict[str, RunSpec]:
    """The quick sweeps' runs the golden file holds, by (sweep, point, seed): planning must
    still yield them (run keys are not compared: they carry the store's semantics version)."""
    want = {_ident(g["sweep"], g["point"], g["seed"]) for g in golden}
    specs: dict[str, RunSpec] = {}
    for name in sorted({g["sweep"] for g in golden}):
        for s in expand(get_sweep(name, quick=True)):
            if _ident(name, s.point, s.seed) in want:
                specs[_ident(name, s.point, s.seed)] = s
    return specs


def _metrics(spec: RunSpec) -> dict[str, Any]:
    m = run(spec.kind, spec.config, spec.seed)
    return {k: v for k, v in sorted(m.items()) if not k.endswith("_s")}


GOLDEN_RUNS: list[dict[str, Any]] = json.loads(GOLDEN.read_text())
IDENTS = [_ident(g["sweep"], g["point"], g["seed"]) for g in GOLDEN_RUNS]


def test_the_quick_sweeps_still_plan_the_golden_runs() -> None:
    specs = _all_planned()
    assert set(specs) == set(IDENTS), "a sweep no longer plans these runs"
    if os.environ.get("AGVBENCH_GOLDEN") == "write":
        for g, i in zip(GOLDEN_RUNS, IDENTS, strict=True):
            g["metrics"] = _metrics(specs[i])
        GOLDEN.write_text(json.dumps(GOLDEN_RUNS, indent=1, sort_keys=True) + "\n")
        pytest.skip("golden values rewritten")


@functools.cache
def _all_planned() -> dict[str, RunSpec]:
    return _planned(GOLDEN_RUNS)


# one case per run, so that parallel workers share them out
@pytest.mark.parametrize("index", range(len(GOLDEN_RUNS)), ids=lambda i: f"run{i}")
def test_quick_sweep_metrics_match_the_golden_values(index: int) -> None:
    if os.environ.get("AGVBENCH_GOLDEN") == "write":
        pytest.skip("golden values being rewritten")
    g = GOLDEN_RUNS[index]
    assert _metrics(_all_planned()[IDENTS[index]]) == g["metrics"], (
        g["sweep"],
        g["point"],
        g["seed"],
    )
