"""Fixtures and helpers of the exact-model tests: in-memory small instances, result checks."""

from __future__ import annotations

import importlib
from dataclasses import replace

import pytest

from instances.evaluate import evaluate
from instances.generate import config_for, generate
from instances.model import Instance
from instances.result import Result


def small(agents: int, lines: int, seed: int) -> Instance:
    """The ``small`` preset as the shipped set builds it (2 tasks per line)."""
    return generate(config_for("small", agents=agents, lines=lines, seed=seed))


def check_result(inst: Instance, res: Result) -> None:
    """Properties every exact result with a plan must have."""
    assert res.plan is not None and res.makespan is not None
    sched = evaluate(inst, res.plan)
    assert sched.feasible, sched.violations
    assert sched.makespan == res.makespan  # re-evaluation gives exactly the reported makespan
    assert res.bound is not None and res.bound <= res.makespan
    assert "extraction_error" not in res.stats
    assert not res.stats.get("objective_mismatch")
    assert not res.stats.get("bound_above_makespan")
    assert "bug" not in res.message
    if res.status == "optimal":
        assert res.bound == res.makespan
    try:
        validate = importlib.import_module("instances.validate").validate_schedule
    except (ImportError, AttributeError):  # the validator is being written by another engineer
        return
    assert validate(inst, sched) == []


def squeeze_last_stage(inst: Instance, latest: int) -> Instance:
    """Every line must end by ``latest`` (no slack); earlier stages keep their deadlines."""
    tasks = tuple(
        replace(t, deadline=latest, tau=0) if t.downstream is None else t for t in inst.tasks
    )
    return replace(inst, tasks=tasks)


@pytest.fixture(scope="session")
def tiny_instances() -> list[Instance]:
    """K=2 with 2 and 4 tasks, two seeds: small enough for the brute force."""
    return [small(2, lines, seed) for lines in (1, 2) for seed in (0, 1, 2)]


def shipped_small() -> list[str]:
    """Paths of the shipped ``small`` set (empty if the set is not there)."""
    from pathlib import Path

    root = Path(__file__).resolve().parents[2] / "instances" / "sets" / "small"
    return sorted(str(p) for p in root.glob("small-*.json"))
