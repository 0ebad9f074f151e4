"""Shared fixtures of the timing-regression suite (``benchmarks/test_<area>.py``).

The suite runs only through ``make bench`` / ``make bench-compare`` (see README.md here);
``make test`` never collects it (``testpaths = ["tests"]``, and ``--benchmark-skip``).

Instances are built once per session from the generator (the shipped sets are exactly these
configs, so a benchmark does not depend on files being present), and every random input
comes from a fixed seed: two runs of the suite time the same work.
"""

from __future__ import annotations

import subprocess
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from instances.generate import config_for, generate
from instances.model import Instance

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="session")
def paper_instance() -> Callable[[int], Instance]:
    """``paper_instance(K)``: the paper preset (240 tasks, 4 batches) at K AGVs, seed 0."""
    cache: dict[int, Instance] = {}

    def make(agents: int, seed: int = 0) -> Instance:
        key = agents * 1000 + seed
        if key not in cache:
            cache[key] = generate(config_for("paper", agents=agents, seed=seed))
        return cache[key]

    return make


@pytest.fixture(scope="session")
def paper_k20(paper_instance: Callable[[int], Instance]) -> Instance:
    return paper_instance(20)


@pytest.fixture(scope="session")
def paper_k60(paper_instance: Callable[[int], Instance]) -> Instance:
    return paper_instance(60)


@pytest.fixture(scope="session")
def small_instance() -> Instance:
    """A ``small`` preset instance (K = 3, 12 tasks): the size the exact models must prove."""
    return generate(config_for("small", agents=3, lines=6, seed=0))


@pytest.fixture
def make_rng() -> Callable[[int], np.random.Generator]:
    """``make_rng(seed)``: a fresh generator per call, so every round does the same work."""

    def make(seed: int = 0) -> np.random.Generator:
        return np.random.default_rng(seed)

    return make


def _git(*args: str) -> str:
    try:
        out = subprocess.run(["git", *args], cwd=ROOT, capture_output=True, text=True, timeout=5)
        return out.stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return ""


def pytest_benchmark_update_json(config: Any, benchmarks: Any, output_json: dict[str, Any]) -> None:
    """Record the code version and the machine's load next to the saved timings."""
    import os

    output_json["agvbench"] = {
        "describe": _git("describe", "--always", "--dirty"),
        "loadavg": list(os.getloadavg()) if hasattr(os, "getloadavg") else None,
        "cpus": os.cpu_count(),
    }
